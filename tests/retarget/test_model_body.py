"""The model is the body: materials kept, a rig of the library's skeleton played by name,
the humanoid guess on real skeletons, the retargeting algebra, rest poses and LP033."""

from __future__ import annotations

import json
import shutil
import struct
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from mpmlc.diagnostics import Sink
from mpmlc.library.humanoid import REQUIRED, guess_map, plain_name
from mpmlc.library.lint import lint_library
from mpmlc.motion import quat
from mpmlc.motion.retarget import Skel, plan_retarget, shortest_arc

REPO = Path(__file__).resolve().parents[2]
GIRL = REPO / "mpmlc" / "resources" / "girl" / "girl.glb"
REAL = REPO / ".." / "shared" / "real-data"
DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head><Scene name="S"><Entity type="human" name="a" {model}/></Scene></Head>
  <Body startImmediately="t"><Task name="t" priority="0">
    <Action>a.gesture("hello")</Action><Action>a.gesture("shrug")</Action>
  </Task></Body>
</MPML3D>
"""


def _json(path: Path) -> dict:  # type: ignore[type-arg]
    data = path.read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    return json.loads(data[20:20 + length])  # type: ignore[no-any-return]


def _bake(folder: Path, model: str, name: str) -> Path:
    doc = folder / f"{name}.mpml"
    doc.write_text(DOCUMENT.format(model=model), encoding="utf-8")
    out = folder / f"{name}.glb"
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return out


def test_the_girl_keeps_every_material(tmp_path: Path) -> None:
    """Issue 15 item 10: the bake wrote one material (the dress's blue) for all of her."""
    source = _json(GIRL)
    baked = _json(_bake(tmp_path, 'resourcePath="girl"', "girl"))
    want = [(source["materials"][p["material"]]["name"],
             source["materials"][p["material"]]["pbrMetallicRoughness"]["baseColorFactor"])
            for p in source["meshes"][0]["primitives"]]
    got = [(baked["materials"][p["material"]]["name"],
            baked["materials"][p["material"]]["pbrMetallicRoughness"]["baseColorFactor"])
           for p in baked["meshes"][0]["primitives"]]
    assert [n for n, _ in got] == ["dress", "skin", "hair", "dark"] == [n for n, _ in want]
    for (_, a), (_, b) in zip(got, want):
        assert np.allclose(a, b, atol=1e-6)
    counts = [baked["accessors"][p["indices"]]["count"] for p in baked["meshes"][0]["primitives"]]
    assert counts == [source["accessors"][p["indices"]]["count"]
                      for p in source["meshes"][0]["primitives"]]


def test_a_rig_of_the_librarys_skeleton_plays_by_joint_name(tmp_path: Path) -> None:
    (tmp_path / "twin").mkdir()
    shutil.copy(GIRL, tmp_path / "twin" / "twin.glb")
    girl = _json(_bake(tmp_path, 'resourcePath="girl"', "girl"))
    twin = _json(_bake(tmp_path, 'resourcePath="twin"', "twin"))
    assert girl["animations"] == twin["animations"]
    assert [n["name"] for n in girl["nodes"]] == [n["name"] for n in twin["nodes"]]


def _names(path: Path) -> list[str]:
    return [line.split()[1] for line in path.read_text().splitlines()
            if line.strip().startswith(("ROOT", "JOINT"))]


@pytest.mark.skipif(not REAL.is_dir(), reason="../shared/real-data is absent")
@pytest.mark.parametrize("file, how, pairs", [
    ("cmu_138_20.bvh", "cmu", {"spine": "LowerBack", "leftShoulder": "LeftShoulder",
                               "leftUpperArm": "LeftArm", "leftLowerArm": "LeftForeArm"}),
    ("fast_gesture.bvh", "greta", {"spine": "Chest", "leftShoulder": "LeftCollar",
                                   "leftUpperArm": "LeftShoulder", "leftLowerArm": "LeftElbow",
                                   "rightHand": "RightWrist"}),
])
def test_real_skeletons_map_by_their_convention(file: str, how: str,
                                                pairs: dict[str, str]) -> None:
    names = _names(REAL / "bvh" / file)
    found = guess_map(names)
    assert found.how == how and not found.missing(REQUIRED)
    assert {b: names[found.bones[b]] for b in pairs} == pairs


def test_conventions_and_plain_names() -> None:
    mixamo = [f"mixamorig:{n}" for n in ("Hips", "Spine", "Spine1", "Spine2", "Neck", "Head",
                                         "LeftArm", "LeftForeArm", "LeftHand", "RightArm",
                                         "RightForeArm", "RightHand", "LeftHandIndex1")]
    found = guess_map(mixamo)
    assert found.how == "mixamo" and found.bones["leftIndexProximal"] == 12
    assert found.bones["upperChest"] == 3
    unreal = ["root", "pelvis", "spine_01", "spine_02", "neck_01", "head", "upperarm_l",
              "lowerarm_l", "hand_l", "upperarm_r", "lowerarm_r", "hand_r", "thigh_l"]
    found = guess_map(unreal)
    assert found.how == "unreal" and found.bones["hips"] == 1 and found.bones["leftUpperLeg"] == 12
    plain = ["Pelvis", "Spine", "Spine1", "Head", "L_UpperArm", "L_Forearm", "L_Hand",
             "UpperArm.R", "ForeArm.R", "Hand.R"]
    found = guess_map(plain)
    assert found.how == "plain names" and not found.missing()
    assert found.bones["chest"] == 2 and found.bones["rightLowerArm"] == 8
    assert plain_name("Tail") is None and plain_name("thigh_r") == "rightUpperLeg"


def _chain(rotations: np.ndarray) -> Skel:
    """hips - spine - head, and per side upper arm - lower arm - hand, from `rotations`."""
    parents = np.array([-1, 0, 1, 1, 3, 4, 1, 6, 7])
    t = np.array([[0, 1, 0], [0, 0.2, 0], [0, 0.5, 0], [0.2, 0.4, 0], [0.3, 0, 0],
                  [0.25, 0, 0], [-0.2, 0.4, 0], [-0.3, 0, 0], [-0.25, 0, 0]], dtype=float)
    bones = dict(zip(("hips", "spine", "head", "leftUpperArm", "leftLowerArm", "leftHand",
                      "rightUpperArm", "rightLowerArm", "rightHand"), range(9)))
    return Skel(parents, t, rotations, bones)


def test_retargeting_a_skeleton_onto_itself_changes_nothing() -> None:
    rng = np.random.default_rng(3)
    bind = quat.normalize(rng.normal(size=(9, 4)))
    skel = _chain(bind)
    plan = plan_retarget(skel, skel, bind, skel.translations[0])
    motion = quat.normalize(rng.normal(size=(50, 9, 4)))
    got = plan.rotations(motion)
    assert np.abs(np.abs(np.sum(got * motion, axis=-1)) - 1.0).max() < 1e-12
    root = rng.normal(size=(50, 3))
    assert np.allclose(plan.root_translation(motion, root), root, atol=1e-12)


def test_a_turned_target_still_raises_its_arm_forward() -> None:
    """The target's bind pose faces +X (a quarter turn about up): the source's forward
    arm raise (+Z) becomes a raise towards +X, and its T-pose arm keeps pointing out."""
    ident = quat.identity((9,))
    source = _chain(ident)
    turn = quat.from_euler([0, 90, 0], "xyz")
    target_rot = ident.copy()
    target_rot[0] = turn
    target = _chain(target_rot)
    plan = plan_retarget(source, target, ident, source.translations[0])
    raise_fwd = ident[None].copy()
    raise_fwd[0, 3] = quat.from_euler([0, -90, 0], "xyz")  # left arm (+X) swung to +Z
    out = plan.rotations(raise_fwd)
    from mpmlc.motion.retarget import world_rotations

    world = world_rotations(target.parents, out)[0]
    arm = quat.rotate(world[3], target.translations[4])
    assert np.allclose(arm / np.linalg.norm(arm), quat.rotate(turn, [0, 0, 1.0]), atol=1e-9)


def test_shortest_arc_handles_opposite_vectors() -> None:
    q = shortest_arc(np.array([0.0, 1.0, 0.0]), np.array([0.0, -1.0, 0.0]))
    assert np.allclose(quat.rotate(q, [0.0, 1.0, 0.0]), [0.0, -1.0, 0.0], atol=1e-12)


def test_lp033_measures_against_the_declared_rest_pose(tmp_path: Path) -> None:
    data = REPO / "tests" / "data" / "libraries"
    shutil.copytree(data / "footage", tmp_path / "footage")
    text = (data / "lp033_not_from_rest.xml").read_text(encoding="utf-8")
    (tmp_path / "raw.xml").write_text(text, encoding="utf-8")
    declared = text.replace('<Motion name="wave"',
                            '<RestPose footage="footage/wave_small.bvh" time="0.6"/>\n'
                            '  <Motion name="wave"')
    (tmp_path / "declared.xml").write_text(declared, encoding="utf-8")
    before, after = Sink(), Sink()
    lint_library(tmp_path / "raw.xml", before)
    lint_library(tmp_path / "declared.xml", after)
    starts = [d for d in before.diagnostics if d.code == "LP033" and "starts" in d.message]
    assert len(starts) == 2  # both samples start 0.6 s in, away from the zero pose
    small = [d for d in after.diagnostics if d.code == "LP033" and "'small'" in d.message
             and "starts" in d.message]
    assert small == []  # it starts exactly in the declared pose
    assert not after.errors
