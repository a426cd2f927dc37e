"""The Done-when check of issue 12: a character unlike the girl plays the girl's gestures
with the girl's world-space bone directions, by forward kinematics from the baked GLBs.

The test character (tests/retarget/character_gen.py) has Mixamo names, is 1.3 times
taller with longer arms, rests in a T-pose and has other bone-local axes. Both bakes
are read back from their files (node rest transforms, the animation's keys, the skins'
inverse bind matrices); directions and positions come from forward kinematics here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from tests.retarget.character_gen import mixamo_name, write_glb
from tests.retarget.fk import Posed, angle_deg, rotate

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


def arm(side: str, mixamo: bool) -> tuple[str, str, str]:
    names = (side + "UpperArm", side + "LowerArm", side + "Hand")
    return tuple(mixamo_name(n) for n in names) if mixamo else names  # type: ignore[return-value]


def test_the_tester_is_unlike_the_girl(bakes: tuple[Posed, Posed, Path]) -> None:
    girl, tester, _ = bakes
    assert tester.names[0] == mixamo_name("hips") == "mixamorig:Hips"
    g_height = girl.bind_positions[girl.names.index("head")][1]
    t_height = tester.bind_positions[tester.names.index("mixamorig:Head")][1]
    assert abs(t_height / g_height - 1.3) < 0.01
    assert tester.arm_length(*arm("left", True)) / girl.arm_length(*arm("left", False)) > 1.5
    # T-pose at bind: the upper arm is horizontal; the girl's hangs down
    t_dir = tester.bind_positions[tester.names.index("mixamorig:LeftForeArm")] - \
        tester.bind_positions[tester.names.index("mixamorig:LeftArm")]
    g_dir = girl.bind_positions[girl.names.index("leftLowerArm")] - \
        girl.bind_positions[girl.names.index("leftUpperArm")]
    assert abs(t_dir[1]) < 1e-3 * np.linalg.norm(t_dir) and g_dir[1] < -0.5 * np.linalg.norm(g_dir)
    # other bone-local axes: the bind rotations differ from the girl's by tens of degrees
    diff = [angle_deg(rotate(tester.bind_rotations[tester.names.index(mixamo_name(n))],
                         np.array([1.0, 0, 0])),
                   rotate(girl.bind_rotations[girl.names.index(n)], np.array([1.0, 0, 0])))
            for n in ("hips", "leftLowerArm", "head")]
    assert min(diff) > 20


def test_bone_directions_match_the_girl_within_2_degrees(bakes: tuple[Posed, Posed, Path]) -> None:
    girl, tester, _ = bakes
    assert girl.times.size > 300
    for a, b in BONES:
        got = angle_deg(girl.direction(a, b), tester.direction(mixamo_name(a), mixamo_name(b)))
        assert got.max() < 2.0, (a, float(got.max()), float(girl.times[int(got.argmax())]))
    got = angle_deg(girl.turned_up("head"), tester.turned_up(mixamo_name("head")))
    assert got.max() < 2.0, ("head", float(got.max()))
    moved = angle_deg(girl.direction("rightUpperArm", "rightLowerArm"),
                   girl.direction("rightUpperArm", "rightLowerArm")[:1])
    assert moved.max() > 60  # the gestures do move the arms: the check is not vacuous


def test_hands_sit_where_the_girls_do_in_arm_lengths(bakes: tuple[Posed, Posed, Path]) -> None:
    girl, tester, _ = bakes
    for side in ("left", "right"):
        gu, _, gh = arm(side, False)
        tu, _, th = arm(side, True)
        g = (girl.at(gh) - girl.at(gu)) / girl.arm_length(*arm(side, False))
        t = (tester.at(th) - tester.at(tu)) / tester.arm_length(*arm(side, True))
        off = np.linalg.norm(g - t, axis=-1)
        assert off.max() < 0.03, (side, float(off.max()))
