"""LP064: a hand inside the body at a gesture's still moments (docs/library.md).

The skeleton's mesh, each vertex bound to its heaviest joint, splits into pieces (the
connected sets of triangles); the closed convex ones are the body parts this rule can
judge (a character built of ellipsoids, boxes or capsules: all of it). At every hold
phase of a gesture sample, or where the essential part begins and ends when it has no
hold, no vertex of a hand or finger may be inside a piece of another joint; the hand's
own forearm, its own fingers and its own palm are not "another" body part.
"""

from __future__ import annotations

import re

import numpy as np

from mpmlc.diagnostics import Sink, codes
from mpmlc.library.rules_human import _descendants, gesture_samples, world
from mpmlc.library.types import LoadedLibrary, Skeleton
from mpmlc.motion import quat, sampling

DEPTH = 0.002  # metres: a vertex this far inside a piece is inside (not a touch)
_HAND = re.compile(r"hand|wrist", re.IGNORECASE)
_FINGER = re.compile(r"thumb|index|middle|ring|little|pinky|finger", re.IGNORECASE)

# joint, outward normals (F, 3), offsets (F,), centre (3,), radius: in bind space
Piece = tuple[int, np.ndarray, np.ndarray, np.ndarray, float]


def pieces(skeleton: Skeleton) -> tuple[list[Piece], np.ndarray, np.ndarray]:
    """The closed convex pieces of the mesh in bind space, and every vertex (V, 3) with
    its joint (V,)."""
    mesh = skeleton.mesh
    if mesh is None or len(mesh.indices) < 12:
        return [], np.zeros((0, 3)), np.zeros(0, dtype=np.int64)
    pos = np.asarray(mesh.positions, dtype=np.float64)
    owner = np.asarray(mesh.joints)[np.arange(len(pos)),
                                    np.argmax(np.asarray(mesh.weights), axis=1)].astype(np.int64)
    tri = np.asarray(mesh.indices, dtype=np.int64).reshape(-1, 3)
    welded = np.unique(np.round(pos / 1e-6), axis=0, return_inverse=True)[1].reshape(-1)
    tri_w = welded[tri]
    label = np.arange(int(welded.max()) + 1)
    while True:  # connected components: the lowest label spreads to a fixpoint
        before = label.copy()
        low = label[tri_w].min(axis=1)
        for c in range(3):
            np.minimum.at(label, tri_w[:, c], low)
        label = label[label]
        if np.array_equal(label, before):
            break
    out = []
    of_tri = label[tri_w[:, 0]]
    for piece in np.unique(of_tri):
        t = tri[of_tri == piece]
        corners = np.unique(t)
        joints = np.unique(owner[corners])
        w = welded[t]  # a seam's twin vertices are one point
        w = w[(w[:, 0] != w[:, 1]) & (w[:, 1] != w[:, 2]) & (w[:, 2] != w[:, 0])]
        edges = np.sort(np.concatenate([w[:, [0, 1]], w[:, [1, 2]], w[:, [2, 0]]]), axis=1)
        _, uses = np.unique(edges, axis=0, return_counts=True)
        if len(joints) != 1 or len(w) < 4 or np.any(uses != 2):
            continue  # not one rigid, closed piece
        a, b, c = pos[t[:, 0]], pos[t[:, 1]], pos[t[:, 2]]
        n = np.cross(b - a, c - a)
        keep = np.linalg.norm(n, axis=-1) > 1e-12
        n = n[keep] / np.linalg.norm(n[keep], axis=-1, keepdims=True)
        off = np.einsum("fi,fi->f", n, a[keep])
        centre = pos[corners].mean(axis=0)
        flip = n @ centre > off
        n[flip], off[flip] = -n[flip], -off[flip]
        if np.any(pos[corners] @ n.T > off + 1e-5):
            continue  # not convex: this rule cannot judge it
        radius = float(np.linalg.norm(pos[corners] - centre, axis=-1).max())
        out.append((int(joints[0]), n, off, centre, radius))
    return out, pos, owner


def _still_times(boundaries: tuple[float, ...], hold: list[bool]) -> list[float]:
    if any(hold):
        return [boundaries[m] for m, h in enumerate(hold) if h]
    return [boundaries[1], boundaries[-2]]


def check_hand_inside(lib: LoadedLibrary, sink: Sink) -> None:
    """LP064: a hand or finger inside another body part at a still moment."""
    skeleton = lib.skeleton
    if skeleton is None:
        return
    parts, verts, owner = pieces(skeleton)
    if not parts:
        return
    names = skeleton.names
    hands = [j for j, n in enumerate(names) if _HAND.search(n) and not _FINGER.search(n)]
    rest_r, rest_p = world(skeleton, skeleton.rest_rotations[None])
    holds = {m.name: [p.hold for p in m.phases] for m in lib.decl.motions}
    samples = gesture_samples(lib)
    times = [np.array(_still_times(g.boundaries, holds[g.motion])) for g in samples]
    if not samples:
        return
    local = np.concatenate([sampling.sample_rotations(g.track.times, g.track.rotations, t)
                            for g, t in zip(samples, times)])
    root = np.concatenate([sampling.sample_translations(g.track.times, g.track.translations, t)
                           for g, t in zip(samples, times)])
    rot, pos = world(skeleton, local, root)  # every still moment of every sample at once
    cuts = np.cumsum([len(t) for t in times])[:-1]
    for g, t, r, p in zip(samples, times, np.split(rot, cuts), np.split(pos, cuts)):
        hit = _first_hit(skeleton, hands, parts, verts, owner, rest_r[0], rest_p[0], r, p)
        if hit is not None:
            k, part, joint = hit
            sink.warning(codes.HAND_INSIDE, f"motion '{g.motion}', sample '{g.sample}': at "
                         f"{t[k]:g} s "
                         f"'{names[joint]}' is inside the body part '{names[part]}'", g.span,
                         hint="move the hand out of the body at this pose (keep the fingers "
                         "on the surface)")


def _first_hit(skeleton: Skeleton, hands: list[int], parts: list[Piece], verts: np.ndarray,
               owner: np.ndarray, r0: np.ndarray, p0: np.ndarray, rot: np.ndarray,
               pos: np.ndarray) -> tuple[int, int, int] | None:
    """(time index, piece joint, hand joint) of the first vertex inside, or None. Each
    hand joint's vertices are culled against every piece at once by bounding spheres."""
    joints = np.array([p[0] for p in parts])
    centres = np.array([p[3] for p in parts])
    radii = np.array([p[4] for p in parts])
    bind = quat.to_matrix(r0)  # (J, 3, 3)
    for k in range(len(rot)):
        now = quat.to_matrix(rot[k])  # (J, 3, 3) world rotations at this time
        # world -> bind space of joint j: x -> into[j] @ (x - pos[j]) + p0[j]
        into = bind @ np.swapaxes(now, 1, 2)
        for hand in hands:
            mine = _descendants(skeleton, hand)
            other = ~np.isin(joints, [*mine, int(skeleton.parents[hand])])
            for joint in sorted(mine):
                v = verts[owner == joint]
                if len(v) == 0:
                    continue
                # bind space of the vertex's joint -> world: x = out @ (v - p0) + pos
                out = now[joint] @ bind[joint].T
                x = (v - p0[joint]) @ out.T + pos[k, joint]  # (V, 3)
                middle = x.mean(axis=0)
                reach = float(np.linalg.norm(x - middle, axis=-1).max())
                back = np.einsum("pij,pj->pi", into[joints], middle - pos[k, joints]) \
                    + p0[joints]
                near = other & (np.linalg.norm(back - centres, axis=-1) < radii + reach)
                for i in np.flatnonzero(near):
                    part, normals, offsets = parts[i][:3]
                    b = (x - pos[k, part]) @ into[part].T + p0[part]
                    if np.any(np.all(b @ normals.T < offsets - DEPTH, axis=-1)):
                        return k, part, joint
    return None
