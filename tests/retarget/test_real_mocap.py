"""Real motion capture (../shared/real-data: CMU, Greta BVH) baked onto the bundled girl.

The libraries are written here, next to copies of the BVH files made at test time (the
Greta files are GPL: they are never shipped with mpmlc). The CMU skeleton rests in a
T-pose (every rotation zero); with a declared rest pose (a frame where the actor's
arms hang) the girl stands in that pose where she rests (here: the opening wait),
facing forward, and the capture still moves her. (After a gesture she holds the pose
its last boundary is at: LP033 tells the author when that is not the rest pose.) Poses
come from forward kinematics of the baked GLB.
"""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from tests.retarget.fk import Posed, angle_deg, rotate

REAL = Path(__file__).resolve().parents[2] / ".." / "shared" / "real-data" / "bvh"
pytestmark = pytest.mark.skipif(not REAL.is_dir(), reason="../shared/real-data is absent "
                                "(real third-party test files, not shipped with the repo)")

CMU = """<?xml version="1.0" encoding="UTF-8"?>
<MotionLibrary version="1.0" skeleton="cmu_141_16_wave.bvh" skeletonScale="0.0564">
  {rest}
  <Motion name="wave" kind="gesture">
    <Phase name="raise"/><Phase name="wave"/><Phase name="lower"/>
    <Sample name="wave" footage="cmu_141_16_wave.bvh" scale="0.0564" position="">
      <Boundary time="0.1"/><Boundary time="0.5"/><Boundary time="3.3"/><Boundary time="3.9"/>
    </Sample>
  </Motion>
  <Motion name="story" kind="gesture">
    <Phase name="raise"/><Phase name="stroke"/><Phase name="lower"/>
    <Sample name="story" footage="cmu_138_20.bvh" scale="0.0564" position="">
      <Boundary time="0.3"/><Boundary time="0.75"/><Boundary time="1.6"/><Boundary time="2.0"/>
    </Sample>
  </Motion>
</MotionLibrary>
"""
GRETA = """<?xml version="1.0" encoding="UTF-8"?>
<MotionLibrary version="1.0" skeleton="fast_gesture.bvh">
  <RestPose footage="Fluid_gesture.bvh" frame="0"/>
  <Motion name="talk" kind="gesture">
    <Adverb name="energy" min="0" max="1" default="0.5"/>
    <Phase name="raise"/><Phase name="stroke"/><Phase name="lower"/>
    <Sample name="fluid" footage="Fluid_gesture.bvh" position="0.2">
      <Boundary time="0.2"/><Boundary time="1.0"/><Boundary time="5.0"/><Boundary time="6.5"/>
    </Sample>
    <Sample name="fast" footage="fast_gesture.bvh" position="0.5">
      <Boundary time="0.2"/><Boundary time="1.0"/><Boundary time="5.0"/><Boundary time="6.5"/>
    </Sample>
    <Sample name="strong" footage="strong_gesture.bvh" position="0.8">
      <Boundary time="0.2"/><Boundary time="1.0"/><Boundary time="5.0"/><Boundary time="6.5"/>
    </Sample>
  </Motion>
</MotionLibrary>
"""
DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head><Scene name="S">
    <Entity type="human" name="yuki" resourcePath="girl">
      <Resource type="motions">{library}/library.xml</Resource>
    </Entity>
  </Scene></Head>
  <Body startImmediately="all">
    <Task name="all" priority="0">
{actions}
    </Task>
  </Body>
</MPML3D>
"""
DOWN = np.array([0.0, -1.0, 0.0])


def _bake(folder: Path, library: str, text: str, files: tuple[str, ...],
          actions: tuple[str, ...]) -> Posed:
    (folder / library).mkdir()
    for name in files:
        shutil.copy(REAL / name, folder / library / name)
    (folder / library / "library.xml").write_text(text, encoding="utf-8")
    doc = folder / f"{library}.mpml"
    doc.write_text(DOCUMENT.format(library=library, actions="\n".join(
        f"      <Action>yuki.{a}</Action>" for a in actions)), encoding="utf-8")
    out = folder / f"{library}.glb"
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(out)])
    assert result.exit_code == 0, result.output
    return Posed(out)


def _resting(posed: Posed) -> np.ndarray:
    """The first second: the presentation opens with a wait, so she rests."""
    return posed.times <= 1.0


def _arms_from_down(posed: Posed, frames: np.ndarray) -> np.ndarray:
    return np.stack([angle_deg(posed.direction(side + "UpperArm", side + "LowerArm")[frames],
                               DOWN) for side in ("left", "right")])


def _facing(posed: Posed, frames: np.ndarray) -> np.ndarray:
    """Where the hips face (their bind forward, +Z, carried by their rotation)."""
    k = posed.names.index("hips")
    inv_bind = posed.bind_rotations[k] * np.array([-1, -1, -1, 1])
    from tests.retarget.fk import qmul

    return rotate(qmul(posed.rotations[frames, k], inv_bind), np.array([0.0, 0.0, 1.0]))


CMU_FILES = ("cmu_141_16_wave.bvh", "cmu_138_20.bvh")
CMU_ACTIONS = ("wait(1.5)", 'gesture("wave")', "wait(2)", 'gesture("story")', "wait(2)")


def test_cmu_with_a_declared_rest_pose_rests_in_it(tmp_path: Path) -> None:
    posed = _bake(tmp_path, "cmu", CMU.format(
        rest='<RestPose footage="cmu_141_16_wave.bvh" frame="272"/>'), CMU_FILES, CMU_ACTIONS)
    rest = _resting(posed)
    assert _arms_from_down(posed, rest).max() < 30.0  # arms hang: not a T-pose
    facing = _facing(posed, rest)
    assert angle_deg(facing, np.array([0.0, 0.0, 1.0])).max() < 25.0  # and she faces forward
    head = posed.at("head")[rest]
    assert np.all(head[:, 1] > 1.2)  # standing, not fallen over or sunk into the floor
    # the capture moves her: the right hand goes above the shoulder while she waves
    hand, shoulder = posed.at("rightHand"), posed.at("rightUpperArm")
    assert np.max(hand[:, 1] - shoulder[:, 1]) > 0.1


def test_cmu_without_a_rest_pose_rests_in_its_t_pose(tmp_path: Path) -> None:
    posed = _bake(tmp_path, "cmu", CMU.format(rest=""), CMU_FILES, CMU_ACTIONS)
    rest = _resting(posed)
    assert _arms_from_down(posed, rest).min() > 70.0  # arms out: the CMU T-pose


def test_greta_styles_bake_onto_the_girl_and_rest_in_the_declared_pose(tmp_path: Path) -> None:
    posed = _bake(tmp_path, "greta", GRETA,
                  ("fast_gesture.bvh", "Fluid_gesture.bvh", "strong_gesture.bvh"),
                  ("wait(1.5)", 'gesture("talk", energy=0.3)', "wait(2)",
                   'gesture("talk", energy=0.8)', "wait(3)"))
    rest = _resting(posed)
    assert _arms_from_down(posed, rest).max() < 35.0
    moving = ~rest
    moved = angle_deg(posed.direction("rightLowerArm", "rightHand")[moving],
                      posed.direction("rightLowerArm", "rightHand")[rest][:1])
    assert moved.max() > 20.0  # the gestures move her forearm
