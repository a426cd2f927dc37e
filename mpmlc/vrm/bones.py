"""The VRM 1.0 humanoid: bone names, their hierarchy, and the T-pose (numpy only).

mpmlc's canonical humanoid names (`mpmlc.library.humanoid.BONES`) spell the thumb as
VRM 0.x does (Proximal, Intermediate, Distal); VRM 1.0 names the same three bones
Metacarpal, Proximal, Distal. `library.humanoid.vrm1_name` converts. `PARENT` is VRM 1.0's humanoid
hierarchy (VRMC_vrm-1.0 humanoid.md): a file that lacks a bone hangs its children on
the nearest ancestor it has, as three-vrm's loaders do.

VRM 1.0 and VRM Animation want the rest pose to be a T-pose: facing +Z, arms and fingers
straight out along the X axis (the avatar's left towards +X) with the palms down, thumbs
level halfway between +X and +Z, legs straight down (each ankle under its hip). `t_pose`
turns any humanoid rest pose into that one joint by joint down the hierarchy, as an
animator would straighten a rig: each limb bone, carried by its parent's correction,
turns by the shortest arc onto its T-pose direction (towards its humanoid child; a hand
towards the middle of its knuckles, an upper leg towards its ankle), and a hand also
turns about that direction until its palm faces down; every other bone (spine, neck,
head, shoulders, lower legs, feet, toes, a distal finger joint) turns with its parent,
so a knee keeps its slight bend and a foot its angle to the shin.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from mpmlc.library.humanoid import SIDES
from mpmlc.motion import quat
from mpmlc.motion.retarget import shortest_arc

_FINGERS = ("Index", "Middle", "Ring", "Little")


def _parents() -> dict[str, str | None]:
    parent: dict[str, str | None] = {
        "hips": None, "spine": "hips", "chest": "spine", "upperChest": "chest",
        "neck": "upperChest", "head": "neck", "jaw": "head"}
    for s in SIDES:
        parent.update({
            f"{s}Eye": "head", f"{s}UpperLeg": "hips", f"{s}LowerLeg": f"{s}UpperLeg",
            f"{s}Foot": f"{s}LowerLeg", f"{s}Toes": f"{s}Foot", f"{s}Shoulder": "upperChest",
            f"{s}UpperArm": f"{s}Shoulder", f"{s}LowerArm": f"{s}UpperArm",
            f"{s}Hand": f"{s}LowerArm", f"{s}ThumbMetacarpal": f"{s}Hand",
            f"{s}ThumbProximal": f"{s}ThumbMetacarpal", f"{s}ThumbDistal": f"{s}ThumbProximal"})
        for f in _FINGERS:
            parent.update({f"{s}{f}Proximal": f"{s}Hand",
                           f"{s}{f}Intermediate": f"{s}{f}Proximal",
                           f"{s}{f}Distal": f"{s}{f}Intermediate"})
    return parent


PARENT: dict[str, str | None] = _parents()  # VRM 1.0 names
BONES_V1: tuple[str, ...] = tuple(PARENT)  # parents before children


def present_parent(bone: str, present: Mapping[str, object]) -> str | None:
    """The nearest VRM ancestor of `bone` that is in `present` (None for the hips)."""
    parent = PARENT[bone]
    while parent is not None and parent not in present:
        parent = PARENT[parent]
    return parent


# The child whose direction a bone points along (first one present wins)
_AIM: dict[str, tuple[str, ...]] = {}
for _s in SIDES:
    _AIM.update({
        f"{_s}UpperArm": (f"{_s}LowerArm",), f"{_s}LowerArm": (f"{_s}Hand",),
        f"{_s}UpperLeg": (f"{_s}Foot", f"{_s}LowerLeg"),
        f"{_s}ThumbMetacarpal": (f"{_s}ThumbProximal",),
        f"{_s}ThumbProximal": (f"{_s}ThumbDistal",)})
    for _f in _FINGERS:
        _AIM.update({f"{_s}{_f}Proximal": (f"{_s}{_f}Intermediate",),
                     f"{_s}{_f}Intermediate": (f"{_s}{_f}Distal",)})


def _t_direction(bone: str) -> np.ndarray | None:
    """The T-pose direction of a limb bone (VRM 1.0 name), None for the other bones."""
    side = 1.0 if bone.startswith("left") else -1.0
    part = bone[4:] if bone.startswith("left") else bone[5:]
    if part in ("ThumbMetacarpal", "ThumbProximal", "ThumbDistal"):
        return np.array([side / np.sqrt(2.0), 0.0, 1.0 / np.sqrt(2.0)])
    if part in ("UpperArm", "LowerArm", "Hand") or part.startswith(_FINGERS):
        return np.array([side, 0.0, 0.0])
    if part == "UpperLeg":  # the hip above the ankle; the knee keeps its bend
        return np.array([0.0, -1.0, 0.0])
    return None


def _hand_aim(bone: str, positions: Mapping[str, np.ndarray]
              ) -> tuple[np.ndarray | None, np.ndarray | None]:
    """A hand's rest direction (to the middle of its knuckles) and its across vector
    (little finger to index finger), None where the fingers are missing."""
    side = "left" if bone.startswith("left") else "right"
    roots = [positions[f"{side}{f}Proximal"] for f in _FINGERS
             if f"{side}{f}Proximal" in positions]
    if not roots:
        return None, None
    aim = np.mean(roots, axis=0) - positions[bone]
    index, little = (positions.get(f"{side}{f}Proximal") for f in ("Index", "Little"))
    across = index - little if index is not None and little is not None else None
    return aim, across


def t_pose(world_rest: Mapping[str, np.ndarray], positions: Mapping[str, np.ndarray]
           ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """The T-pose of a humanoid at rest: (world rotations, world positions) per bone.

    `world_rest`: VRM 1.0 bone name -> rest world rotation (4,) xyzw; `positions`: -> rest
    world position (3,). A bone's correction (the world rotation from its rest to its
    T-pose) is its parent's, then the shortest arc onto its T-pose direction (limbs),
    then for a hand the twist that puts the palm down; a bone's offset from its parent
    turns with the parent's correction.

    >>> rest = {"hips": quat.identity(), "leftUpperLeg": quat.identity(),
    ...         "leftLowerLeg": quat.identity()}
    >>> pos = {"hips": np.array([0, 1.0, 0]), "leftUpperLeg": np.array([0.1, 0.95, 0]),
    ...        "leftLowerLeg": np.array([0.2, 0.5, 0.1])}
    >>> _, p = t_pose(rest, pos)
    >>> (np.round(p["leftLowerLeg"], 4) + 0.0).tolist()
    [0.1, 0.4783, 0.0]
    """
    fix: dict[str, np.ndarray] = {}
    world: dict[str, np.ndarray] = {}
    placed: dict[str, np.ndarray] = {}
    for bone in BONES_V1:
        if bone not in world_rest:
            continue
        parent = present_parent(bone, world_rest)
        carried = fix[parent] if parent is not None else quat.identity()
        target = _t_direction(bone)
        aim = next((positions[c] - positions[bone] for c in _AIM.get(bone, ())
                    if c in positions), None)
        across = None
        if bone.endswith("Hand"):
            aim, across = _hand_aim(bone, positions)
        correction = carried
        if target is not None and aim is not None and np.linalg.norm(aim) > 1e-9:
            turned = quat.rotate(carried, aim)
            arc = shortest_arc(turned / np.linalg.norm(turned), target)
            correction = quat.multiply(arc, carried)
            if across is not None:
                correction = quat.multiply(_palm_down(quat.rotate(correction, across),
                                                      target), correction)
        fix[bone] = quat.normalize(correction)
        world[bone] = quat.normalize(quat.multiply(fix[bone], world_rest[bone]))
        if parent is None:
            placed[bone] = np.asarray(positions[bone], dtype=np.float64)
        else:
            offset = np.asarray(positions[bone], dtype=np.float64) - positions[parent]
            placed[bone] = placed[parent] + quat.rotate(fix[parent], offset)
    return world, placed


def _palm_down(across: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The twist about unit `axis` (+-X, a hand's T-pose direction) that turns a hand
    whose little-to-index vector is `across` palm down: that vector then points +Z
    (forward), whichever side, and the palm normal -Y."""
    flat = across - axis * float(across @ axis)
    if np.linalg.norm(flat) < 1e-9:
        return quat.identity()
    flat = flat / np.linalg.norm(flat)
    if flat[2] < -1.0 + 1e-9:  # palm up: half a turn about the hand's own axis
        return np.array([*axis, 0.0])
    return np.asarray(shortest_arc(flat, np.array([0.0, 0.0, 1.0])),
                      dtype=np.float64)
