"""A VRM avatar as an entity's body: the skeleton of its humanoid, mapped by the file.

The skeleton is the node tree under the humanoid's `hips` (every node below it, humanoid
or not: hair and skirt joints keep their rest), with the hips' ancestors folded into the
root as for any glTF skeleton. Its humanoid map is the file's (VRMC_vrm or VRM), and a
sidecar bone map beside the file (`<stem>.bones.xml`) still wins for the bones it names.
The skeleton carries the whole file (`VrmAvatar`), so that the bake keeps the avatar's
meshes, materials, textures and extensions; its `mesh` (the first skin's, for a bake that
cannot keep the file as it is) is None when that skin reaches outside the hips.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.library.gltf_footage import GltfError, GltfFile, ancestors_transform, node_local
from mpmlc.library.humanoid import HumanoidMap, merged
from mpmlc.library.types import Skeleton, SkinnedMesh
from mpmlc.motion import quat
from mpmlc.vrm.avatar import VrmAvatar, VrmInfo


def _mesh(gf: GltfFile, position: dict[int, int], count: int) -> SkinnedMesh | None:
    """The first skin's meshes on this skeleton, when all its joints lie on it."""
    from mpmlc.library.skeleton import skin_mesh

    skins = gf.doc.skins or []
    if not skins:
        return None
    joints = list(skins[0].joints or [])
    if not joints or any(j not in position for j in joints):
        return None
    try:
        return skin_mesh(gf, 0, skins[0], np.array([position[j] for j in joints]), count)
    except GltfError:
        return None


def vrm_skeleton(path: Path, gf: GltfFile, info: VrmInfo, document: dict[str, Any],
                 blob: bytes, sink: Sink, span: Span) -> Skeleton | None:
    """The avatar's skeleton (see the module docstring; `info` has checked that every
    humanoid bone is below the hips); None with S261 for a broken node."""
    from mpmlc.library.skeleton import limb_lengths, rest_positions
    from mpmlc.vrm.read import hips_tree

    hips = info.bones["hips"]
    order, names = hips_tree(document, hips)
    position = {node: i for i, node in enumerate(order)}
    parents = np.array([-1] + [position[gf.parents[n]] for n in order[1:]], dtype=np.int64)
    try:
        trs = [node_local(gf, n) for n in order]
    except GltfError as exc:
        sink.error(codes.VRM_UNREADABLE, f"the VRM model {path.name}: {exc}", span)
        return None
    translations = np.array([t for t, _ in trs])
    rotations = np.array([r for _, r in trs])
    ta, qa = ancestors_transform(gf, hips, set())
    root_local = (tuple(float(v) for v in translations[0]),
                  tuple(float(v) for v in rotations[0]))
    translations[0] = ta + quat.rotate(qa, translations[0])
    rotations[0] = quat.multiply(qa, rotations[0])
    bones = {b: position[n] for b, n in info.bones.items()}
    humanoid = HumanoidMap(bones, f"VRM {info.version} humanoid")
    avatar = VrmAvatar(info, document, blob, tuple(order),
                       ((float(ta[0]), float(ta[1]), float(ta[2])),
                        (float(qa[0]), float(qa[1]), float(qa[2]), float(qa[3]))),
                       root_local, path.name)  # type: ignore[arg-type]
    skeleton = Skeleton(names, parents, translations, rotations,
                        limb_lengths(parents, rest_positions(parents, translations, rotations)),
                        _mesh(gf, position, len(order)), path, humanoid=humanoid,
                        avatar=avatar)
    return _with_sidecar(skeleton, path, sink)


def _with_sidecar(skeleton: Skeleton, path: Path, sink: Sink) -> Skeleton | None:
    """A bone map beside the file wins over the file's humanoid for the bones it names."""
    import dataclasses

    from mpmlc.library.bonemap import explicit_bones, read_sidecar, sidecar_path

    sidecar = sidecar_path(path)
    if not sidecar.is_file():
        return skeleton
    decl = read_sidecar(sidecar, sink)
    explicit = explicit_bones(skeleton.names, decl, sink, f"the model {path.name}") \
        if decl is not None else None
    if explicit is None:
        return None
    assert skeleton.humanoid is not None
    return dataclasses.replace(skeleton, humanoid=merged(explicit, skeleton.humanoid))


def read_vrm_model(path: Path, sink: Sink, span: Span) -> Skeleton | None:
    """A .vrm as a body; None with an S26x (or LP004, in its sidecar) error."""
    from mpmlc.library.gltf_footage import open_gltf
    from mpmlc.vrm.read import read_vrm_file

    found = read_vrm_file(path, sink, span)
    if found is None:
        return None
    document, blob, info = found
    local = Sink()
    gf = open_gltf(path, local, span, path.name)
    if gf is None:
        reason = local.errors[0].message if local.errors else path.name
        sink.error(codes.VRM_UNREADABLE, f"the VRM model {reason}", span,
                   hint="the Khronos glTF-Validator shows what is wrong with it")
        return None
    return vrm_skeleton(path, gf, info, document, blob, sink, span)
