"""The ``VRMC_vrm`` (VRM 1.0) extension of a bundled character, and its VRM T-pose.

VRM 1.0 (vrm-c/vrm-specification, ``specification/VRMC_vrm-1.0``) wants the rest pose to
be its "VRM T-pose" (tpose.md): facing +Z, feet on y = 0, arms, hands and the four fingers
straight along X (palms down), the thumbs level at 45 degrees between X and +Z. Our
characters' joint names are mpmlc's (VRM 0.x style) humanoid names; VRM 1.0 names the
thumb's three bones Metacarpal, Proximal, Distal where mpmlc says Proximal, Intermediate,
Distal, so the humanoid table renames them.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
import pygltflib as G

PRESETS = ("happy", "angry", "sad", "relaxed", "surprised", "aa", "ih", "ou", "ee", "oh",
           "blink", "blinkLeft", "blinkRight", "lookUp", "lookDown", "lookLeft", "lookRight",
           "neutral")
_TRUNK = ("hips", "spine", "chest", "upperChest", "neck", "head", "jaw", "leftEye",
          "rightEye")
_LIMBS = ("Shoulder", "UpperArm", "LowerArm", "Hand", "UpperLeg", "LowerLeg", "Foot", "Toes")
_FINGERS = ("Index", "Middle", "Ring", "Little")
_THUMB_1_0 = {"Proximal": "Metacarpal", "Intermediate": "Proximal", "Distal": "Distal"}


def vrm_bone_name(joint: str) -> str | None:
    """The VRM 1.0 humanoid bone of one of our joint names, None if it is none.

    >>> vrm_bone_name("leftThumbProximal"), vrm_bone_name("rightIndexDistal")
    ('leftThumbMetacarpal', 'rightIndexDistal')
    """
    if joint in _TRUNK:
        return joint
    for side in ("left", "right"):
        rest = joint[len(side):] if joint.startswith(side) else None
        if rest is None:
            continue
        if rest in _LIMBS:
            return joint
        if rest.startswith("Thumb") and rest[5:] in _THUMB_1_0:
            return f"{side}Thumb{_THUMB_1_0[rest[5:]]}"
        for f in _FINGERS:
            if rest.startswith(f) and rest[len(f):] in ("Proximal", "Intermediate", "Distal"):
                return joint
    return None


def thumb_rotation(thumb: np.ndarray, side: float) -> np.ndarray:
    """The rotation (3x3) taking a thumb direction onto the VRM T-pose's: level, 45
    degrees between +-X (the side) and +Z; the shortest arc."""
    a = thumb / np.linalg.norm(thumb)
    b = np.array([side, 0.0, 1.0]) / np.sqrt(2.0)
    v = np.cross(a, b)
    c = float(np.dot(a, b))
    k = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + k + k @ k / (1.0 + c)


def meta(name: str, version: str) -> dict[str, Any]:
    """VRM meta of a character made for this project (CC0 1.0, see its README)."""
    return {
        "name": name, "version": version, "authors": ["the mpmlc project"],
        "copyrightInformation": "made for mpmlc; dedicated to the public domain (CC0 1.0)",
        "licenseUrl": "https://vrm.dev/licenses/1.0/",
        "avatarPermission": "everyone", "commercialUsage": "corporation",
        "creditNotation": "unnecessary", "allowRedistribution": True,
        "modification": "allowModificationRedistribution",
        "allowExcessivelyViolentUsage": False, "allowExcessivelySexualUsage": False,
        "allowPoliticalOrReligiousUsage": False, "allowAntisocialOrHateUsage": False,
        "otherLicenseUrl": "https://creativecommons.org/publicdomain/zero/1.0/",
    }


def _expression(body: int, target: int) -> dict[str, Any]:
    return {"morphTargetBinds": [{"node": body, "index": target, "weight": 1.0}],
            "isBinary": False, "overrideBlink": "none", "overrideLookAt": "none",
            "overrideMouth": "none"}


def vrmc_vrm(g: G.GLTF2, body: int, joints: Sequence[str], morphs: Sequence[str],
             name: str, version: str, eyes_from_head: Sequence[float]) -> None:
    """Add ``VRMC_vrm`` to `g`: its humanoid from the joint names (node i is joint i),
    every morph target an expression (the preset ones by their name, the others custom),
    lookAt from the head, the body mesh seen in first and third person alike."""
    bones = {b: {"node": i} for i, j in enumerate(joints) if (b := vrm_bone_name(j))}
    preset = {m: _expression(body, k) for k, m in enumerate(morphs) if m in PRESETS}
    custom = {m: _expression(body, k) for k, m in enumerate(morphs) if m not in PRESETS}
    look_range = {"inputMaxValue": 90.0, "outputScale": 1.0}
    g.extensionsUsed = [*g.extensionsUsed, "VRMC_vrm"]
    g.extensions = {**(g.extensions or {}), "VRMC_vrm": {
        "specVersion": "1.0",
        "meta": meta(name, version),
        "humanoid": {"humanBones": bones},
        "firstPerson": {"meshAnnotations": [{"node": body, "type": "auto"}]},
        "lookAt": {"offsetFromHeadBone": [float(np.float32(v)) for v in eyes_from_head],
                   "type": "expression",
                   "rangeMapHorizontalInner": look_range,
                   "rangeMapHorizontalOuter": look_range,
                   "rangeMapVerticalDown": look_range, "rangeMapVerticalUp": look_range},
        "expressions": {"preset": preset, "custom": custom},
    }}
