"""Author the bundled character "ken": a man, as glTF and as VRM 1.0.

Run from the repository root::

    .venv/bin/python samples/characters/ken/author.py [OUT_DIR]

It writes, byte-identically on every run, into ``mpmlc/resources/ken/`` (or OUT_DIR):

- ``ken.glb``: a 53-joint skeleton (a ``Root`` joint above the girl's 52 humanoid joint
  names, with his own lengths), one skin, a rigidly skinned low-poly body (ellipsoids per
  bone) in six materials, the girl's seven morph targets (the visemes ``aa``, ``ih``,
  ``ou``, ``ee``, ``oh``, ``closed`` and ``blink``), resting in the VRM T-pose;
- ``ken.vrm``: the same file with the ``VRMC_vrm`` extension (VRM 1.0);
- ``README.md``.

He has no footage of his own: without a library beside him, mpmlc plays the girl's
library on him, retargeted (his skeleton is not hers: other joint tree, other lengths,
other rest pose). 1.79 m tall (the girl 1.63 m), shoulders 1.28 times as wide, larger
hands and head, a square jaw, short hair, a moustache, a shirt, trousers, belt and shoes.

The body primitives (ellipsoids, frusta, the morph targets) come from the girl's author
script, the file writing from ``samples/characters/model_files.py``, the VRM extension
from ``samples/characters/vrm_extension.py``.
"""

from __future__ import annotations

import importlib.util
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
DEFAULT_OUT = REPO / "mpmlc" / "resources" / "ken"
sys.path.insert(0, str(HERE.parent))
from model_files import Material, Part, Rig, world_matrices, write_model  # noqa: E402
from vrm_extension import vrmc_vrm  # noqa: E402


def _girl_author():  # type: ignore[no-untyped-def]
    """samples/characters/girl/author.py as a module (once: the tests may have it)."""
    if "girl_author" in sys.modules:
        return sys.modules["girl_author"]
    spec = importlib.util.spec_from_file_location("girl_author", HERE.parent / "girl" /
                                                  "author.py")
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["girl_author"] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


girl = _girl_author()
X, Y, Z = np.eye(3)
SIDES, FINGERS, SEGMENTS = girl.SIDES, girl.FINGERS, girl.SEGMENTS
ellipsoid, frustum, frame, unit, rotvec = (girl.ellipsoid, girl.frustum, girl.frame, girl.unit,
                                           girl.rotvec)
GENERATOR = "mpmlc ken author.py"

# --------------------------------------------------------------------------------------
# skeleton: the girl's joint names and bone axes, his lengths, a Root above the hips
# --------------------------------------------------------------------------------------
L_UPPER, L_LOWER, L_HAND = 0.30, 0.27, 0.10
HAND_SCALE = 1.18  # his fingers against the girl's (FINGER_GEOM)
FINGER_GEOM = {f: (tuple(HAND_SCALE * v for v in off), tuple(HAND_SCALE * v for v in lens))
               for f, (off, lens) in girl.FINGER_GEOM.items()}


@dataclass(frozen=True)
class Joint:
    name: str
    parent: str | None
    t: tuple[float, ...]


def _joints() -> list[Joint]:
    j = [
        Joint("Root", None, (0.0, 0.0, 0.0)),
        Joint("hips", "Root", (0.0, 1.02, 0.0)),
        Joint("spine", "hips", (0.0, 0.10, -0.006)),
        Joint("chest", "spine", (0.0, 0.13, 0.0)),
        Joint("upperChest", "chest", (0.0, 0.13, 0.0)),
        Joint("neck", "upperChest", (0.0, 0.13, -0.012)),
        Joint("head", "neck", (0.0, 0.08, 0.012)),
    ]
    for side, s in SIDES:
        a = s * X
        j += [
            Joint(f"{side}Shoulder", "upperChest", (0.035 * s, 0.095, 0.0)),
            Joint(f"{side}UpperArm", f"{side}Shoulder", tuple(0.17 * a)),
            Joint(f"{side}LowerArm", f"{side}UpperArm", tuple(L_UPPER * a)),
            Joint(f"{side}Hand", f"{side}LowerArm", tuple(L_LOWER * a)),
        ]
        for f in FINGERS:
            (ox, oy, oz), lens = FINGER_GEOM[f]
            d = girl.thumb_dir(s) if f == "Thumb" else a
            j.append(Joint(f"{side}{f}Proximal", f"{side}Hand", (ox * s, oy, oz)))
            j.append(Joint(f"{side}{f}Intermediate", f"{side}{f}Proximal", tuple(lens[0] * d)))
            j.append(Joint(f"{side}{f}Distal", f"{side}{f}Intermediate", tuple(lens[1] * d)))
    for side, s in SIDES:
        j += [
            Joint(f"{side}UpperLeg", "hips", (0.10 * s, -0.055, 0.0)),
            Joint(f"{side}LowerLeg", f"{side}UpperLeg", (0.0, -0.45, 0.006)),
            Joint(f"{side}Foot", f"{side}LowerLeg", (0.0, -0.43, -0.012)),
            # the toes at the girl's pitch (1:2, 26.6 degrees below level): VRM's T-pose
            # leaves a foot's direction to each body, so a .vrma of one plays the other's
            # feet off by the difference (24.9 degrees here made it 2.05)
            Joint(f"{side}Toes", f"{side}Foot", (0.0, -0.07, 0.14)),
        ]
    return [Joint(x.name, x.parent, tuple(float(v) for v in x.t)) for x in j]


JOINTS = _joints()
NAMES = [j.name for j in JOINTS]
RIG: Rig = girl.tpose_rig(JOINTS)
_WM = world_matrices(RIG)
P = {n: _WM[i][:3, 3] for i, n in enumerate(NAMES)}
W = {n: _WM[i][:3, :3] for i, n in enumerate(NAMES)}

# --------------------------------------------------------------------------------------
# look
# --------------------------------------------------------------------------------------
MATERIALS: tuple[Material, ...] = (
    ("shirt", (0.52, 0.20, 0.15, 1.0), 0.0, 0.8),
    ("trousers", (0.17, 0.19, 0.25, 1.0), 0.0, 0.85),
    ("skin", (0.80, 0.59, 0.46, 1.0), 0.0, 0.6),
    ("hair", (0.11, 0.08, 0.06, 1.0), 0.0, 0.6),
    ("leather", (0.30, 0.18, 0.10, 1.0), 0.0, 0.45),
    ("dark", (0.06, 0.05, 0.07, 1.0), 0.0, 0.35),
)
HEAD = (0.0, float(P["head"][1]) + 0.075, 0.012)  # centre of the skull
EYES = (0.0, HEAD[1] + 0.012, 0.098)  # between the eyes


def limb(joint: str, end: np.ndarray, material: str, radius: float, extra: float = 0.015,
         flat: float = 1.0, nu: int = 14, nv: int = 8) -> Part:
    """An ellipsoid from the joint to `end` (his rest pose), flattened across the joint's
    own Z (so hands lie flat)."""
    a, b = P[joint], end
    axis = unit(b - a)
    side = W[joint][:, 2] - np.dot(W[joint][:, 2], axis) * axis
    half = np.linalg.norm(b - a) / 2 + extra
    return ellipsoid(joint, material, (a + b) / 2, frame(axis, side),
                     (half, radius * flat, radius), nu, nv)


def tip(side: str, finger: str) -> np.ndarray:
    s = 1.0 if side == "left" else -1.0
    d = girl.thumb_dir(s) if finger == "Thumb" else s * X
    n = f"{side}{finger}Distal"
    return P[n] + W[n] @ (FINGER_GEOM[finger][1][2] * d)


def head_parts() -> list[Part]:
    _, hy, hz = HEAD
    parts = [
        ellipsoid("neck", "skin", (0, float(P["neck"][1]) + 0.05, -0.006), np.eye(3),
                  (0.06, 0.075, 0.058)),
        ellipsoid("head", "skin", HEAD, np.eye(3), (0.088, 0.112, 0.098), 22, 16),
        # a square jaw: wider and deeper low in the face than the girl's round one
        ellipsoid("head", "skin", (0, hy - 0.058, hz + 0.018), np.eye(3), (0.080, 0.05, 0.082),
                  20, 12),
        ellipsoid("head", "skin", (0, hy - 0.086, hz + 0.066), np.eye(3), (0.034, 0.022, 0.022),
                  10, 6),  # chin
        # short hair: a cap over the top and the back of the skull, none below the ears
        ellipsoid("head", "hair", (0, hy + 0.03, hz - 0.016), np.eye(3), (0.094, 0.094, 0.098),
                  22, 16),
        ellipsoid("head", "skin", (0, hy - 0.010, hz + 0.098), np.eye(3), (0.014, 0.026, 0.018),
                  8, 6),  # nose
        ellipsoid("head", "hair", (0, hy - 0.043, hz + 0.099), np.eye(3), (0.030, 0.007, 0.010),
                  10, 4),  # moustache
    ]
    for s in (1.0, -1.0):
        parts.append(ellipsoid("head", "dark", (0.034 * s, EYES[1], EYES[2] - 0.004),
                               np.eye(3), (0.013, 0.013, 0.008), 10, 6))
        parts[-1].role = "eye"
        parts.append(ellipsoid("head", "hair", (0.035 * s, EYES[1] + 0.025, EYES[2] - 0.002),
                               rotvec(Z * 0.05 * s), (0.024, 0.006, 0.008), 8, 4))  # brows
        parts.append(ellipsoid("head", "skin", (0.088 * s, hy - 0.004, hz - 0.004), np.eye(3),
                               (0.012, 0.026, 0.016), 8, 6))  # ears
    parts.append(ellipsoid("head", "dark", (0, hy - 0.060, hz + 0.096), np.eye(3),
                           (0.022, 0.005, 0.006), 10, 4))
    parts[-1].role = "mouth"
    return parts


def body_parts() -> list[Part]:
    parts = [
        ellipsoid("hips", "trousers", (0.0, 1.02, 0.0), np.eye(3), (0.16, 0.11, 0.11), 22, 14),
        ellipsoid("spine", "shirt", (0.0, 1.15, 0.0), np.eye(3), (0.152, 0.135, 0.105), 22, 14),
        ellipsoid("chest", "shirt", (0.0, 1.28, 0.008), np.eye(3), (0.175, 0.145, 0.117), 22, 14),
        ellipsoid("upperChest", "shirt", (0.0, 1.40, 0.0), np.eye(3), (0.205, 0.115, 0.115),
                  22, 14),
        frustum("hips", "leather", 1.075, 0.158, 1.03, 0.162, 0.7),  # belt
    ]
    parts += head_parts()
    for side, s in SIDES:
        parts.append(limb(f"{side}Shoulder", P[f"{side}UpperArm"], "shirt", 0.065, 0.035))
        parts.append(limb(f"{side}UpperArm", P[f"{side}LowerArm"], "shirt", 0.054, 0.02))
        parts.append(limb(f"{side}LowerArm", P[f"{side}Hand"], "skin", 0.040, 0.02))
        palm_end = P[f"{side}Hand"] + W[f"{side}Hand"] @ (L_HAND * s * X)
        parts.append(limb(f"{side}Hand", palm_end, "skin", 0.050, 0.0, flat=0.4))
        for f in FINGERS:
            chain = [f"{side}{f}{seg}" for seg in SEGMENTS]
            ends = [P[chain[1]], P[chain[2]], tip(side, f)]
            for k, (jn, e) in enumerate(zip(chain, ends, strict=True)):
                r = (0.0125 if f == "Thumb" else 0.0112) * (1.0 - 0.08 * k)
                parts.append(limb(jn, e, "skin", r, 0.007, nu=8, nv=6))
        parts.append(limb(f"{side}UpperLeg", P[f"{side}LowerLeg"], "trousers", 0.080, 0.03))
        parts.append(limb(f"{side}LowerLeg", P[f"{side}Foot"], "trousers", 0.060, 0.03))
        foot, toes = P[f"{side}Foot"], P[f"{side}Toes"]
        parts.append(ellipsoid(f"{side}Foot", "dark", (foot[0], 0.05, foot[2] + 0.045),
                               np.eye(3), (0.052, 0.05, 0.115)))
        parts.append(ellipsoid(f"{side}Toes", "dark", (toes[0], 0.028, toes[2] + 0.035),
                               np.eye(3), (0.05, 0.028, 0.06)))
    return parts


README = """\
# ken: the second bundled character

Everything in this folder is **generated** by `samples/characters/ken/author.py`; do not
edit these files by hand. Change the generator and rebuild from the repository root:

    .venv/bin/python samples/characters/ken/author.py

The output is byte-identical on every run (`tests/library/test_bundled_ken.py` checks that
the committed files equal a fresh build).

| file | what |
|---|---|
| `ken.glb` | the character: 53 joints (`Root`, then the 52 humanoid joints of the girl with VRM-style names and his own lengths), one skin, a rigidly skinned low-poly body (ellipsoids per bone), 6 materials (`shirt`, `trousers`, `skin`, `hair`, `leather`, `dark`), 7 morph targets (sparse): the mouth shapes `aa`, `ih`, `ou`, `ee`, `oh`, `closed` (the visemes of docs/speech.md) and `blink`, no animation |
| `ken.vrm` | the same as a VRM 1.0 avatar (`VRMC_vrm`): humanoid bones, the expressions `aa`, `ih`, `ou`, `ee`, `oh`, `blink` (presets) and `closed` (custom), `lookAt`, `firstPerson` |

Conventions: Y up, he faces +Z, his left hand is on +X, metres. About 1.79 m tall, feet
on y = 0. The rest pose is the VRM T-pose (arms, hands and fingers along X, palms down,
thumbs level at 45 degrees forward) in both files.

He has no motion library of his own: `resourcePath="ken"` plays the bundled girl's
gestures retargeted onto him (docs/characters.md): her library rests in her A pose, so
he rests with his arms down too.

Licence: made for this project and dedicated to the public domain (CC0 1.0): use, change
and redistribute it for any purpose, without conditions.
"""


def build(out_dir: Path | str = DEFAULT_OUT) -> None:
    """Write ken.glb, ken.vrm and README.md into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    parts = body_parts()
    morphs = girl.MORPHS
    write_model(out / "ken.glb", "ken", GENERATOR, RIG, parts, MATERIALS, morphs)
    eyes = np.array(EYES) - P["head"]
    write_model(out / "ken.vrm", "ken", GENERATOR, RIG, parts, MATERIALS, morphs,
                extend=lambda g, body: vrmc_vrm(g, body, NAMES, [m[0] for m in morphs],
                                                "ken", "1.0", eyes))
    (out / "README.md").write_text(README, encoding="utf-8")


if __name__ == "__main__":
    build(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_OUT)
