"""Skeletons from a BVH hierarchy or a glTF skin (with its skinned mesh), and limb lengths.

Skeleton order puts parents before children (a file's order when it already does), so
forward kinematics is one pass; a glTF mesh's joint indices are remapped to this order.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.library.bvh import BvhFile, bvh_hierarchy
from mpmlc.library.gltf_footage import (
    GltfError,
    GltfFile,
    ancestors_transform,
    node_local,
    node_name,
    read_accessor,
)
from mpmlc.library.types import MaterialData, MeshPart, Skeleton, SkinnedMesh
from mpmlc.motion import quat

LEAF_LENGTH = 0.05  # metres, a leaf without a bone of its own (motion.md section 1)


def rest_positions(parents: np.ndarray, translations: np.ndarray,
                   rotations: np.ndarray) -> np.ndarray:
    """World rest positions (J, 3); parents must come before children.

    >>> rest_positions(np.array([-1, 0]), np.array([[0, 1.0, 0], [0, 1.0, 0]]),
    ...                np.array([[0, 0, 0, 1.0]] * 2)).tolist()
    [[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]]
    """
    count = len(parents)
    pos = np.zeros((count, 3))
    rot = np.zeros((count, 4))
    for j in range(count):  # once per joint at load time, not per frame
        p = int(parents[j])
        if p < 0:
            pos[j], rot[j] = translations[j], rotations[j]
        else:
            pos[j] = pos[p] + quat.rotate(rot[p], translations[j])
            rot[j] = quat.multiply(rot[p], rotations[j])
    return pos


def limb_lengths(parents: np.ndarray, positions: np.ndarray,
                 leaf_bones: np.ndarray | None = None) -> np.ndarray:
    """Distance from each joint to its farthest descendant; a leaf gets its own bone
    (`leaf_bones[j]`, else the distance to its parent), or LEAF_LENGTH when that is 0.

    >>> limb_lengths(np.array([-1, 0, 1]), np.array([[0, 0, 0], [0, 1.0, 0], [0, 3.0, 0]]))
    array([3., 2., 2.])
    """
    count = len(parents)
    ancestor = np.zeros((count, count), dtype=bool)  # ancestor[a, d]: a is above d
    for d in range(count):
        a = int(parents[d])
        while a >= 0:
            ancestor[a, d] = True
            a = int(parents[a])
    dist = np.linalg.norm(positions[None, :, :] - positions[:, None, :], axis=-1)
    far = np.where(ancestor, dist, 0.0).max(axis=1)
    leaf = ~ancestor.any(axis=1)
    own = np.array([np.linalg.norm(positions[j] - positions[parents[j]]) if parents[j] >= 0
                    else 0.0 for j in range(count)])
    if leaf_bones is not None:
        own = np.where(np.isfinite(leaf_bones) & (leaf_bones > 0), leaf_bones, own)
    own = np.where(own > 1e-9, own, LEAF_LENGTH)
    return np.where(leaf, own, np.where(far > 1e-9, far, LEAF_LENGTH))


def _check_names(names: tuple[str, ...], sink: Sink, span: Span, label: str) -> bool:
    seen: set[str] = set()
    for n in names:
        if n in seen:
            sink.error(codes.SKELETON_MISMATCH,
                       f"{label}: two joints are named '{n}' (footage is matched "
                       "by joint name)", span, hint="give every joint a unique name")
            return False
        seen.add(n)
    return True


def skeleton_from_bvh(bvh: BvhFile, scale: float, sink: Sink, span: Span) -> Skeleton | None:
    """The BVH hierarchy: OFFSET x scale as rest translations, identity rest rotations."""
    names, parents, offsets, ends = bvh_hierarchy(bvh, scale)
    if not _check_names(names, sink, span, bvh.path.name):
        return None
    rotations = np.tile([0.0, 0.0, 0.0, 1.0], (len(names), 1))
    positions = rest_positions(parents, offsets, rotations)
    return Skeleton(names, parents, offsets, rotations,
                    limb_lengths(parents, positions, np.linalg.norm(ends, axis=1)),
                    None, bvh.path)


def skeleton_from_gltf(gf: GltfFile, sink: Sink, span: Span) -> Skeleton | None:
    """The first skin's joints (LP002 without a skin, LP003 when not one tree)."""
    label = gf.path.name
    skins = gf.doc.skins or []
    if not skins:
        sink.error(codes.FOOTAGE_UNREADABLE, f"{label}: the skeleton file has no skin", span,
                   hint="export the armature with its skinned mesh")
        return None
    try:
        return _skin(gf, 0, sink, span, label)
    except GltfError as exc:
        sink.error(codes.FOOTAGE_UNREADABLE, f"{label}: {exc}", span)
        return None


def _skin(gf: GltfFile, skin_index: int, sink: Sink, span: Span, label: str) -> Skeleton | None:
    skin = gf.doc.skins[skin_index]
    nodes = gf.doc.nodes or []
    joints = list(skin.joints or [])
    if not joints or any(not isinstance(j, int) or not 0 <= j < len(nodes) for j in joints):
        raise GltfError(f"skin {skin_index} has no joints or names a node that does not exist")
    if len(set(joints)) != len(joints):
        raise GltfError(f"skin {skin_index} lists a joint twice")
    joint_set = set(joints)
    skin_parent = {}
    for j in joints:
        a = gf.parents.get(j)
        while a is not None and a not in joint_set:
            a = gf.parents.get(a)
        skin_parent[j] = a
    roots = [j for j in joints if skin_parent[j] is None]
    if len(roots) != 1:
        sink.error(codes.SKELETON_MISMATCH,
                   f"{label}: the skin's joints form {len(roots)} trees, not one "
                   f"(roots: {', '.join(node_name(gf, r) for r in roots[:6])})", span,
                   hint="parent every joint under one root joint")
        return None
    order = _parents_first(joints, skin_parent)
    position = {node: i for i, node in enumerate(order)}
    names = tuple(node_name(gf, n) for n in order)
    if not _check_names(names, sink, span, label):
        return None
    parents = np.array([-1 if (up := skin_parent[n]) is None else position[up]
                        for n in order], dtype=np.int64)
    trs = [node_local(gf, n) for n in order]
    translations = np.array([t for t, _ in trs])
    rotations = np.array([r for _, r in trs])
    root = order[0]
    ta, qa = ancestors_transform(gf, root, joint_set)  # e.g. a Z-up correction node
    translations[0] = ta + quat.rotate(qa, translations[0])
    rotations[0] = quat.multiply(qa, rotations[0])
    positions = rest_positions(parents, translations, rotations)
    remap = np.array([position[j] for j in joints], dtype=np.int64)  # skin index -> ours
    mesh = skin_mesh(gf, skin_index, skin, remap, len(order))
    return Skeleton(names, parents, translations, rotations,
                    limb_lengths(parents, positions), mesh, gf.path)


def _parents_first(joints: list[int], parent: dict[int, int | None]) -> list[int]:
    if all(parent[j] is None or joints.index(parent[j]) < i  # type: ignore[arg-type]
           for i, j in enumerate(joints)):
        return joints
    children: dict[int | None, list[int]] = {}
    for j in joints:
        children.setdefault(parent[j], []).append(j)
    order: list[int] = []
    stack = list(reversed(children.get(None, [])))
    while stack:
        j = stack.pop()
        order.append(j)
        stack.extend(reversed(children.get(j, [])))
    return order


def _material(gf: GltfFile, index: Any) -> MaterialData:
    """A primitive's material factors (the glTF defaults where a factor is absent)."""
    materials = gf.doc.materials or []
    if not isinstance(index, int) or not 0 <= index < len(materials):
        return MaterialData("default", (1.0, 1.0, 1.0, 1.0), 1.0, 1.0)
    m = materials[index]
    pbr = m.pbrMetallicRoughness

    def number(value: Any, default: float) -> float:
        return float(value) if isinstance(value, (int, float)) and np.isfinite(value) \
            else default

    color = getattr(pbr, "baseColorFactor", None)
    emissive = m.emissiveFactor
    return MaterialData(
        name=str(m.name or f"material_{index}"),
        base_color=(tuple(number(c, 1.0) for c in color)  # type: ignore[arg-type]
                    if isinstance(color, list) and len(color) == 4 else (1.0, 1.0, 1.0, 1.0)),
        metallic=number(getattr(pbr, "metallicFactor", None), 1.0),
        roughness=number(getattr(pbr, "roughnessFactor", None), 1.0),
        emissive=(tuple(number(c, 0.0) for c in emissive)  # type: ignore[arg-type]
                  if isinstance(emissive, list) and len(emissive) == 3 else (0.0, 0.0, 0.0)),
        double_sided=bool(m.doubleSided),
        alpha_mode=m.alphaMode if m.alphaMode in ("OPAQUE", "MASK", "BLEND") else "OPAQUE",
        alpha_cutoff=(number(m.alphaCutoff, 0.5) if m.alphaMode == "MASK" else None))


def skin_mesh(gf: GltfFile, skin_index: int, skin: object, remap: np.ndarray,
              count: int) -> SkinnedMesh | None:
    """Every triangle primitive of every mesh node bound to the skin, one part each
    (with its material), in node and primitive order."""
    nodes = gf.doc.nodes or []
    meshes = gf.doc.meshes or []
    mesh_nodes = [n.mesh for n in nodes if n.skin == skin_index and isinstance(n.mesh, int)
                  and 0 <= n.mesh < len(meshes)]
    parts: dict[str, list[np.ndarray]] = {"positions": [], "normals": [], "joints": [],
                                          "weights": [], "indices": []}
    pieces: list[MeshPart] = []
    morphs: list[tuple[tuple[str, ...], int, np.ndarray]] = []  # (names, base, (T, nv, 3))
    base = first = 0
    for mesh_index in mesh_nodes:
        extras = getattr(meshes[mesh_index], "extras", None) or {}
        names = extras.get("targetNames") if isinstance(extras, dict) else None
        for k, prim in enumerate(meshes[mesh_index].primitives or []):
            attrs = prim.attributes
            if (prim.mode not in (None, 4) or attrs.POSITION is None or attrs.JOINTS_0 is None
                    or attrs.WEIGHTS_0 is None):
                continue
            what = f"mesh {mesh_index} primitive {k}"
            pos = read_accessor(gf, attrs.POSITION, what)
            nv = len(pos)
            nor = read_accessor(gf, attrs.NORMAL, what) if attrs.NORMAL is not None else None
            jnt = read_accessor(gf, attrs.JOINTS_0, what).astype(np.int64)
            wgt = read_accessor(gf, attrs.WEIGHTS_0, what)
            idx = (read_accessor(gf, prim.indices, what)[:, 0].astype(np.int64)
                   if prim.indices is not None else np.arange(nv))
            if (pos.shape[1] != 3 or jnt.shape != (nv, 4) or wgt.shape != (nv, 4)
                    or (nor is not None and nor.shape != (nv, 3))):
                raise GltfError(f"{what}: attribute shapes do not match")
            if not np.all(np.isfinite(pos)) or not np.all(np.isfinite(wgt)):
                raise GltfError(f"{what}: NaN or infinite vertex data")
            if (jnt.size and (jnt.min() < 0 or jnt.max() >= len(remap))) or \
                    (idx.size and (idx.min() < 0 or idx.max() >= nv)):
                raise GltfError(f"{what}: joint or vertex indices out of range")
            parts["positions"].append(pos)
            parts["normals"].append(nor if nor is not None else np.zeros((nv, 3)))
            parts["joints"].append(remap[jnt])
            parts["weights"].append(wgt)
            parts["indices"].append(idx + base)
            pieces.append(MeshPart(first, int(idx.size), _material(gf, prim.material)))
            deltas = _targets(gf, prim, nv, what)
            # named targets only (glTF: every primitive of a mesh has the same number)
            if len(deltas) and isinstance(names, list) and len(names) == len(deltas) \
                    and all(isinstance(n, str) for n in names):
                morphs.append((tuple(names), base, deltas))
            base += nv
            first += int(idx.size)
    if not parts["positions"]:
        return None
    inverse = np.tile(np.eye(4).T.reshape(16), (count, 1))
    skin_ibm = getattr(skin, "inverseBindMatrices", None)
    if skin_ibm is not None:
        ibm = read_accessor(gf, skin_ibm, f"skin {skin_index} inverseBindMatrices")
        if ibm.shape != (len(remap), 16) or not np.all(np.isfinite(ibm)):
            raise GltfError(f"skin {skin_index}: inverseBindMatrices has the wrong shape")
        inverse[remap] = ibm
    cat = {k: np.concatenate(v) for k, v in parts.items()}
    # the targets of all primitives by name (zero where a primitive has no such target)
    morph_names = tuple(dict.fromkeys(n for names, _, _ in morphs for n in names))
    morph_positions = None
    if morph_names:
        morph_positions = np.zeros((len(morph_names), base, 3), dtype=np.float32)
        for names, at, deltas in morphs:
            for name, delta in zip(names, deltas):
                morph_positions[morph_names.index(name), at:at + len(delta)] = delta
    return SkinnedMesh(cat["positions"].astype(np.float32), cat["normals"].astype(np.float32),
                       cat["joints"].astype(np.uint16), cat["weights"].astype(np.float32),
                       cat["indices"].astype(np.uint32),
                       inverse.reshape(count, 4, 4).astype(np.float32),
                       pieces[0].material.base_color, tuple(pieces), morph_names,
                       morph_positions)


def _targets(gf: GltfFile, prim: object, count: int, what: str) -> np.ndarray:
    """A primitive's morph target position deltas, (T, count, 3) float64 (a target
    without POSITION moves nothing)."""
    out = []
    for k, target in enumerate(getattr(prim, "targets", None) or []):
        index = getattr(target, "POSITION", None)
        if index is None and isinstance(target, dict):
            index = target.get("POSITION")
        if index is None:
            out.append(np.zeros((count, 3)))
            continue
        delta = read_accessor(gf, index, f"{what} target {k}")
        if delta.shape != (count, 3) or not np.all(np.isfinite(delta)):
            raise GltfError(f"{what}: morph target {k} does not match the vertices")
        out.append(delta)
    return np.array(out).reshape(len(out), count, 3)


def read_skeleton(path: Path, scale: float, sink: Sink, span: Span,
                  cache: dict[Path, object] | None = None) -> Skeleton | None:
    """A skeleton file (.bvh, .gltf, .glb); None with LP002/LP003 when it cannot be used."""
    from mpmlc.library.bvh import read_bvh, scale_fits
    from mpmlc.library.gltf_footage import open_gltf

    if path.suffix.lower() == ".bvh":
        bvh = read_bvh(path, sink, span)
        if bvh is None or not scale_fits(bvh, scale, sink, span, "the skeleton"):
            return None
        return skeleton_from_bvh(bvh, scale, sink, span)
    gf = open_gltf(path, sink, span)
    return skeleton_from_gltf(gf, sink, span) if gf is not None else None
