"""Writing a bundled character's files: the skinned model as glTF (.glb) and as VRM 1.0.

Shared by the author scripts in ``samples/characters/<name>/author.py`` (the girl, ken):
they describe a rig (joints with their rest translation and rotation) and a body (rigid
parts, each bound to one joint, with materials and morph targets); this module lays the
binary out deterministically (the same bytes on every run and numpy release) and adds the
``VRMC_vrm`` extension (VRM 1.0: meta, humanoid, expressions, lookAt, firstPerson) when
asked. numpy and pygltflib only; nothing of mpmlc.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
import pygltflib as G


def f32(v: float) -> float:
    """Round to the nearest float32, so JSON numbers equal what accessors store."""
    return float(np.float32(v))


# Values that are zero in exact arithmetic come out as 1e-18 .. 3e-16 of rounding noise,
# and that noise differs between numpy releases (their SIMD sin/cos/sqrt). Snapping it to
# zero keeps the committed files byte for byte reproducible across numpy versions.
ROUNDING_NOISE = 1e-12


def snap_noise(a: np.ndarray) -> np.ndarray:
    """A copy of ``a`` (float) with every |value| below ROUNDING_NOISE set to +0.0."""
    a = np.array(a)
    a[np.abs(a) < ROUNDING_NOISE] = 0.0
    return a


def m_from_q(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


@dataclass(frozen=True)
class Rig:
    """Joints (objects with ``name``, ``parent``, ``t``; parents first) and their local
    rest rotations (xyzw, already float32-rounded)."""

    joints: Sequence[Any]
    rest_q: dict[str, np.ndarray]

    @property
    def index(self) -> dict[str, int]:
        return {j.name: i for i, j in enumerate(self.joints)}


@dataclass
class Part:
    """One rigid piece of the body, bound to one joint (positions in model space)."""

    joint: str
    material: str
    pos: np.ndarray
    nrm: np.ndarray
    tri: np.ndarray
    role: str = ""  # "mouth" / "eye": the parts the morph targets move
    centre: np.ndarray = field(default_factory=lambda: np.zeros(3))


# per morph target: name, the role of the parts it moves, their scale about their centre
# (x, y, z) and an offset (metres)
Morph = tuple[str, str, tuple[float, float, float], tuple[float, float, float]]


def world_matrices(rig: Rig) -> np.ndarray:
    """(J, 4, 4) world rest matrices from the float32-rounded node TRS."""
    index = rig.index
    out = np.zeros((len(rig.joints), 4, 4))
    for i, j in enumerate(rig.joints):
        L = np.eye(4)
        L[:3, :3] = m_from_q(rig.rest_q[j.name])
        L[:3, 3] = [f32(v) for v in j.t]
        out[i] = L if j.parent is None else out[index[j.parent]] @ L
    return out


def repose(parts: list[Part], frames_from: dict[str, np.ndarray],
           frames_to: dict[str, np.ndarray]) -> list[Part]:
    """The parts moved rigidly with their joints from one pose to another; a frame is a
    (4, 4) world matrix per joint. Morph parts keep their centre with them."""
    out = []
    for p in parts:
        m = frames_to[p.joint] @ np.linalg.inv(frames_from[p.joint])
        r, t = m[:3, :3], m[:3, 3]
        out.append(replace(p, pos=p.pos @ r.T + t, nrm=p.nrm @ r.T, centre=p.centre @ r.T + t))
    return out


class Builder:
    """Collects binary data and accessors; everything is assigned in order, deterministically."""

    def __init__(self, generator: str) -> None:
        self.g = G.GLTF2(asset=G.Asset(version="2.0", generator=generator))
        self.blob = bytearray()

    def accessor(self, data: np.ndarray, ctype: int, atype: str, target: int | None = None,
                 minmax: bool = False) -> int:
        if data.dtype.kind == "f":
            data = snap_noise(data)
        while len(self.blob) % 4:
            self.blob.append(0)
        raw = np.ascontiguousarray(data).tobytes()
        self.g.bufferViews.append(G.BufferView(buffer=0, byteOffset=len(self.blob),
                                               byteLength=len(raw), target=target))
        self.blob += raw
        flat = data.reshape(len(data), -1)
        acc = G.Accessor(bufferView=len(self.g.bufferViews) - 1, componentType=ctype,
                         count=len(data), type=atype)
        if minmax:
            acc.min = [f32(v) if ctype == G.FLOAT else int(v) for v in flat.min(axis=0)]
            acc.max = [f32(v) if ctype == G.FLOAT else int(v) for v in flat.max(axis=0)]
        self.g.accessors.append(acc)
        return len(self.g.accessors) - 1

    def sparse_vec3(self, moved: tuple[np.ndarray, np.ndarray], count: int) -> int:
        """A VEC3 float accessor of `count` zeros but at the `moved` (indices, values):
        a sparse accessor without a buffer view (glTF 3.6.2.3), with its min/max."""
        index, values = moved
        values = snap_noise(values).astype(np.float32)
        acc = G.Accessor(componentType=G.FLOAT, count=count, type=G.VEC3, byteOffset=None,
                         min=[0.0, 0.0, 0.0], max=[0.0, 0.0, 0.0])
        if len(index):
            lo = np.minimum(values.min(axis=0), 0.0)
            hi = np.maximum(values.max(axis=0), 0.0)
            acc.min, acc.max = [f32(v) for v in lo], [f32(v) for v in hi]
            views = []
            for raw in (index.astype(np.uint16).tobytes(), values.tobytes()):
                while len(self.blob) % 4:
                    self.blob.append(0)
                self.g.bufferViews.append(G.BufferView(buffer=0, byteOffset=len(self.blob),
                                                       byteLength=len(raw)))
                self.blob += raw
                views.append(len(self.g.bufferViews) - 1)
            acc.sparse = G.Sparse(count=len(index),
                                  indices=G.AccessorSparseIndices(bufferView=views[0],
                                                          componentType=G.UNSIGNED_SHORT),
                                  values=G.AccessorSparseValues(bufferView=views[1]))
        self.g.accessors.append(acc)
        return len(self.g.accessors) - 1

    def skeleton_nodes(self, rig: Rig) -> None:
        index = rig.index
        for j in rig.joints:
            kids = [index[c.name] for c in rig.joints if c.parent == j.name]
            q = snap_noise(rig.rest_q[j.name])
            node = G.Node(name=j.name, translation=[f32(v) for v in j.t], children=kids or [])
            if np.max(np.abs(q[:3])) > 0:
                node.rotation = [float(v) for v in q]
            self.g.nodes.append(node)

    def finish(self, path: Path) -> None:
        while len(self.blob) % 4:
            self.blob.append(0)
        self.g.buffers = [G.Buffer(byteLength=len(self.blob))]
        self.g.set_binary_blob(bytes(self.blob))
        path.write_bytes(b"".join(self.g.save_to_bytes()))


def morph_deltas(parts: list[Part], morphs: Sequence[Morph],
                 target: str) -> tuple[np.ndarray, np.ndarray]:
    """(vertex indices (K,), position deltas (K, 3)) of one morph target over `parts`
    laid end to end, only the vertices it moves."""
    _, role, scale, offset = next(m for m in morphs if m[0] == target)
    index, delta, base = [], [], 0
    for p in parts:
        if p.role == role:
            index.append(np.arange(base, base + len(p.pos)))
            delta.append((p.pos - p.centre) * (np.asarray(scale) - 1.0) + np.asarray(offset))
        base += len(p.pos)
    if not index:
        return np.zeros(0, np.int64), np.zeros((0, 3))
    return np.concatenate(index), np.concatenate(delta)


# (name, base colour RGBA, metallic, roughness)
Material = tuple[str, tuple[float, float, float, float], float, float]
Extend = Callable[[G.GLTF2, int], None]  # adds extensions, given the body node's index


def write_model(path: Path, name: str, generator: str, rig: Rig, parts: list[Part],
                materials: Sequence[Material], morphs: Sequence[Morph],
                double_sided: Sequence[str] = (), extend: Extend | None = None) -> None:
    """One skin over the rig, one mesh with a primitive per material (rigid skinning),
    sparse morph targets; `extend` adds e.g. the VRMC_vrm extension."""
    b = Builder(generator)
    b.skeleton_nodes(rig)
    index = rig.index
    wm = world_matrices(rig)
    ibm = np.linalg.inv(wm).transpose(0, 2, 1).astype(np.float32)  # column-major
    ibm_acc = b.accessor(ibm.reshape(-1, 16), G.FLOAT, G.MAT4)
    b.g.skins.append(G.Skin(name=name, joints=list(range(len(rig.joints))), skeleton=0,
                            inverseBindMatrices=ibm_acc))
    prims = []
    for mi, (mname, colour, metal, rough) in enumerate(materials):
        b.g.materials.append(G.Material(
            name=mname, doubleSided=(mname in double_sided),
            pbrMetallicRoughness=G.PbrMetallicRoughness(
                baseColorFactor=list(colour), metallicFactor=metal, roughnessFactor=rough)))
        mine = [p for p in parts if p.material == mname]
        pos, nrm, tri, jnt = [], [], [], []
        base = 0
        for p in mine:
            pos.append(p.pos)
            nrm.append(p.nrm)
            tri.append(p.tri + base)
            jnt.append(np.full(len(p.pos), index[p.joint]))
            base += len(p.pos)
        pos_a = np.concatenate(pos).astype(np.float32)
        nrm_a = np.concatenate(nrm).astype(np.float32)
        nrm_a /= np.linalg.norm(nrm_a, axis=1, keepdims=True)
        joints = np.zeros((base, 4), np.uint8)
        joints[:, 0] = np.concatenate(jnt)
        weights = np.zeros((base, 4), np.float32)
        weights[:, 0] = 1.0
        idx = np.concatenate(tri).astype(np.uint16).reshape(-1)
        attrs = G.Attributes(
            POSITION=b.accessor(pos_a, G.FLOAT, G.VEC3, G.ARRAY_BUFFER, minmax=True),
            NORMAL=b.accessor(nrm_a, G.FLOAT, G.VEC3, G.ARRAY_BUFFER),
            JOINTS_0=b.accessor(joints, G.UNSIGNED_BYTE, G.VEC4, G.ARRAY_BUFFER),
            WEIGHTS_0=b.accessor(weights, G.FLOAT, G.VEC4, G.ARRAY_BUFFER))
        ia = b.accessor(idx, G.UNSIGNED_SHORT, G.SCALAR, G.ELEMENT_ARRAY_BUFFER)
        targets = [G.Attributes(POSITION=b.sparse_vec3(morph_deltas(mine, morphs, m[0]), base))
                   for m in morphs]
        prims.append(G.Primitive(attributes=attrs, indices=ia, material=mi, targets=targets))
    b.g.meshes.append(G.Mesh(name=name, primitives=prims, weights=[0.0] * len(morphs),
                             extras={"targetNames": [m[0] for m in morphs]}))
    b.g.nodes.append(G.Node(name=f"{name}_body", mesh=0, skin=0))
    body = len(b.g.nodes) - 1
    b.g.scenes.append(G.Scene(name=name, nodes=[0, body]))
    b.g.scene = 0
    if extend is not None:
        extend(b.g, body)
    b.finish(path)
