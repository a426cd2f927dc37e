"""Read a footage file for `mpmlc inspect`: BVH, or one animation of a glTF/GLB.

The readers are the library stage's (mpmlc/library/bvh.py, gltf_footage.py), so inspect
sees the footage exactly as a motion library will: seconds, metres, xyzw quaternions.
Rest rotations: a BVH hierarchy has none (identity, as a BVH skeleton gets); a glTF
joint's rest is its node's rotation.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.motion import quat, sampling
from mpmlc.records import dataclass

DENSE_HZ = 120.0  # an irregular or sparse glTF key grid is resampled at this rate
SPARSE_HZ = 30.0  # keys further apart than this (on average) are sparse


@dataclass(frozen=True)
class Source:
    """One footage, ready to analyse.

    joints: the J joints with rotation curves; parents: the parent of each (a name, or
    None for a root); times (F,) seconds on a regular grid; rotations (F, J, 4) xyzw;
    rest (J, 4); root (F, 3) metres or None; keys: the key count in the file.
    """

    label: str
    kind: str  # "BVH" | "glTF"
    joints: tuple[str, ...]
    parents: tuple[str | None, ...]
    times: np.ndarray
    rotations: np.ndarray
    rest: np.ndarray
    root_name: str | None
    root: np.ndarray | None
    keys: int
    animations: tuple[str, ...] = ()

    @property
    def fps(self) -> float:
        return 1.0 / float(np.median(np.diff(self.times))) if self.times.size > 1 else 0.0

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0]) if self.times.size else 0.0


def read_source(path: Path, animation: str | None, scale: float, sink: Sink) -> Source | None:
    """A BVH, .gltf or .glb as a Source; None with an LP002/LP041 diagnostic."""
    span = Span(str(path))
    if path.suffix.lower() == ".bvh":
        return _bvh(path, scale, sink, span)
    if path.suffix.lower() in (".gltf", ".glb"):
        return _gltf(path, animation, sink, span)
    sink.error(codes.FOOTAGE_UNREADABLE, f"{path.name}: not a footage file (.bvh, .gltf or .glb)",
               span,
               hint="inspect reads BVH motion capture and glTF animations")
    return None


def _bvh(path: Path, scale: float, sink: Sink, span: Span) -> Source | None:
    from mpmlc.library.bvh import bvh_footage, read_bvh

    bvh = read_bvh(path, sink, span)
    if bvh is None:
        return None
    footage = bvh_footage(bvh, scale)
    parent_of = {j.name: (bvh.joints[j.parent].name if j.parent >= 0 else None)
                 for j in bvh.joints}
    root = bvh.joints[0].name
    return Source(footage.label, "BVH", footage.names,
                  tuple(parent_of[n] for n in footage.names), footage.times,
                  footage.rotations, quat.identity(len(footage.names)), root,
                  footage.translations.get(root), bvh.frames)


def _gltf(path: Path, animation: str | None, sink: Sink, span: Span) -> Source | None:
    from mpmlc.library.gltf_footage import (
        GltfError,
        ancestors_transform,
        animation_names,
        gltf_footage,
        joint_nodes,
        node_local,
        node_name,
        open_gltf,
    )

    gf = open_gltf(path, sink, span)
    if gf is None:
        return None
    footage = gltf_footage(gf, animation, sink, span)
    if footage is None:
        return None
    joints = joint_nodes(gf)
    by_name = {node_name(gf, i): i for i in sorted(joints)}
    rest: list[np.ndarray] = []
    parents: list[str | None] = []
    try:
        for name in footage.names:
            node = by_name[name]
            _, q = node_local(gf, node)
            parent = gf.parents.get(node)
            if parent not in joints:  # a root: its non-joint ancestors are folded in
                q = quat.multiply(ancestors_transform(gf, node, joints)[1], q)
                parents.append(None)
            else:
                parents.append(node_name(gf, parent))
            rest.append(q)
    except GltfError as exc:
        sink.error(codes.FOOTAGE_UNREADABLE, f"{footage.label}: {exc}", span,
                   hint="re-export the glTF")
        return None
    roots = [n for n, p in zip(footage.names, parents) if p is None]
    root_name = next((n for n in footage.translations if n in roots), None)
    times, rotations = footage.times, footage.rotations
    root = footage.translations.get(root_name) if root_name else None
    steps = np.diff(times)
    if steps.size and (np.ptp(steps) > 1e-6 or float(np.mean(steps)) > 1.0 / SPARSE_HZ):
        grid = times[0] + np.arange(int(np.floor(footage.duration * DENSE_HZ)) + 1) / DENSE_HZ
        rotations = sampling.sample_rotations(times, rotations, grid)
        root = sampling.sample_translations(times, root, grid) if root is not None else None
        times = grid
    rest_array = np.array(rest).reshape(len(rest), 4)
    return Source(footage.label, "glTF", footage.names, tuple(parents), times, rotations,
                  rest_array, root_name, root, footage.times.size,
                  tuple(animation_names(gf)))
