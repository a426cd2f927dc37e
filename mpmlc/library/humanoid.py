"""The humanoid vocabulary: VRM humanoid bone names, and rules that map a skeleton onto them.

The canonical names are VRM's (0.x spelling of the thumb, as the bundled girl uses). A
skeleton's joints map onto them automatically for the common conventions (Mixamo, the
CMU and Greta BVH skeletons, the Unreal mannequin, VRM names) and for plain names
(`Hips`, `LeftArm`, `L_UpperArm`, `upperarm_l`, `UpperArm.L`); an explicit bone map
(`mpmlc.library.bonemap`) wins over the guess. Pure Python: `validate` may import it.

A `HumanoidMap` is the explicit data structure the rest of mpmlc uses (canonical name ->
joint index), so any reader (a VRM file's humanoid extension) can fill one.
"""

from __future__ import annotations

import re
from collections.abc import Mapping, Sequence

from mpmlc.records import dataclass

SIDES = ("left", "right")
_FINGERS = ("Thumb", "Index", "Middle", "Ring", "Little")
_FINGER_PARTS = ("Proximal", "Intermediate", "Distal")
_LIMBS = ("Shoulder", "UpperArm", "LowerArm", "Hand", "UpperLeg", "LowerLeg", "Foot", "Toes",
          "Eye")

BONES: tuple[str, ...] = (
    "hips", "spine", "chest", "upperChest", "neck", "head", "jaw",
    *(s + limb for s in SIDES for limb in _LIMBS),
    *(s + f + p for s in SIDES for f in _FINGERS for p in _FINGER_PARTS))

# VRM 1.0 names the thumb's three bones Metacarpal, Proximal, Distal; the canonical names
# above are VRM 0.x's Proximal, Intermediate, Distal (the only names the versions differ in)
_THUMB_V1 = {f"{s}Thumb{old}": f"{s}Thumb{new}" for s in SIDES for old, new in
             (("Proximal", "Metacarpal"), ("Intermediate", "Proximal"), ("Distal", "Distal"))}


def vrm1_name(bone: str) -> str:
    """The VRM 1.0 name of a canonical humanoid bone (only the thumbs differ).

    >>> vrm1_name("leftThumbProximal"), vrm1_name("leftThumbIntermediate"), vrm1_name("hips")
    ('leftThumbMetacarpal', 'leftThumbProximal', 'hips')
    """
    return _THUMB_V1.get(bone, bone)


# the bones without which gestures cannot be carried over (the list)
REQUIRED: tuple[str, ...] = ("hips", "spine", "head", "leftUpperArm", "leftLowerArm",
                             "leftHand", "rightUpperArm", "rightLowerArm", "rightHand")


@dataclass(frozen=True)
class HumanoidMap:
    """Which joint of a skeleton plays each humanoid bone.

    bones: canonical name -> joint index (into the skeleton's names); how: where the map
    came from ("explicit", "explicit + mixamo", "cmu", "plain names", ...).
    """

    bones: Mapping[str, int]
    how: str

    def missing(self, wanted: Sequence[str] = REQUIRED) -> list[str]:
        return [b for b in wanted if b not in self.bones]

    def describe(self, names: Sequence[str]) -> str:
        """One line per mapped bone, in canonical order ("hips <- Hips")."""
        return "; ".join(f"{b} <- {names[self.bones[b]]}" for b in BONES if b in self.bones)


def _sided(table: dict[str, str | None], left: str, right: str) -> dict[str, str | None]:
    """A table written for the left side ({side} in names, {Side} in bones) for both."""
    out: dict[str, str | None] = {}
    for side, mark in (("left", left), ("right", right)):
        for name, bone in table.items():
            out[name.replace("{s}", mark)] = (bone.replace("{side}", side)
                                              if bone is not None else None)
    return out


def _fingers(pattern: str, names: Sequence[str]) -> dict[str, str | None]:
    """Finger joints `pattern.format(finger=..., n=1..3)` for VRM fingers."""
    out: dict[str, str | None] = {}
    for finger, own in zip(_FINGERS, names):
        for n, part in enumerate(_FINGER_PARTS, start=1):
            out[pattern.format(finger=own, n=n)] = "{side}" + finger + part
        out[pattern.format(finger=own, n=4)] = None
    return out


_MIXAMO = {"Hips": "hips", "Spine": "spine", "Spine1": "chest", "Spine2": "upperChest",
           "Neck": "neck", "Head": "head", "HeadTop_End": None, **_sided({
               "{s}Shoulder": "{side}Shoulder", "{s}Arm": "{side}UpperArm",
               "{s}ForeArm": "{side}LowerArm", "{s}Hand": "{side}Hand",
               "{s}UpLeg": "{side}UpperLeg", "{s}Leg": "{side}LowerLeg",
               "{s}Foot": "{side}Foot", "{s}ToeBase": "{side}Toes", "{s}Toe_End": None,
               "{s}Eye": "{side}Eye",
               **_fingers("{{s}}Hand{finger}{n}", ("Thumb", "Index", "Middle", "Ring", "Pinky")),
           }, "Left", "Right")}

_CMU = {"Hips": "hips", "LowerBack": "spine", "Spine": "chest", "Spine1": "upperChest",
        "Neck": "neck", "Neck1": None, "Head": "head", "LHipJoint": None, "RHipJoint": None,
        "LThumb": None, "RThumb": None, **_sided({
            "{s}Shoulder": "{side}Shoulder", "{s}Arm": "{side}UpperArm",
            "{s}ForeArm": "{side}LowerArm", "{s}Hand": "{side}Hand",
            "{s}UpLeg": "{side}UpperLeg", "{s}Leg": "{side}LowerLeg", "{s}Foot": "{side}Foot",
            "{s}ToeBase": "{side}Toes", "{s}FingerBase": None, "{s}HandIndex1": None,
        }, "Left", "Right")}

_GRETA = {"Hips": "hips", "Chest": "spine", "Chest2": "chest", "Chest3": "upperChest",
          "Chest4": None, "Neck": "neck", "Head": "head", **_sided({
              "{s}Collar": "{side}Shoulder", "{s}Shoulder": "{side}UpperArm",
              "{s}Elbow": "{side}LowerArm", "{s}Wrist": "{side}Hand",
              "{s}Hip": "{side}UpperLeg", "{s}Knee": "{side}LowerLeg",
              "{s}Ankle": "{side}Foot", "{s}Toe": "{side}Toes",
          }, "Left", "Right")}

_UNREAL = {"root": None, "pelvis": "hips", "spine_01": "spine", "spine_02": "chest",
           "spine_03": "upperChest", "spine_04": None, "spine_05": None, "neck_01": "neck",
           "neck_02": None, "head": "head", **_sided({
               "clavicle_{s}": "{side}Shoulder", "upperarm_{s}": "{side}UpperArm",
               "lowerarm_{s}": "{side}LowerArm", "hand_{s}": "{side}Hand",
               "thigh_{s}": "{side}UpperLeg", "calf_{s}": "{side}LowerLeg",
               "foot_{s}": "{side}Foot", "ball_{s}": "{side}Toes",
               "upperarm_twist_01_{s}": None, "lowerarm_twist_01_{s}": None,
               "thigh_twist_01_{s}": None, "calf_twist_01_{s}": None,
               **{f"{own}_0{n}_{{s}}": "{side}" + finger + part
                  for finger, own in zip(_FINGERS, ("thumb", "index", "middle", "ring", "pinky"))
                  for n, part in enumerate(_FINGER_PARTS, start=1)},
           }, "l", "r")}

_VRM: dict[str, str | None] = {b: b for b in BONES}

# (what the convention is called, its table); the best-scoring one is used
CONVENTIONS: tuple[tuple[str, dict[str, str | None]], ...] = (
    ("vrm", _VRM), ("mixamo", _MIXAMO), ("cmu", _CMU), ("greta", _GRETA),
    ("unreal", _UNREAL))

# the patterns as strings: re compiles (and keeps) each on its first use, which a run
# whose library comes from the cache (its humanoid map with it) never makes
_NAMESPACE = r"^[^:|]*[:|]"  # "mixamorig:Hips", "Armature|Hips"


def strip_namespace(name: str) -> str:
    """A joint name without its exporter's namespace prefix.

    >>> strip_namespace("mixamorig:LeftArm"), strip_namespace("Hips")
    ('LeftArm', 'Hips')
    """
    return re.sub(_NAMESPACE, "", name)


def _by_table(names: Sequence[str], table: Mapping[str, str | None]) -> tuple[int, dict[str, int]]:
    known = 0
    bones: dict[str, int] = {}
    for j, name in enumerate(names):
        key = strip_namespace(name)
        if key not in table:
            continue
        known += 1
        bone = table[key]
        if bone is not None and bone not in bones:
            bones[bone] = j
    if "leftThumbMetacarpal" in [strip_namespace(n) for n in names]:  # VRM 1.0 thumbs
        for side in SIDES:
            for new, old in (("Metacarpal", "Proximal"), ("Proximal", "Intermediate")):
                if side + "Thumb" + new in [strip_namespace(n) for n in names]:
                    bones[side + "Thumb" + old] = [strip_namespace(n) for n in names].index(
                        side + "Thumb" + new)
    return known, bones


_SIDE_PATTERNS = (
    (r"^(left|right)[_\-. ]*(.+)$", re.IGNORECASE, 1, 2),
    (r"^(.+?)[_\-. ]*(left|right)$", re.IGNORECASE, 2, 1),
    (r"^([lr])[_\-. ](.+)$", re.IGNORECASE, 1, 2),
    (r"^(.+?)[_\-. ]([lr])$", re.IGNORECASE, 2, 1),
    (r"^([LR])([A-Z].*)$", re.NOFLAG, 1, 2),
)
_PART_WORDS = {
    "shoulder": "Shoulder", "clavicle": "Shoulder", "collar": "Shoulder",
    "collarbone": "Shoulder", "upperarm": "UpperArm", "arm": "UpperArm", "uparm": "UpperArm",
    "lowerarm": "LowerArm", "forearm": "LowerArm", "elbow": "LowerArm", "hand": "Hand",
    "wrist": "Hand", "upperleg": "UpperLeg", "upleg": "UpperLeg", "thigh": "UpperLeg",
    "lowerleg": "LowerLeg", "leg": "LowerLeg", "calf": "LowerLeg", "shin": "LowerLeg",
    "knee": "LowerLeg", "foot": "Foot", "ankle": "Foot", "toes": "Toes", "toe": "Toes",
    "toebase": "Toes", "ball": "Toes", "eye": "Eye",
}
_CENTRE_WORDS = {"hips": "hips", "hip": "hips", "pelvis": "hips", "chest": "chest",
                 "upperchest": "upperChest", "neck": "neck", "head": "head", "jaw": "jaw"}
_SPINE = r"^spine(\d*)$"
_SQUASH = r"[_\-. :]"


def plain_name(name: str) -> str | None:
    """The humanoid bone a plain joint name means, or None.

    >>> [plain_name(n) for n in ("L_UpperArm", "upperarm_l", "LeftArm", "UpperArm.R",
    ...                          "Pelvis", "RHand", "Spine")]
    ['leftUpperArm', 'leftUpperArm', 'leftUpperArm', 'rightUpperArm', 'hips', 'rightHand', None]
    """
    name = strip_namespace(name).strip()
    for pattern, flags, side_group, part_group in _SIDE_PATTERNS:
        match = re.match(pattern, name, flags)
        if match is None:
            continue
        side = "left" if match.group(side_group).lower().startswith("l") else "right"
        part = _PART_WORDS.get(re.sub(_SQUASH, "", match.group(part_group)).lower())
        if part is not None:
            return side + part
    return _CENTRE_WORDS.get(re.sub(_SQUASH, "", name).lower())


def _by_plain_names(names: Sequence[str]) -> dict[str, int]:
    bones: dict[str, int] = {}
    spines: list[tuple[int, int]] = []  # (number, joint)
    for j, name in enumerate(names):
        squashed = re.sub(_SQUASH, "", strip_namespace(name)).lower()
        spine = re.match(_SPINE, squashed)
        if spine is not None:
            spines.append((int(spine.group(1) or -1), j))
            continue
        bone = plain_name(name)
        if bone is not None and bone not in bones:
            bones[bone] = j
    # spine, spine1, spine2: the lowest is the spine, the next ones chest and upper chest
    # unless the skeleton names those itself
    chain = [b for b in ("spine", "chest", "upperChest") if b == "spine" or b not in bones]
    for bone, (_, j) in zip(chain, sorted(spines)):
        bones[bone] = j
    return bones


def guess_map(names: Sequence[str]) -> HumanoidMap:
    """The humanoid map the joint names suggest: the convention table that knows the most
    names and maps every required bone, else plain-name rules (whichever maps more of
    the required bones).

    >>> m = guess_map(["mixamorig:Hips", "mixamorig:Spine", "mixamorig:LeftArm"])
    >>> m.how, dict(m.bones)
    ('mixamo', {'hips': 0, 'spine': 1, 'leftUpperArm': 2})
    """
    best: tuple[int, int, str, dict[str, int]] | None = None
    for how, table in CONVENTIONS:
        known, bones = _by_table(names, table)
        covered = sum(b in bones for b in REQUIRED)
        score = (covered, known)
        if known and (best is None or score > best[:2]):
            best = (covered, known, how, bones)
    plain = _by_plain_names(names)
    plain_covered = sum(b in plain for b in REQUIRED)
    if best is None or plain_covered > best[0]:
        return HumanoidMap(plain, "plain names")
    return HumanoidMap(best[3], best[2])


def merged(explicit: Mapping[str, int], guessed: HumanoidMap) -> HumanoidMap:
    """An explicit map with the guess filling the bones (and joints) it leaves free."""
    if not explicit:
        return guessed
    bones = dict(explicit)
    used = set(explicit.values())
    added = False
    for bone, joint in guessed.bones.items():
        if bone not in bones and joint not in used:
            bones[bone] = joint
            used.add(joint)
            added = True
    return HumanoidMap(bones, f"explicit + {guessed.how}" if added else "explicit")
