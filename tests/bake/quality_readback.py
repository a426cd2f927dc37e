"""Independent measurements of a baked girl, for tests/bake/test_motion_quality.py.

A GLB baked at --tolerance 0 has a key on every frame, so its channels are read as they
are; forward kinematics, twists, hinge planes and the mesh test are numpy here, written
apart from mpmlc's own evaluator (only the file reader `bake_readback` is shared).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from bake_readback import accessor, load


def matrices(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4) in glTF's (x, y, z, w)."""
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between rotation matrices (..., 3, 3)."""
    c = (np.einsum("...ij,...ij->...", a, b) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


def speed(r: np.ndarray, fps: float) -> np.ndarray:
    """Angular speed (F - 1,) in rad/s of a rotation track (F, 3, 3), frame to frame."""
    return angle(r[1:], r[:-1]) * fps


def _swing(d0: np.ndarray, d: np.ndarray) -> np.ndarray:
    """Per frame the shortest rotation (F, 3, 3) taking unit vector d0 (3,) onto d (F, 3)."""
    v = np.cross(d0, d)
    s = np.linalg.norm(v, axis=-1)
    c = d @ d0
    k = np.where(s[:, None] > 1e-12, v / np.maximum(s, 1e-12)[:, None], 0.0)
    kx = np.zeros((len(d), 3, 3))
    kx[:, 0, 1], kx[:, 0, 2], kx[:, 1, 2] = -k[:, 2], k[:, 1], -k[:, 0]
    kx = kx - np.swapaxes(kx, 1, 2)
    th = np.arctan2(s, c)[:, None, None]
    return np.eye(3) + np.sin(th) * kx + (1 - np.cos(th)) * kx @ kx


class Bake:
    """A baked GLB read back: local rotations (F, J, 4) per frame, world transforms."""

    def __init__(self, path: Path, trace: Path, fps: float) -> None:
        doc, blob = load(path)
        self.fps = fps
        self.events = json.loads(trace.read_text())["events"]
        self.joints: list[int] = doc["skins"][0]["joints"]
        self.names = [doc["nodes"][n]["name"] for n in self.joints]
        anim = doc["animations"][0]
        chans = {}
        for ch in anim["channels"]:
            sampler = anim["samplers"][ch["sampler"]]
            chans[(ch["target"]["node"], ch["target"]["path"])] = (
                accessor(doc, blob, sampler["input"]).astype(np.float64),
                accessor(doc, blob, sampler["output"]).astype(np.float64))
        self.times = max((t for t, _ in chans.values()), key=len)
        self.rest = np.array([doc["nodes"][n].get("rotation", [0, 0, 0, 1])
                              for n in self.joints], dtype=np.float64)
        self.local = np.repeat(self.rest[None], len(self.times), axis=0)
        for k, node in enumerate(self.joints):
            if (node, "rotation") in chans:
                t, q = chans[(node, "rotation")]
                assert len(t) == len(self.times)  # every frame a key (tolerance 0)
                self.local[:, k] = q / np.linalg.norm(q, axis=-1, keepdims=True)
        self.offsets = np.array([doc["nodes"][n].get("translation", [0, 0, 0])
                                 for n in self.joints], dtype=np.float64)
        parent_node = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
        index = {n: k for k, n in enumerate(self.joints)}
        self.parent = [index.get(parent_node.get(n, -1), -1) for n in self.joints]
        root_t = np.repeat(self.offsets[None, 0], len(self.times), axis=0)
        if (self.joints[0], "translation") in chans:
            root_t = chans[(self.joints[0], "translation")][1]
        self.world_r, self.world_p = self.fk(self.local, root_t)

    def fk(self, local: np.ndarray, root_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        frames, count = local.shape[:2]
        mats = matrices(local)
        world_r = np.zeros((frames, count, 3, 3))
        world_p = np.zeros((frames, count, 3))
        for k in range(count):
            p = self.parent[k]
            if p < 0:
                world_r[:, k], world_p[:, k] = mats[:, k], root_t
            else:
                world_r[:, k] = world_r[:, p] @ mats[:, k]
                world_p[:, k] = world_p[:, p] + world_r[:, p] @ self.offsets[k]
        return world_r, world_p

    def bind(self) -> tuple[np.ndarray, np.ndarray]:
        """World rotations (J, 3, 3) and positions (J, 3) of the rest (bind) pose."""
        r, p = self.fk(self.rest[None], self.offsets[None, 0])
        return r[0], p[0]

    def j(self, name: str) -> int:
        return self.names.index(name)

    def window(self, action: str) -> np.ndarray:
        """Frames of an action: from its start to its last phase's end."""
        times = [e["time"] for e in self.events if e.get("action") == action]
        return (self.times >= min(times)) & (self.times <= max(times))

    def forearm_twist(self, side: str) -> np.ndarray:
        """Signed radians (F,): the hand's turn about the forearm axis from rest, in the
        upper arm's frame, once the swing taking the rest forearm onto the current one is
        out. Whichever of the elbow and the wrist joint carries it, this is pronation and
        supination as an anatomist measures it."""
        lower, hand = self.j(f"{side}LowerArm"), self.j(f"{side}Hand")
        axis = self.offsets[hand] / np.linalg.norm(self.offsets[hand])
        chain = matrices(self.local[:, lower]) @ matrices(self.local[:, hand])
        rest = matrices(self.rest[lower]) @ matrices(self.rest[hand])
        d0 = matrices(self.rest[lower]) @ axis
        d = matrices(self.local[:, lower]) @ axis
        rel = chain @ np.swapaxes(_swing(d0, d) @ rest, -1, -2)  # a turn about d
        w = np.sqrt(np.maximum(1.0 + np.trace(rel, axis1=1, axis2=2), 1e-12)) / 2.0
        vec = np.stack([rel[:, 2, 1] - rel[:, 1, 2], rel[:, 0, 2] - rel[:, 2, 0],
                        rel[:, 1, 0] - rel[:, 0, 1]], -1) / (4.0 * w[:, None])
        return np.unwrap(2.0 * np.arctan2(np.einsum("fi,fi->f", vec, d), w))

    def hinge_offset(self, side: str) -> np.ndarray:
        """Degrees (F,) of the forearm out of the elbow's hinge plane (the plane of the
        upper arm and the forearm at rest, in the upper arm's frame)."""
        lower, hand = self.j(f"{side}LowerArm"), self.j(f"{side}Hand")
        upper_axis = self.offsets[lower] / np.linalg.norm(self.offsets[lower])
        fore_axis = self.offsets[hand] / np.linalg.norm(self.offsets[hand])
        normal = np.cross(upper_axis, matrices(self.rest[lower]) @ fore_axis)
        normal /= np.linalg.norm(normal)
        d = matrices(self.local[:, lower]) @ fore_axis
        return np.degrees(np.arcsin(np.clip(np.abs(d @ normal), 0.0, 1.0)))


HAND_PARTS = ("Hand", "Thumb", "Index", "Middle", "Ring", "Little")


class Body:
    """girl.glb's skinned mesh in bind space: per joint its vertices, and its closed convex
    pieces (each a connected set of triangles: the girl is a union of ellipsoids) as
    (joint, outward face normals (F, 3), face offsets (F,), centre (3,), radius, and the
    (3, 3) map of a point relative to the centre into a unit ball holding the piece)."""

    def __init__(self, model: Path) -> None:
        doc, blob = load(model)
        verts, owners = [], []
        self.pieces: list[tuple[int, np.ndarray, np.ndarray, np.ndarray, float, np.ndarray]] = []
        for prim in doc["meshes"][0]["primitives"]:
            pos = accessor(doc, blob, prim["attributes"]["POSITION"]).astype(np.float64)
            joint = accessor(doc, blob, prim["attributes"]["JOINTS_0"])[:, 0].astype(np.int64)
            tri = accessor(doc, blob, prim["indices"]).astype(np.int64).reshape(-1, 3)
            label = np.arange(len(pos))
            while True:  # connected components: propagate the lowest label to a fixpoint
                low = label[tri].min(axis=1)
                before = label.copy()
                for c in range(3):
                    np.minimum.at(label, tri[:, c], low)
                label = label[label]
                if np.array_equal(label, before):
                    break
            piece_of_tri = label[tri[:, 0]]
            for piece in np.unique(piece_of_tri):
                t = tri[piece_of_tri == piece]
                a, b, c = pos[t[:, 0]], pos[t[:, 1]], pos[t[:, 2]]
                n = np.cross(b - a, c - a)
                ok = np.linalg.norm(n, axis=-1) > 1e-12
                n = n[ok] / np.linalg.norm(n[ok], axis=-1, keepdims=True)
                centre = pos[np.unique(t)].mean(axis=0)
                off = np.einsum("fi,fi->f", n, a[ok])
                # every 16th face first, so that a chunk of faces spans the whole piece
                order = np.argsort(np.arange(len(n)) % 16, kind="stable")
                n, off = n[order], off[order]
                flip = n @ centre > off  # normals point outward
                n[flip], off[flip] = -n[flip], -off[flip]
                corners = pos[np.unique(t)] - centre
                radius = float(np.linalg.norm(corners, axis=-1).max())
                # an ellipsoid through the corners' extremes contains their convex hull:
                # a cheap first test before the faces
                _, axes = np.linalg.eigh(corners.T @ corners)
                semi = np.abs(corners @ axes).max(axis=0)
                shape = axes / semi
                shape /= np.sqrt(np.max(np.sum((corners @ shape) ** 2, axis=-1)))
                self.pieces.append((int(joint[t[0, 0]]), n, off, centre, radius, shape))
            verts.append(pos)
            owners.append(joint)
        self.verts, self.owners = np.concatenate(verts), np.concatenate(owners)

    def hand_inside(self, b: Bake, side: str) -> list[tuple[str, str, float]]:
        """(body part, hand joint, time) of every frame where a vertex of that hand (palm
        or finger) is inside a piece of another body part (its own hand and forearm
        aside). Culled by bounding spheres per joint pair, so it stays cheap."""
        r0, p0 = b.bind()
        hand = [k for k, n in enumerate(b.names) if n.startswith(side)
                and any(f in n for f in HAND_PARTS)]
        skip = set(hand) | {b.j(f"{side}LowerArm")}
        found = []
        pieces = [piece for piece in self.pieces if piece[0] not in skip]
        joints = [piece[0] for piece in pieces]
        # per piece and frame: world into the piece's bind space, x -> rot @ x + shift
        rot = np.einsum("pij,pfkj->pfik", r0[joints], b.world_r[:, joints].swapaxes(0, 1))
        shift = p0[joints][:, None] - np.einsum("pfij,pfj->pfi", rot,
                                                b.world_p[:, joints].swapaxes(0, 1))
        for o in hand:
            v = self.verts[self.owners == o]
            if len(v) == 0:
                continue
            v_centre = v.mean(axis=0)
            v_radius = float(np.linalg.norm(v - v_centre, axis=-1).max())
            vc_world = np.einsum("fij,j->fi", b.world_r[:, o], r0[o].T @ (v_centre - p0[o])) \
                + b.world_p[:, o]
            vc = (rot @ vc_world[None, :, :, None])[..., 0] + shift  # (P, F, 3)
            for p, (joint, normals, offsets, centre, _, shape) in enumerate(pieces):
                # the owner's bounding sphere against the piece's ellipsoid, grown by it
                grow = 1.0 + v_radius * np.linalg.norm(shape, 2)
                frames = np.flatnonzero(np.sum(((vc[p] - centre) @ shape) ** 2, axis=-1)
                                        < grow * grow)
                # and against the piece's faces: all of it beyond one of them is outside
                beyond = (vc[p, frames] @ normals.T - offsets).max(axis=1)
                frames = frames[beyond < v_radius]
                if frames.size == 0:
                    continue
                # per frame, o's bind space into the piece's: pb = a @ v + c
                a = rot[p, frames] @ b.world_r[frames, o] @ r0[o].T
                c = np.einsum("fij,fj->fi", rot[p, frames], b.world_p[frames, o]) \
                    + shift[p, frames] - a @ p0[o]
                e = (shape.T @ a).reshape(-1, 3) @ v.T  # (frames * 3, V)
                e = e.reshape(len(frames), 3, -1) + ((c - centre) @ shape)[:, :, None]
                f_idx, v_idx = np.nonzero(np.sum(e * e, axis=1) < 1.0)
                if f_idx.size == 0:
                    continue
                pb = (a[f_idx] @ v[v_idx][:, :, None])[..., 0] + c[f_idx]
                keep = np.arange(len(pb))
                for chunk in range(0, len(offsets), 32):  # faces spread over the surface
                    n, d = normals[chunk:chunk + 32], offsets[chunk:chunk + 32]
                    keep = keep[np.all(pb[keep] @ n.T < d - 1e-4, axis=-1)]
                found += [(b.names[joint], b.names[o], float(b.times[f]))
                          for f in np.unique(frames[f_idx[keep]])]
        return found
