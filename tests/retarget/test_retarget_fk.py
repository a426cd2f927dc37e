"""The Done-when check of issue 12: a character unlike the girl plays the girl's gestures
with the girl's world-space bone directions, by forward kinematics from the baked GLBs.

The test character (tests/retarget/character_gen.py) has Mixamo names, is 1.3 times
taller with longer arms, rests in a T-pose and has other bone-local axes. Both bakes
are read back from their files (node rest transforms, the animation's keys, the skins'
inverse bind matrices); directions and positions come from forward kinematics here.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from tests.retarget.character_gen import mixamo_name, write_glb

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bake"))
from bake_readback import load, read_bake  # noqa: E402

GESTURES = ('gesture("hello")', 'gesture("beat", volume=8, tempo=0.3)',
            'gesture("show_size", size=0.9)', 'gesture("point")', 'gesture("fold_arms")',
            'gesture("shrug")', 'gesture("hello", energy=0.9)')
DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head><Scene name="S"><Entity type="human" name="a" resourcePath="{model}"/></Scene></Head>
  <Body startImmediately="all">
    <Task name="all" priority="0">
{actions}
    </Task>
  </Body>
</MPML3D>
"""
# (bone, the joint its direction points to); hands point at the middle finger's base
BONES = (("leftUpperArm", "leftLowerArm"), ("leftLowerArm", "leftHand"),
         ("leftHand", "leftMiddleProximal"), ("rightUpperArm", "rightLowerArm"),
         ("rightLowerArm", "rightHand"), ("rightHand", "rightMiddleProximal"),
         ("spine", "chest"), ("neck", "head"))


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz],
                    axis=-1)


def _qrot(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _to_quat(m: np.ndarray) -> np.ndarray:
    """A rotation matrix (3, 3) as a quaternion (x, y, z, w)."""
    w = np.sqrt(max(1.0 + np.trace(m), 1e-12)) / 2.0
    if w > 0.1:
        return np.array([(m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w),
                         (m[1, 0] - m[0, 1]) / (4 * w), w])
    i = int(np.argmax(np.diag(m)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = np.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-12)) * 2.0
    q = np.zeros(4)
    q[i] = s / 4
    q[j] = (m[j, i] + m[i, j]) / s
    q[k] = (m[k, i] + m[i, k]) / s
    q[3] = (m[k, j] - m[j, k]) / s
    return q


class Posed:
    """World positions and rotations of every joint at every key time of a bake."""

    def __init__(self, path: Path, times: np.ndarray | None = None) -> None:
        doc, blob = load(path)
        (entity,) = read_bake(path, times).values()
        skin = doc["skins"][0]
        joints = skin["joints"]
        parent_of = {c: p for p, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
        self.names = entity.joints
        self.times = entity.times
        frames = self.times.size
        rot = np.empty((frames, len(joints), 4))
        pos = np.empty((frames, len(joints), 3))
        for k, j in enumerate(joints):
            local_t = np.array(doc["nodes"][j].get("translation", [0, 0, 0]), dtype=float)
            p = parent_of.get(j)
            if p in joints:
                pk = joints.index(p)
                rot[:, k] = _qmul(rot[:, pk], entity.rotations[:, k])
                pos[:, k] = pos[:, pk] + _qrot(rot[:, pk], local_t)
            else:  # the root: under the entity's node (identity here)
                assert not doc["nodes"][p].get("rotation") and not doc["nodes"][p].get("translation")
                rot[:, k] = entity.rotations[:, k]
                pos[:, k] = entity.root_translation
        self.rotations, self.positions = rot, pos
        # the bind pose: the inverse of each inverse bind matrix (column-major in the file)
        acc = doc["accessors"][skin["inverseBindMatrices"]]
        view = doc["bufferViews"][acc["bufferView"]]
        ibm = np.frombuffer(blob, np.float32, count=16 * acc["count"],
                            offset=view.get("byteOffset", 0) + acc.get("byteOffset", 0))
        bind = np.linalg.inv(np.swapaxes(ibm.reshape(-1, 4, 4), 1, 2).astype(np.float64))
        self.bind_rotations = np.array([_to_quat(m[:3, :3] / np.linalg.norm(m[:3, :3], axis=0))
                                        for m in bind])
        self.bind_positions = bind[:, :3, 3]

    def at(self, name: str) -> np.ndarray:
        return self.positions[:, self.names.index(name)]

    def direction(self, a: str, b: str) -> np.ndarray:
        d = self.at(b) - self.at(a)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def turned_up(self, name: str) -> np.ndarray:
        """World 'up' at bind, carried by the joint's rotation since its bind pose."""
        k = self.names.index(name)
        inv_bind = self.bind_rotations[k] * np.array([-1, -1, -1, 1])
        return _qrot(_qmul(self.rotations[:, k], inv_bind), np.array([0.0, 1.0, 0.0]))

    def arm_length(self, upper: str, lower: str, hand: str) -> float:
        idx = [self.names.index(n) for n in (upper, lower, hand)]
        p = self.bind_positions[idx]
        return float(np.linalg.norm(p[1] - p[0]) + np.linalg.norm(p[2] - p[1]))


def _arm(side: str, mixamo: bool) -> tuple[str, str, str]:
    names = (side + "UpperArm", side + "LowerArm", side + "Hand")
    return tuple(mixamo_name(n) for n in names) if mixamo else names  # type: ignore[return-value]


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


@pytest.fixture(scope="module")
def bakes(tmp_path_factory: pytest.TempPathFactory) -> tuple[Posed, Posed, Path]:
    folder = tmp_path_factory.mktemp("retarget")
    (folder / "tester").mkdir()
    write_glb(folder / "tester" / "tester.glb")
    # each gesture from rest back to rest (a wait between them): a transition from one
    # gesture into the next lasts as eq. 5 says with the body's own limb lengths, which
    # differ here by design, so the two bodies would part in time
    actions = "\n".join(f"      <Action>a.{g}</Action>\n      <Action>a.wait(2.5)</Action>"
                        for g in GESTURES)
    out = {}
    for model in ("girl", "tester"):
        doc = folder / f"{model}.mpml"
        doc.write_text(DOCUMENT.format(model=model, actions=actions), encoding="utf-8")
        result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(folder / f"{model}.glb")])
        assert result.exit_code == 0, result.output
        out[model] = folder / f"{model}.glb"
    girl = Posed(out["girl"])
    return girl, Posed(out["tester"], girl.times), out["tester"]


def test_the_tester_is_unlike_the_girl(bakes: tuple[Posed, Posed, Path]) -> None:
    girl, tester, _ = bakes
    assert tester.names[0] == mixamo_name("hips") == "mixamorig:Hips"
    g_height = girl.bind_positions[girl.names.index("head")][1]
    t_height = tester.bind_positions[tester.names.index("mixamorig:Head")][1]
    assert abs(t_height / g_height - 1.3) < 0.01
    assert tester.arm_length(*_arm("left", True)) / girl.arm_length(*_arm("left", False)) > 1.5
    # T-pose at bind: the upper arm is horizontal; the girl's hangs down
    t_dir = tester.bind_positions[tester.names.index("mixamorig:LeftForeArm")] - \
        tester.bind_positions[tester.names.index("mixamorig:LeftArm")]
    g_dir = girl.bind_positions[girl.names.index("leftLowerArm")] - \
        girl.bind_positions[girl.names.index("leftUpperArm")]
    assert abs(t_dir[1]) < 1e-3 * np.linalg.norm(t_dir) and g_dir[1] < -0.5 * np.linalg.norm(g_dir)
    # other bone-local axes: the bind rotations differ from the girl's by tens of degrees
    diff = [_angle(_qrot(tester.bind_rotations[tester.names.index(mixamo_name(n))],
                         np.array([1.0, 0, 0])),
                   _qrot(girl.bind_rotations[girl.names.index(n)], np.array([1.0, 0, 0])))
            for n in ("hips", "leftLowerArm", "head")]
    assert min(diff) > 20


def test_bone_directions_match_the_girl_within_2_degrees(bakes: tuple[Posed, Posed, Path]) -> None:
    girl, tester, _ = bakes
    assert girl.times.size > 300
    for a, b in BONES:
        got = _angle(girl.direction(a, b), tester.direction(mixamo_name(a), mixamo_name(b)))
        assert got.max() < 2.0, (a, float(got.max()), float(girl.times[int(got.argmax())]))
    got = _angle(girl.turned_up("head"), tester.turned_up(mixamo_name("head")))
    assert got.max() < 2.0, ("head", float(got.max()))
    moved = _angle(girl.direction("rightUpperArm", "rightLowerArm"),
                   girl.direction("rightUpperArm", "rightLowerArm")[:1])
    assert moved.max() > 60  # the gestures do move the arms: the check is not vacuous


def test_hands_sit_where_the_girls_do_in_arm_lengths(bakes: tuple[Posed, Posed, Path]) -> None:
    girl, tester, _ = bakes
    for side in ("left", "right"):
        gu, _, gh = _arm(side, False)
        tu, _, th = _arm(side, True)
        g = (girl.at(gh) - girl.at(gu)) / girl.arm_length(*_arm(side, False))
        t = (tester.at(th) - tester.at(tu)) / tester.arm_length(*_arm(side, True))
        off = np.linalg.norm(g - t, axis=-1)
        assert off.max() < 0.03, (side, float(off.max()))
