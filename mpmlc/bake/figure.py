"""A stand-in body for skeletons without a mesh (BVH libraries): capsules along the bones.

Every joint with a parent gets a capsule from the parent's rest position to its own,
bound rigidly to the parent; a leaf joint also gets one along the direction of its own
bone, as long as its limb length (a head, a hand). The result is an ordinary
`SkinnedMesh`, so the glTF writer treats it like a character's own mesh. Built for all
bones at once from one capsule template (no loop per vertex or per bone).
"""

from __future__ import annotations

import numpy as np

from mpmlc.library.rest import inverse_bind_matrices, rest_world
from mpmlc.library.types import Skeleton, SkinnedMesh
from mpmlc.motion import quat

_SEGMENTS = 10  # around the bone
_RINGS = 4  # per hemisphere, pole excluded
_MIN_BONE = 1e-4  # metres: shorter bones get no capsule
_MARKER = 0.1  # metres: the capsule shown for a skeleton without any longer bone


def _template() -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """A unit capsule along +Y: unit-sphere directions (V, 3), top flag (V,), triangles."""
    lat = np.concatenate([np.linspace(-np.pi / 2, 0.0, _RINGS + 1),
                          np.linspace(0.0, np.pi / 2, _RINGS + 1)])
    top = np.repeat(np.arange(lat.size) > _RINGS, _SEGMENTS)
    lon = np.linspace(0.0, 2 * np.pi, _SEGMENTS, endpoint=False)
    la, lo = np.meshgrid(lat, lon, indexing="ij")
    dirs = np.stack([np.cos(la) * np.cos(lo), np.sin(la), -np.cos(la) * np.sin(lo)], -1)
    dirs = dirs.reshape(-1, 3)
    rows = lat.size
    r, s = np.meshgrid(np.arange(rows - 1), np.arange(_SEGMENTS), indexing="ij")
    a = r * _SEGMENTS + s
    b = r * _SEGMENTS + (s + 1) % _SEGMENTS
    c = a + _SEGMENTS
    d = b + _SEGMENTS
    tris = np.stack([np.stack([a, b, d], -1), np.stack([a, d, c], -1)], -2).reshape(-1, 3)
    # the pole rows collapse to a point: drop triangles with two corners on one pole
    row = tris // _SEGMENTS
    pole = (row == 0) | (row == rows - 1)
    degenerate = np.zeros(tris.shape[0], dtype=bool)
    for i, j in ((0, 1), (1, 2), (0, 2)):
        degenerate |= (row[:, i] == row[:, j]) & pole[:, i]
    tris = tris[~degenerate]
    return dirs, top, tris.astype(np.int64), lat


def _from_y(d: np.ndarray) -> np.ndarray:
    """Rotations taking +Y onto the unit vectors ``d (B, 3)``: (B, 4)."""
    y = np.array([0.0, 1.0, 0.0])
    axis = np.cross(y, d)
    w = 1.0 + d @ y
    q = np.concatenate([axis, w[:, None]], axis=-1)
    flipped = w < 1e-9  # pointing down: half a turn about X
    q[flipped] = [1.0, 0.0, 0.0, 0.0]
    return quat.normalize(q)


def capsule_figure(skeleton: Skeleton) -> SkinnedMesh:
    """A capsule per bone, rigidly skinned to the bone's parent joint."""
    _rot, pos = rest_world(skeleton)
    parents = np.asarray(skeleton.parents)
    count = parents.shape[0]
    has_child = np.zeros(count, dtype=bool)
    has_child[parents[parents >= 0]] = True
    child = np.flatnonzero(parents >= 0)
    start = pos[parents[child]]
    vec = pos[child] - start
    owner = parents[child]
    # leaves continue along their own bone by their limb length
    leaves = child[~has_child[child]]
    leaf_dir = pos[leaves] - pos[parents[leaves]]
    leaf_len = np.linalg.norm(leaf_dir, axis=-1, keepdims=True)
    leaf_vec = np.where(leaf_len > _MIN_BONE, leaf_dir / np.where(leaf_len > 0, leaf_len, 1.0),
                        0.0) * np.asarray(skeleton.limb_lengths)[leaves, None]
    start = np.concatenate([start, pos[leaves]])
    vec = np.concatenate([vec, leaf_vec])
    owner = np.concatenate([owner, leaves])
    length = np.linalg.norm(vec, axis=-1)
    ok = length > _MIN_BONE
    start, vec, owner, length = start[ok], vec[ok], owner[ok], length[ok]
    if not ok.any():  # one joint, or bones all shorter than 0.1 mm: a marker at the root
        root = int(np.flatnonzero(parents < 0)[0]) if (parents < 0).any() else 0
        start, vec = pos[root][None], np.array([[0.0, _MARKER, 0.0]])
        owner, length = np.array([root]), np.array([_MARKER])
    radius = np.clip(0.18 * length, 0.012, 0.05)
    q = _from_y(vec / length[:, None])
    dirs, top, tris, _ = _template()
    verts = dirs.shape[0]
    local = dirs[None] * radius[:, None, None]
    local[:, :, 1] += np.where(top[None], length[:, None], 0.0)
    bones = start.shape[0]
    q_b = np.broadcast_to(q[:, None], (bones, verts, 4))
    positions = start[:, None] + quat.rotate(q_b, local)
    normals = quat.rotate(q_b, np.broadcast_to(dirs, (bones, verts, 3)))
    indices = (tris[None] + (np.arange(bones) * verts)[:, None, None]).reshape(-1)
    joints = np.zeros((bones * verts, 4), dtype=np.uint16)
    joints[:, 0] = np.repeat(owner, verts)
    weights = np.zeros((bones * verts, 4), dtype=np.float32)
    weights[:, 0] = 1.0
    return SkinnedMesh(
        positions=positions.reshape(-1, 3).astype(np.float32),
        normals=normals.reshape(-1, 3).astype(np.float32),
        joints=joints,
        weights=weights,
        indices=indices.astype(np.uint32),
        inverse_bind=inverse_bind_matrices(skeleton),
        base_color=(0.62, 0.66, 0.72, 1.0),
    )
