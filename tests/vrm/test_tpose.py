"""The T-pose of mpmlc/vrm/bones.py on a body resting arms down, palms in, knees bent."""

from __future__ import annotations

import numpy as np
import pytest

from mpmlc.library.humanoid import vrm1_name
from mpmlc.motion import quat
from mpmlc.vrm.bones import BONES_V1, PARENT, present_parent, t_pose

FINGERS = ("Index", "Middle", "Ring", "Little")


def _a_pose(palm_twist: float = 0.3) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """World rotations and positions of a humanoid standing arms down (the hands'
    knuckles in a row along z, then twisted about the arm by `palm_twist` radians),
    knees a little bent; every joint's frame turned by some arbitrary rotation, as a
    file's bone axes are."""
    rng = np.random.default_rng(3)
    pos: dict[str, np.ndarray] = {"hips": np.array([0.0, 0.9, 0.0]),
                                  "spine": np.array([0.0, 1.0, -0.01]),
                                  "chest": np.array([0.0, 1.12, 0.0]),
                                  "upperChest": np.array([0.0, 1.24, 0.0]),
                                  "neck": np.array([0.0, 1.38, -0.01]),
                                  "head": np.array([0.0, 1.46, 0.0])}
    for side, s in (("left", 1.0), ("right", -1.0)):
        twist = quat.exp_map(np.array([0.0, -palm_twist * s, 0.0]))  # about the hanging arm
        pos |= {f"{side}Shoulder": np.array([0.03 * s, 1.32, 0.0]),
                f"{side}UpperArm": np.array([0.16 * s, 1.32, 0.0]),
                f"{side}LowerArm": np.array([0.2 * s, 1.05, 0.0]),
                f"{side}Hand": np.array([0.22 * s, 0.82, 0.02])}
        hand = pos[f"{side}Hand"]
        for k, finger in enumerate(FINGERS):
            root = hand + quat.rotate(twist, np.array([0.0, -0.08, 0.024 - 0.016 * k]))
            pos[f"{side}{finger}Proximal"] = root
            pos[f"{side}{finger}Intermediate"] = root + np.array([0.0, -0.04, 0.0])
            pos[f"{side}{finger}Distal"] = root + np.array([0.0, -0.065, 0.0])
        pos |= {f"{side}ThumbMetacarpal": hand + np.array([0.0, -0.02, 0.03]),
                f"{side}ThumbProximal": hand + np.array([-0.01 * s, -0.05, 0.05]),
                f"{side}ThumbDistal": hand + np.array([-0.015 * s, -0.07, 0.06]),
                f"{side}UpperLeg": np.array([0.085 * s, 0.85, 0.0]),
                f"{side}LowerLeg": np.array([0.1 * s, 0.45, 0.02]),
                f"{side}Foot": np.array([0.09 * s, 0.07, 0.0]),
                f"{side}Toes": np.array([0.09 * s, 0.02, 0.12])}
    world = {b: quat.normalize(rng.normal(size=4)) for b in pos}
    return world, pos


def _unit(v: np.ndarray) -> np.ndarray:
    return v / np.linalg.norm(v)


def _angle(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.degrees(np.arccos(np.clip(_unit(a) @ _unit(b), -1.0, 1.0))))


@pytest.mark.parametrize("palm_twist", [0.0, 0.3, -0.6])
def test_arms_fingers_and_thumbs_lie_along_x_palms_down(palm_twist: float) -> None:
    world, pos = _a_pose(palm_twist)
    _, posed = t_pose(world, pos)
    for side, s in (("left", 1.0), ("right", -1.0)):
        along = np.array([s, 0.0, 0.0])
        for a, b in (("UpperArm", "LowerArm"), ("LowerArm", "Hand"),
                     *((f"{f}Proximal", f"{f}Intermediate") for f in FINGERS),
                     *((f"{f}Intermediate", f"{f}Distal") for f in FINGERS)):
            assert _angle(posed[side + b] - posed[side + a], along) < 1e-6, (side, a)
        knuckles = np.mean([posed[f"{side}{f}Proximal"] for f in FINGERS], axis=0)
        assert _angle(knuckles - posed[f"{side}Hand"], along) < 1e-6
        across = posed[f"{side}IndexProximal"] - posed[f"{side}LittleProximal"]
        assert _angle(across, np.array([0.0, 0.0, 1.0])) < 1e-6  # index forward: palm down
        thumb = posed[f"{side}ThumbDistal"] - posed[f"{side}ThumbProximal"]
        assert _angle(thumb, np.array([s, 0.0, 1.0])) < 1e-6
        ankle = posed[f"{side}Foot"] - posed[f"{side}UpperLeg"]
        assert _angle(ankle, np.array([0.0, -1.0, 0.0])) < 1e-6


def test_the_spine_keeps_its_shape_and_a_knee_its_bend() -> None:
    world, pos = _a_pose()
    posed_world, posed = t_pose(world, pos)
    for bone in ("hips", "spine", "chest", "upperChest", "neck", "head", "leftShoulder"):
        assert np.allclose(posed[bone], pos[bone])
        assert quat.angle_between(posed_world[bone], world[bone]) < 1e-9
    def bend(p: dict[str, np.ndarray], side: str) -> float:
        return _angle(p[f"{side}LowerLeg"] - p[f"{side}UpperLeg"],
                      p[f"{side}Foot"] - p[f"{side}LowerLeg"])
    for side in ("left", "right"):
        assert bend(posed, side) == pytest.approx(bend(pos, side), abs=1e-6)
        assert bend(pos, side) > 3.0


def test_every_offset_and_local_frame_moves_with_its_parent() -> None:
    """The T-pose is a pose of the same skeleton: bone lengths, and each bone's offset
    seen from its parent's frame, are those of the rest."""
    world, pos = _a_pose()
    posed_world, posed = t_pose(world, pos)
    for bone in pos:
        parent = present_parent(bone, pos)
        if parent is None:
            continue
        before = quat.rotate(quat.inverse(world[parent]), pos[bone] - pos[parent])
        after = quat.rotate(quat.inverse(posed_world[parent]), posed[bone] - posed[parent])
        assert np.allclose(before, after, atol=1e-9), bone


def test_a_palm_up_hand_turns_half_round_about_its_own_axis() -> None:
    world, pos = _a_pose(palm_twist=np.pi)
    _, posed = t_pose(world, pos)
    across = posed["leftIndexProximal"] - posed["leftLittleProximal"]
    assert _angle(across, np.array([0.0, 0.0, 1.0])) < 1e-6
    assert _angle(posed["leftHand"] - posed["leftLowerArm"], np.array([1.0, 0, 0])) < 1e-6


def test_the_vrm_1_hierarchy_names_and_thumbs() -> None:
    assert len(BONES_V1) == 55 and BONES_V1[0] == "hips"
    assert all(PARENT[b] is None or BONES_V1.index(PARENT[b]) < i  # type: ignore[arg-type]
               for i, b in enumerate(BONES_V1))
    assert [vrm1_name(f"rightThumb{p}") for p in ("Proximal", "Intermediate", "Distal")] == [
        "rightThumbMetacarpal", "rightThumbProximal", "rightThumbDistal"]
    assert present_parent("leftShoulder", {"hips": 0, "spine": 1, "chest": 2}) == "chest"
