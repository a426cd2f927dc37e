"""The bundled character and motion library (mpmlc/resources/girl), checked from the files.

Uses pygltflib and numpy only (not mpmlc.motion), so it judges the data, not our reader.
"""

from __future__ import annotations

import importlib.util
import itertools
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pygltflib
import pytest

REPO = Path(__file__).resolve().parents[2]
RES = REPO / "mpmlc" / "resources" / "girl"
AUTHOR = REPO / "samples" / "characters" / "girl" / "author.py"

TRUNK = ["hips", "spine", "chest", "upperChest", "neck", "head"]
FINGERS = [f"{f}{s}" for f in ("Thumb", "Index", "Middle", "Ring", "Little")
           for s in ("Proximal", "Intermediate", "Distal")]
EXPECTED = set(TRUNK)
for side in ("left", "right"):
    EXPECTED |= {f"{side}{n}" for n in ["Shoulder", "UpperArm", "LowerArm", "Hand", *FINGERS,
                                        "UpperLeg", "LowerLeg", "Foot", "Toes"]}


# ------------------------------------------------------------------ small readers
def q_to_m(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def accessor(g: pygltflib.GLTF2, i: int) -> np.ndarray:
    acc = g.accessors[i]
    bv = g.bufferViews[acc.bufferView]
    n = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[acc.type]
    dt = {pygltflib.FLOAT: np.float32, pygltflib.UNSIGNED_BYTE: np.uint8,
          pygltflib.UNSIGNED_SHORT: np.uint16}[acc.componentType]
    start = (bv.byteOffset or 0) + (acc.byteOffset or 0)
    raw = np.frombuffer(g.binary_blob(), dtype=dt, count=acc.count * n, offset=start)
    return raw.reshape(acc.count, n).astype(np.float64)


class Skeleton:
    def __init__(self, g: pygltflib.GLTF2) -> None:
        self.names = [n.name for n in g.nodes if n.mesh is None]
        self.index = {n: i for i, n in enumerate(self.names)}
        self.parent: dict[str, str | None] = dict.fromkeys(self.names)
        for node in g.nodes:
            for c in node.children or []:
                self.parent[g.nodes[c].name] = node.name
        self.t = {n.name: np.array(n.translation or [0, 0, 0], float) for n in g.nodes
                  if n.mesh is None}
        self.r = {n.name: np.array(n.rotation or [0, 0, 0, 1], float) for n in g.nodes
                  if n.mesh is None}
        # parents first
        order: list[str] = []
        while len(order) < len(self.names):
            for n in self.names:
                if n not in order and (self.parent[n] is None or self.parent[n] in order):
                    order.append(n)
        self.order = order

    def world(self, rot: dict[str, np.ndarray] | None = None):
        """World rotation matrices and positions, local rotations overridden by ``rot``."""
        rot = rot or {}
        W, P = {}, {}
        for n in self.order:
            R = q_to_m(rot.get(n, self.r[n]))
            p = self.parent[n]
            if p is None:
                W[n], P[n] = R, self.t[n]
            else:
                W[n] = W[p] @ R
                P[n] = P[p] + W[p] @ self.t[n]
        return W, P


class Clip:
    def __init__(self, g: pygltflib.GLTF2, anim: pygltflib.Animation) -> None:
        self.name = anim.name
        self.tracks: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        for ch in anim.channels:
            s = anim.samplers[ch.sampler]
            assert s.interpolation == "LINEAR"
            assert ch.target.path == "rotation"
            self.tracks[g.nodes[ch.target.node].name] = (accessor(g, s.input)[:, 0],
                                                         accessor(g, s.output))
        times = [t for t, _ in self.tracks.values()]
        self.start = min(t[0] for t in times)
        self.end = max(t[-1] for t in times)

    def at(self, t: float) -> dict[str, np.ndarray]:
        out = {}
        for n, (ts, qs) in self.tracks.items():
            i = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(ts) - 2))
            u = float(np.clip((t - ts[i]) / (ts[i + 1] - ts[i]), 0, 1))
            q = qs[i] * (1 - u) + qs[i + 1] * u  # nlerp: enough between dense keys
            out[n] = q / np.linalg.norm(q)
        return out


def angle(q1: np.ndarray, q2: np.ndarray) -> float:
    return float(2 * np.arccos(np.clip(abs(np.dot(q1, q2)), 0.0, 1.0)))


# ------------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def girl() -> pygltflib.GLTF2:
    return pygltflib.GLTF2().load(str(RES / "girl.glb"))


@pytest.fixture(scope="module")
def footage() -> pygltflib.GLTF2:
    return pygltflib.GLTF2().load(str(RES / "footage.glb"))


@pytest.fixture(scope="module")
def skel(girl) -> Skeleton:
    return Skeleton(girl)


@pytest.fixture(scope="module")
def clips(footage) -> dict[str, Clip]:
    return {a.name: Clip(footage, a) for a in footage.animations}


@pytest.fixture(scope="module")
def library() -> ET.Element:
    return ET.parse(RES / "library.xml").getroot()


def samples(library, kind: str | None = None):
    for m in library.iter("Motion"):
        if kind is None or m.get("kind") == kind:
            phases = m.findall("Phase")
            for s in m.findall("Sample"):
                b = [float(x.get("time")) for x in s.findall("Boundary")]
                yield m, phases, s, b


# ------------------------------------------------------------------ skeleton and skin
def test_joint_names_and_count(girl, skel):
    assert set(skel.names) == EXPECTED
    assert len(skel.names) == 52
    skin = girl.skins[0]
    assert sorted(girl.nodes[j].name for j in skin.joints) == sorted(EXPECTED)
    assert [girl.nodes[i].name for i in girl.scenes[girl.scene].nodes
            if girl.nodes[i].mesh is None] == ["hips"]
    assert any(girl.nodes[i].mesh is not None for i in girl.scenes[girl.scene].nodes)
    assert not girl.animations


def test_size_facing_and_rest_pose(skel):
    _W, P = skel.world()
    assert abs(P["leftToes"][1]) < 0.05 and P["head"][1] > 1.35
    assert P["leftUpperArm"][0] > 0 > P["rightUpperArm"][0]  # her left on +X: faces +Z
    assert P["leftToes"][2] > P["leftFoot"][2]  # toes point forward (+Z)
    for side in ("left", "right"):  # arms hang down (A pose, not T pose)
        assert P[f"{side}Hand"][1] < P[f"{side}LowerArm"][1] < P[f"{side}UpperArm"][1] - 0.2


def test_inverse_bind_matrices_invert_world_rest(girl, skel):
    skin = girl.skins[0]
    ibm = accessor(girl, skin.inverseBindMatrices).reshape(-1, 4, 4).transpose(0, 2, 1)
    W, P = skel.world()
    for k, j in enumerate(skin.joints):
        n = girl.nodes[j].name
        M = np.eye(4)
        M[:3, :3], M[:3, 3] = W[n], P[n]
        assert np.allclose(ibm[k] @ M, np.eye(4), atol=1e-5), n


def test_mesh_is_skinned_rigidly_with_unit_normals(girl):
    prims = girl.meshes[0].primitives
    assert len(prims) >= 2 and all(p.material is not None for p in prims)
    for p in prims:
        w = accessor(girl, p.attributes.WEIGHTS_0)
        assert np.allclose(w.sum(axis=1), 1.0)
        nrm = accessor(girl, p.attributes.NORMAL)
        assert np.allclose(np.linalg.norm(nrm, axis=1), 1.0, atol=1e-5)
        assert accessor(girl, p.attributes.JOINTS_0).max() < 52
        pos = accessor(girl, p.attributes.POSITION)
        assert pos[:, 1].min() > -0.01 and pos[:, 1].max() < 1.7


def test_footage_has_the_same_skeleton(footage, skel):
    other = Skeleton(footage)
    assert other.names == skel.names and other.parent == skel.parent
    for n in skel.names:
        assert np.array_equal(other.t[n], skel.t[n]) and np.array_equal(other.r[n], skel.r[n])


# ------------------------------------------------------------------ library and footage
def test_every_sample_has_its_animation_and_valid_boundaries(library, clips):
    assert library.get("skeleton") == "girl.glb"
    names = {m.get("name") for m in library.iter("Motion")}
    assert {"hello", "beat", "show_size", "point", "fold_arms", "shrug", "breathe",
            "sway"} <= names
    for m, phases, s, b in samples(library):
        c = clips[s.get("animation")]
        assert len(b) == len(phases) + 1, s.get("name")
        assert b[0] == pytest.approx(c.start, abs=1e-6)
        assert b[-1] == pytest.approx(c.end, abs=1e-6)
        assert c.start - 1e-6 <= b[0] and b[-1] <= c.end + 1e-6
        assert all(b1 - b0 >= 1 / 60 for b0, b1 in itertools.pairwise(b)), s.get("name")
        if m.get("kind") == "gesture":
            assert len(phases) >= 3
            assert not any(p.get("vital") == "true" for p in (phases[0], phases[-1]))


def test_samples_of_a_motion_are_structurally_similar(library, clips):
    for m in library.iter("Motion"):
        sets = {frozenset(clips[s.get("animation")].tracks) for s in m.findall("Sample")}
        assert len(sets) == 1, m.get("name")
        adverbs = m.findall("Adverb")
        positions = []
        for s in m.findall("Sample"):
            pos = [float(v) for v in s.get("position").split()]
            assert len(pos) == len(adverbs)
            for v, a in zip(pos, adverbs):
                assert float(a.get("min")) <= v <= float(a.get("max"))
            positions.append(tuple(pos))
        assert len(set(positions)) == len(positions)


def test_beat_and_show_size_span_their_spaces(library):
    beat = next(m for m in library.iter("Motion") if m.get("name") == "beat")
    pos = {tuple(float(v) for v in s.get("position").split()) for s in beat.findall("Sample")}
    # the four corners of the volume x tempo box: a blend cannot extrapolate, so the
    # samples span each adverb's range
    assert {(0.0, 0.0), (0.0, 1.0), (10.0, 0.0), (10.0, 1.0)} <= pos
    show = next(m for m in library.iter("Motion") if m.get("name") == "show_size")
    assert {float(s.get("position")) for s in show.findall("Sample")} == {0.0, 0.5, 1.0}
    assert "stroke" in [p.get("name") for p in show.findall("Phase")]


def test_quaternion_keys_are_unit_and_sign_continuous(clips):
    for c in clips.values():
        for n, (ts, qs) in c.tracks.items():
            assert np.all(np.diff(ts) > 0), (c.name, n)
            assert np.allclose(np.linalg.norm(qs, axis=1), 1.0, atol=1e-5), (c.name, n)
            assert np.all(np.sum(qs[1:] * qs[:-1], axis=1) >= 0), (c.name, n)


def test_gestures_start_and_end_at_rest(library, clips, skel):
    for _m, _phases, s, b in samples(library, "gesture"):
        c = clips[s.get("animation")]
        for t in (b[0], b[-1]):
            pose = c.at(t)
            for n, q in pose.items():
                r = skel.r[n]
                assert min(np.abs(q - r).max(), np.abs(q + r).max()) < 1e-6, (c.name, n, t)


def test_fold_arms_hold_is_a_hold(library, clips):
    fold = next(m for m in library.iter("Motion") if m.get("name") == "fold_arms")
    flags = [(p.get("name"), p.get("vital") == "true", p.get("hold") == "true")
             for p in fold.findall("Phase")]
    assert flags == [("prepare", False, False), ("wind", True, False), ("folded", True, True),
                     ("unwind", True, False), ("return", False, False)]
    for s in fold.findall("Sample"):
        b = [float(x.get("time")) for x in s.findall("Boundary")]
        c = clips[s.get("animation")]
        h = 1 / 240
        p0, p1 = c.at(b[2]), c.at(b[3])
        for n in p0:
            assert angle(p0[n], p1[n]) < 1e-6, n
            for t in (b[2], b[3]):  # eased: (almost) no angular velocity at either end
                v = angle(c.at(t - h)[n], c.at(t + h)[n]) / (2 * h)
                assert v < 0.05, (n, t, v)


def test_secondary_loops_are_c1_at_the_seam(library, clips):
    for m, _phases, s, _b in samples(library, "secondary"):
        assert m.get("loop") == "true"
        c = clips[s.get("animation")]
        for n, (ts, qs) in c.tracks.items():
            assert np.allclose(qs[0], qs[-1], atol=1e-7), n
            v_end = (qs[-1] - qs[-2]) / (ts[-1] - ts[-2])
            v_start = (qs[1] - qs[0]) / (ts[1] - ts[0])
            assert np.allclose(v_end, v_start, atol=1e-3), n


ELBOW_TORSO = {"half_x": 0.125, "half_z": 0.085, "y0": 0.88, "y1": 1.36}


def inside_torso(p: np.ndarray, hips: np.ndarray) -> bool:
    x, y, z = p - [hips[0], 0.0, hips[2]]
    e = ELBOW_TORSO
    return e["y0"] < y < e["y1"] and (x / e["half_x"]) ** 2 + (z / e["half_z"]) ** 2 < 1.0


def test_hands_stay_outside_the_torso(library, clips, skel):
    for _m, _phases, s, b in samples(library, "gesture"):
        c = clips[s.get("animation")]
        for t in np.linspace(b[0], b[-1], 61):
            _W, P = skel.world(c.at(float(t)))
            for side in ("left", "right"):
                pts = [P[f"{side}Hand"], P[f"{side}IndexDistal"], P[f"{side}MiddleDistal"],
                       P[f"{side}ThumbDistal"], P[f"{side}LittleDistal"],
                       0.5 * (P[f"{side}LowerArm"] + P[f"{side}Hand"])]
                for p in pts:
                    assert not inside_torso(p, P["hips"]), (c.name, side, t, p)
                # hands raised to chest height are in front of the body, not behind it
                if P[f"{side}Hand"][1] > 0.95 and abs(P[f"{side}Hand"][0]) < 0.2:
                    assert P[f"{side}Hand"][2] > 0.08, (c.name, side, t)


# ------------------------------------------------------------------ generator
@pytest.fixture(scope="module")
def author():
    spec = importlib.util.spec_from_file_location("girl_author", AUTHOR)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # dataclasses look their module up while defining
    try:
        spec.loader.exec_module(mod)
        yield mod
    finally:
        del sys.modules[spec.name]


@pytest.mark.slow  # authors the whole character again
def test_generator_is_deterministic_and_matches_committed_files(author, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    author.build(a)
    author.build(b)
    for name in ("girl.glb", "girl.vrm", "footage.glb", "library.xml", "README.md"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
        assert (a / name).read_bytes() == (RES / name).read_bytes(), \
            f"{name} drifted from author.py: rerun samples/characters/girl/author.py"
