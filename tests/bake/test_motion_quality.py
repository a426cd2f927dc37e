"""Motion that looks human (issue 15), read back from baked GLBs at 120 fps.

Every bundled gesture (each adverb sample's end of range, one after the other, so that
transitions join them) and the sample presentations are baked once per module through
the CLI; the checks read the files with their own forward kinematics (numpy on the
nodes' TRS and the animation's keys: every frame is a key at --tolerance 0), not with
mpmlc's evaluator:

- forearm and hand peak angular speed (local, frame to frame) at most 15 rad/s (a clean
  human forearm in the Greta and CMU capture peaks near 14);
- forearm twist from rest (pronation: the hand's turn about the forearm axis, the elbow's
  hinge swing taken out) at most 95 degrees;
- the forearm at most 5 degrees out of the elbow's hinge plane (the plane of the upper
  arm and the forearm at rest), in gestures, blends and transitions;
- no vertex of a hand (palm or finger) inside the mesh of another body part (the skinned
  mesh of girl.glb, each part a union of closed convex ellipsoids);
- the head's peak angular speed (world) in each gesture at least 0.4 rad/s;
- the two hands' idle motions differ (not mirror images);
- show_size: the hands' separation at the hold grows with size at 11 sizes in [0, 1].
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from bake_readback import accessor, load
from mpmlc.cli import main
from mpmlc.paths import bundled_resources

ROOT = Path(__file__).resolve().parents[2]
FPS = 120.0
GESTURES = ('hello", energy=0', 'hello", energy=1', 'beat", volume=0, tempo=0',
            'beat", volume=10, tempo=1', 'show_size", size=0', 'show_size", size=1',
            'point"', 'fold_arms"', 'shrug"')
SIZES = [round(0.1 * k, 1) for k in range(11)]


def _document(actions: list[str]) -> str:
    body = "\n".join(f"      <Action>{a}</Action>" for a in actions)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<MPML3D version="1.0">\n'
            '  <Head><Scene name="q"><Entity type="human" name="yuki" resourcePath="girl"/>'
            '</Scene></Head>\n  <Body startImmediately="t">\n    <Task name="t" priority="0">\n'
            f"{body}\n    </Task>\n  </Body>\n</MPML3D>\n")


class Bake:
    """A baked GLB read back: local rotations (F, J, 4) per frame, world transforms."""

    def __init__(self, path: Path, trace: Path) -> None:
        doc, blob = load(path)
        self.doc, self.blob = doc, blob
        self.events = json.loads(trace.read_text())["events"]
        skin = doc["skins"][0]
        self.joints: list[int] = skin["joints"]
        self.names = [doc["nodes"][n]["name"] for n in self.joints]
        anim = doc["animations"][0]
        times = None
        rest = np.array([doc["nodes"][n].get("rotation", [0, 0, 0, 1]) for n in self.joints],
                        dtype=np.float64)
        chans = {}
        for ch in anim["channels"]:
            sampler = anim["samplers"][ch["sampler"]]
            t = accessor(doc, blob, sampler["input"]).astype(np.float64)
            if times is None or len(t) > len(times):
                times = t
            chans[(ch["target"]["node"], ch["target"]["path"])] = (
                t, accessor(doc, blob, sampler["output"]).astype(np.float64))
        assert times is not None
        self.times = times
        self.local = np.repeat(rest[None], len(times), axis=0)
        for k, node in enumerate(self.joints):
            if (node, "rotation") in chans:
                t, q = chans[(node, "rotation")]
                assert len(t) == len(times)  # every frame a key (tolerance 0)
                self.local[:, k] = q / np.linalg.norm(q, axis=-1, keepdims=True)
        self.rest = rest
        offsets = np.array([doc["nodes"][n].get("translation", [0, 0, 0]) for n in self.joints])
        parent_node = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
        index = {n: k for k, n in enumerate(self.joints)}
        self.parent = [index.get(parent_node.get(n, -1), -1) for n in self.joints]
        self.offsets = offsets
        root_t = np.repeat(offsets[None, 0], len(times), axis=0)
        if (self.joints[0], "translation") in chans:
            root_t = chans[(self.joints[0], "translation")][1]
        self.world_r, self.world_p = self._fk(self.local, root_t)

    def _fk(self, local: np.ndarray, root_t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        frames, count = local.shape[:2]
        mats = _matrices(local)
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

    def j(self, name: str) -> int:
        return self.names.index(name)

    def window(self, action: str) -> np.ndarray:
        """Frames of a gesture action: from its start to its last phase's end."""
        times = [e["time"] for e in self.events if e.get("action") == action]
        return (self.times >= min(times)) & (self.times <= max(times))


def _matrices(q: np.ndarray) -> np.ndarray:
    x, y, z, w = np.moveaxis(q, -1, 0)
    return np.stack([
        np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
        np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
        np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
    ], -2)


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Angle between rotation matrices (..., 3, 3)."""
    c = (np.einsum("...ij,...ij->...", a, b) - 1.0) / 2.0
    return np.arccos(np.clip(c, -1.0, 1.0))


def _bake(tmp: Path, name: str, text: str | None, source: Path | None = None,
          extra: tuple[str, ...] = ()) -> Bake:
    path = source if source is not None else tmp / f"{name}.mpml"
    if text is not None:
        path.write_text(text, encoding="utf-8")
    out, trace = tmp / f"{name}.glb", tmp / f"{name}.json"
    result = CliRunner().invoke(main, ["bake", str(path), "-o", str(out), "--fps", str(FPS),
                                       "--trace", str(trace), "-q", *extra])
    assert result.exit_code == 0, result.output
    return Bake(out, trace)


@pytest.fixture(scope="module")
def bakes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Bake]:
    tmp = tmp_path_factory.mktemp("quality")
    # each gesture from rest and back (entry and exit played), and the same gestures
    # one after the other (joined by transitions)
    out = {"gestures": _bake(tmp, "gestures", _document(
        [a for g in GESTURES for a in (f'yuki.gesture("{g})', "yuki.wait(0.4)")]))}
    out["sequence"] = _bake(tmp, "sequence", _document(
        [f'yuki.gesture("{g})' for g in GESTURES]))
    out["idle"] = _bake(tmp, "idle", _document(["yuki.wait(9)"]))
    out["sizes"] = _bake(tmp, "sizes", _document(
        [a for s in SIZES for a in (f'yuki.gesture("show_size", size={s})', "yuki.wait(0.6)")]))
    for sample, extra in (("interruption", ("--event", "user_waves@6.5")), ("dialogue", ())):
        out[sample] = _bake(tmp, sample, None,
                            ROOT / "samples" / "presentations" / f"{sample}.mpml", extra)
    return out


def _arms(b: Bake) -> list[tuple[str, float]]:
    return [("left", 1.0), ("right", -1.0)]  # the girl's left hand is on +X


def test_forearm_and_hand_peak_speed(bakes: dict[str, Bake]) -> None:
    for name, b in bakes.items():
        for side, _ in _arms(b):
            for joint in ("LowerArm", "Hand"):
                r = _matrices(b.local[:, b.j(f"{side}{joint}")])
                speed = _angle(r[1:], r[:-1]) * FPS
                assert speed.max() <= 15.0, (name, side, joint, speed.max())


def _forearm_twist(b: Bake, side: str) -> np.ndarray:
    """Degrees (F,): the hand's turn about the forearm axis from rest, in the upper
    arm's frame, with the swing that takes the rest forearm onto the current one out."""
    lower, hand = b.j(f"{side}LowerArm"), b.j(f"{side}Hand")
    axis = b.offsets[hand] / np.linalg.norm(b.offsets[hand])
    chain = _matrices(b.local[:, lower]) @ _matrices(b.local[:, hand])
    rest = _matrices(b.rest[lower]) @ _matrices(b.rest[hand])
    d = _matrices(b.local[:, lower]) @ axis
    d0 = _matrices(b.rest[lower]) @ axis
    out = []
    for c, dd in zip(chain, d):
        v = np.cross(d0, dd)
        s, co = np.linalg.norm(v), float(np.dot(d0, dd))
        swing = _rotvec(v / s * np.arctan2(s, co)) if s > 1e-12 else np.eye(3)
        rel = c @ (swing @ rest).T  # a rotation about (mostly) dd
        # twist angle about dd: from the rotation's quaternion
        w = np.sqrt(max(1.0 + np.trace(rel), 1e-12)) / 2.0
        vec = np.array([rel[2, 1] - rel[1, 2], rel[0, 2] - rel[2, 0], rel[1, 0] - rel[0, 1]])
        vec /= 4.0 * w
        out.append(np.degrees(2.0 * np.arctan2(np.dot(vec, dd), w)))
    return np.abs(np.array(out))


def _rotvec(v: np.ndarray) -> np.ndarray:
    th = np.linalg.norm(v)
    k = v / th
    kx = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * kx + (1 - np.cos(th)) * kx @ kx


def test_forearm_twist_stays_in_the_human_range(bakes: dict[str, Bake]) -> None:
    for name, b in bakes.items():
        for side, _ in _arms(b):
            twist = _forearm_twist(b, side)
            assert twist.max() <= 95.0, (name, side, twist.max())


def test_elbows_stay_in_their_hinge_plane(bakes: dict[str, Bake]) -> None:
    for name, b in bakes.items():
        for side, _ in _arms(b):
            lower, hand = b.j(f"{side}LowerArm"), b.j(f"{side}Hand")
            upper_axis = b.offsets[lower] / np.linalg.norm(b.offsets[lower])
            fore_axis = b.offsets[hand] / np.linalg.norm(b.offsets[hand])
            rest_dir = _matrices(b.rest[lower]) @ fore_axis  # in the upper arm's frame
            normal = np.cross(upper_axis, rest_dir)
            normal /= np.linalg.norm(normal)
            d = _matrices(b.local[:, lower]) @ fore_axis
            off = np.degrees(np.arcsin(np.clip(np.abs(d @ normal), 0.0, 1.0)))
            assert off.max() <= 5.0, (name, side, off.max())


def test_head_moves_in_every_gesture(bakes: dict[str, Bake]) -> None:
    b = bakes["gestures"]
    head = b.world_r[:, b.j("head")]
    speed = np.append(_angle(head[1:], head[:-1]) * FPS, 0.0)
    for g in GESTURES:
        action = f'yuki.gesture("{g})'
        assert speed[b.window(action)].max() >= 0.4, (g, speed[b.window(action)].max())


def test_the_idle_hands_move_differently(bakes: dict[str, Bake]) -> None:
    b = bakes["idle"]
    left = b.world_p[:, b.j("leftHand")] - b.world_p[0, b.j("leftHand")]
    right = b.world_p[:, b.j("rightHand")] - b.world_p[0, b.j("rightHand")]
    mirrored = right * np.array([-1.0, 1.0, 1.0])
    rms = np.sqrt(np.mean(left ** 2))
    assert rms > 1e-3  # the idle hands move (mm)
    assert np.sqrt(np.mean((left - mirrored) ** 2)) > 0.3 * rms


def test_show_size_separation_grows_with_size(bakes: dict[str, Bake]) -> None:
    b = bakes["sizes"]
    seps = []
    for s in SIZES:
        action = f'yuki.gesture("show_size", size={s})'
        hold = [e["time"] for e in b.events if e.get("action") == action
                and e.get("event") == "phase" and e.get("phase") == "hold"]
        frame = int(np.argmin(np.abs(b.times - (hold[0] + 0.1))))
        seps.append(float(np.linalg.norm(b.world_p[frame, b.j("leftHand")]
                                         - b.world_p[frame, b.j("rightHand")])))
    assert np.all(np.diff(seps) > 0.0), np.round(seps, 3).tolist()


Piece = tuple[int, np.ndarray, np.ndarray, np.ndarray, float]


def _parts() -> tuple[np.ndarray, np.ndarray, list[Piece]]:
    """girl.glb's mesh in bind space: vertices (V, 3), their joint (V,), and its closed
    convex pieces as (joint, face normals (F, 3), face offsets (F,), centre, radius)."""
    doc, blob = load(bundled_resources() / "girl" / "girl.glb")
    verts, owners, pieces = [], [], []
    for prim in doc["meshes"][0]["primitives"]:
        pos = accessor(doc, blob, prim["attributes"]["POSITION"]).astype(np.float64)
        joint = accessor(doc, blob, prim["attributes"]["JOINTS_0"])[:, 0].astype(np.int64)
        tri = accessor(doc, blob, prim["indices"]).astype(np.int64).reshape(-1, 3)
        # pieces: connected components of triangles (each ellipsoid is one)
        label = np.arange(len(pos))
        for _ in range(64):
            low = np.minimum(np.minimum(label[tri[:, 0]], label[tri[:, 1]]), label[tri[:, 2]])
            changed = False
            for c in range(3):
                new = np.minimum(label[tri[:, c]], low)
                if np.any(new < label[tri[:, c]]):
                    changed = True
                np.minimum.at(label, tri[:, c], new)
            label = label[label]
            if not changed:
                break
        piece_of_tri = label[tri[:, 0]]
        for piece in np.unique(piece_of_tri):
            t = tri[piece_of_tri == piece]
            a, b_, c = pos[t[:, 0]], pos[t[:, 1]], pos[t[:, 2]]
            n = np.cross(b_ - a, c - a)
            ok = np.linalg.norm(n, axis=-1) > 1e-12
            n = n[ok] / np.linalg.norm(n[ok], axis=-1, keepdims=True)
            centre = pos[np.unique(t)].mean(axis=0)
            off = np.einsum("fi,fi->f", n, a[ok])
            flip = np.einsum("fi,i->f", n, centre) > off  # make normals point outward
            n[flip], off[flip] = -n[flip], -off[flip]
            radius = float(np.linalg.norm(pos[np.unique(t)] - centre, axis=-1).max())
            pieces.append((int(joint[t[0, 0]]), n, off, centre, radius))
        verts.append(pos)
        owners.append(joint)
    return np.concatenate(verts), np.concatenate(owners), pieces


def test_no_hand_vertex_inside_another_body_part(bakes: dict[str, Bake]) -> None:
    verts, owners, pieces = _parts()
    for name, b in bakes.items():
        rest_r, rest_p = b._fk(b.rest[None], np.asarray(b.offsets[None, 0]))
        r0, p0 = rest_r[0], rest_p[0]  # the bind pose (girl.glb's rest)
        for side in ("left", "right"):
            hand = {k for k, n in enumerate(b.names) if n.startswith(side) and any(
                f in n for f in ("Hand", "Thumb", "Index", "Middle", "Ring", "Little"))}
            near = hand | {b.j(f"{side}LowerArm")}
            mine = np.isin(owners, sorted(hand))
            v, o = verts[mine], owners[mine]
            local = np.einsum("vji,vj->vi", r0[o], v - p0[o])  # in each vertex's joint frame
            centre = b.world_p[:, b.j(f"{side}Hand")]  # the hand is within 0.2 m of it
            for joint, normals, offsets, c_bind, radius in pieces:
                if joint in near:
                    continue
                c_local = r0[joint].T @ (c_bind - p0[joint])
                c_world = np.einsum("fij,j->fi", b.world_r[:, joint], c_local) \
                    + b.world_p[:, joint]
                frames = np.flatnonzero(np.linalg.norm(c_world - centre, axis=-1)
                                        < radius + 0.2)
                if frames.size == 0:
                    continue
                world = np.einsum("fvij,vj->fvi", b.world_r[frames][:, o], local) \
                    + b.world_p[frames][:, o]
                rel = world - b.world_p[frames, joint][:, None]
                pl = np.einsum("fji,fvj->fvi", b.world_r[frames, joint], rel)
                pb = pl @ r0[joint].T + p0[joint]  # back into bind space
                close = np.linalg.norm(pb - c_bind, axis=-1) < radius
                f_idx, v_idx = np.nonzero(close)
                if f_idx.size == 0:
                    continue
                pts = pb[f_idx, v_idx]
                inside = np.all(pts @ normals.T < offsets - 1e-4, axis=-1)
                assert not inside.any(), (name, side, b.names[joint], b.names[
                    int(o[v_idx[inside][0]])], float(b.times[frames[f_idx[inside][0]]]))
