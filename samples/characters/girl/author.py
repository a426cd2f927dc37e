"""Author the bundled character "girl" and its default motion library.

Run from the repository root::

    .venv/bin/python samples/characters/girl/author.py [OUT_DIR]

It writes, byte-identically on every run, into ``mpmlc/resources/girl/`` (or OUT_DIR):

- ``girl.glb``: a 52-joint humanoid skeleton with VRM-style bone names, one skin and a
  rigidly skinned low-poly body (ellipsoids per bone), four materials, morph targets for the mouth
  (`aa`, `ih`, `ou`, `ee`, `oh`, `closed`: the visemes of mpmlc's lip sync) and `blink`,
  no animation;
- ``girl.vrm``: the same character as a VRM 1.0 avatar, resting in the VRM T-pose
  (``samples/characters/vrm_extension.py``);
- ``footage.glb``: the same skeleton nodes (same names and rest TRS) with one animation per
  library sample (LINEAR samplers, rotation channels, float32);
- ``library.xml``: the motion library (``spec/library.md``) that annotates the footage;
- ``README.md``.

Conventions (glTF's): Y up, the character faces +Z, her left hand is on +X, metres,
seconds, quaternions ``(x, y, z, w)``. The rest pose is a relaxed A pose: arms hang down,
slightly away from the body, elbows a little bent, fingers relaxed; the rest rotations of
the arm and finger joints encode it (the trunk and legs have identity rest rotations).

How the motions are made: every gesture is a list of key poses. A key pose is a small set
of parameters (trunk and head rotation vectors, shoulder raise, per arm a wrist target, an
elbow pole, finger direction and palm normal, finger curls). Between keys the parameters
are eased with smootherstep (zero velocity and acceleration at every key), sampled at
30 Hz plus extra keys around every key pose, and each frame is solved by an analytic
two-bone IK (elbow hinge; forearm takes the wrist's twist). The rest pose is itself the
solution of the rest parameters, so the footage starts and ends exactly at rest. Every
frame is checked by forward kinematics: hands and forearms stay outside the (inflated)
trunk and head, and the two forearms do not pass through each other.

This generator is deliberately independent of ``mpmlc.motion`` (numpy only, plus pygltflib
for writing).
"""

from __future__ import annotations

import itertools
import sys
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pygltflib as G

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from model_files import (
    Builder,
    Morph,
    Part,
    Rig,
    f32,
    repose,
    world_matrices,
    write_model,
)
from vrm_extension import thumb_rotation, vrmc_vrm

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[2]
DEFAULT_OUT = REPO / "mpmlc" / "resources" / "girl"
FPS = 30

# --------------------------------------------------------------------------------------
# small private quaternion / rotation helpers (xyzw)
# --------------------------------------------------------------------------------------
X, Y, Z = np.eye(3)


def rotvec(v: np.ndarray) -> np.ndarray:
    """Rotation matrix of a rotation vector (axis * angle, radians), Rodrigues."""
    v = np.asarray(v, dtype=float)
    th = float(np.linalg.norm(v))
    if th < 1e-15:
        return np.eye(3)
    k = v / th
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + np.sin(th) * K + (1 - np.cos(th)) * (K @ K)


def q_from_m(m: np.ndarray) -> np.ndarray:
    """Unit quaternion (xyzw, w >= 0) of a rotation matrix (Shepperd's method)."""
    t = m[0, 0] + m[1, 1] + m[2, 2]
    if t > 0:
        s = np.sqrt(t + 1.0) * 2
        q = [(m[2, 1] - m[1, 2]) / s, (m[0, 2] - m[2, 0]) / s, (m[1, 0] - m[0, 1]) / s, 0.25 * s]
    elif m[0, 0] > m[1, 1] and m[0, 0] > m[2, 2]:
        s = np.sqrt(1.0 + m[0, 0] - m[1, 1] - m[2, 2]) * 2
        q = [0.25 * s, (m[0, 1] + m[1, 0]) / s, (m[0, 2] + m[2, 0]) / s, (m[2, 1] - m[1, 2]) / s]
    elif m[1, 1] > m[2, 2]:
        s = np.sqrt(1.0 + m[1, 1] - m[0, 0] - m[2, 2]) * 2
        q = [(m[0, 1] + m[1, 0]) / s, 0.25 * s, (m[1, 2] + m[2, 1]) / s, (m[0, 2] - m[2, 0]) / s]
    else:
        s = np.sqrt(1.0 + m[2, 2] - m[0, 0] - m[1, 1]) * 2
        q = [(m[0, 2] + m[2, 0]) / s, (m[1, 2] + m[2, 1]) / s, 0.25 * s, (m[1, 0] - m[0, 1]) / s]
    q = np.array(q)
    q /= np.linalg.norm(q)
    return -q if q[3] < 0 else q


def m_from_q(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def unit(v: np.ndarray) -> np.ndarray:
    v = np.asarray(v, dtype=float)
    return v / np.linalg.norm(v)


def frame(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns x, y', x*y') from a direction and a hint."""
    x = unit(x)
    y = unit(y - np.dot(y, x) * x)
    return np.column_stack([x, y, np.cross(x, y)])


def twist_about(m: np.ndarray, axis: np.ndarray) -> np.ndarray:
    """The twist part (rotation about ``axis``) of a rotation matrix, swing-twist split."""
    q = q_from_m(m)
    p = np.dot(q[:3], axis) * axis
    t = np.array([p[0], p[1], p[2], q[3]])
    n = np.linalg.norm(t)
    return np.eye(3) if n < 1e-12 else m_from_q(t / n)


def rotation_vector(m: np.ndarray) -> np.ndarray:
    """Axis * angle (radians, at most pi) of a rotation matrix."""
    q = q_from_m(m)
    half = np.arctan2(np.linalg.norm(q[:3]), q[3])
    return q[:3] / np.sin(half) * 2 * half if half > 1e-12 else np.zeros(3)


# --------------------------------------------------------------------------------------
# skeleton
# --------------------------------------------------------------------------------------
SIDES = (("left", 1.0), ("right", -1.0))
FINGERS = ("Thumb", "Index", "Middle", "Ring", "Little")
SEGMENTS = ("Proximal", "Intermediate", "Distal")
L_UPPER, L_LOWER, L_HAND = 0.27, 0.24, 0.085
# per finger: proximal offset in the hand frame (along bone, palm-normal, thumb side),
# then the three phalanx lengths
FINGER_GEOM = {
    "Thumb": ((0.022, -0.012, 0.024), (0.038, 0.032, 0.026)),
    "Index": ((0.085, 0.0, 0.024), (0.040, 0.025, 0.021)),
    "Middle": ((0.089, 0.0, 0.007), (0.044, 0.028, 0.022)),
    "Ring": ((0.085, 0.0, -0.010), (0.041, 0.026, 0.021)),
    "Little": ((0.077, 0.0, -0.026), (0.031, 0.021, 0.019)),
}
PALM_N = -Y  # palm normal in the hand's local frame (T-pose palm down)


def thumb_dir(s: float) -> np.ndarray:
    return unit(np.array([0.80 * s, -0.30, 0.52]))


@dataclass(frozen=True)
class Joint:
    name: str
    parent: str | None
    t: tuple[float, float, float]


def _joints() -> list[Joint]:
    j = [
        Joint("hips", None, (0.0, 0.92, 0.0)),
        Joint("spine", "hips", (0.0, 0.09, -0.005)),
        Joint("chest", "spine", (0.0, 0.12, 0.0)),
        Joint("upperChest", "chest", (0.0, 0.11, 0.0)),
        Joint("neck", "upperChest", (0.0, 0.14, -0.01)),
        Joint("head", "neck", (0.0, 0.08, 0.01)),
    ]
    for side, s in SIDES:
        a = s * X
        j += [
            Joint(f"{side}Shoulder", "upperChest", (0.03 * s, 0.08, 0.0)),
            Joint(f"{side}UpperArm", f"{side}Shoulder", tuple(0.13 * a)),
            Joint(f"{side}LowerArm", f"{side}UpperArm", tuple(L_UPPER * a)),
            Joint(f"{side}Hand", f"{side}LowerArm", tuple(L_LOWER * a)),
        ]
        for f in FINGERS:
            (ox, oy, oz), lens = FINGER_GEOM[f]
            d = thumb_dir(s) if f == "Thumb" else a
            j.append(Joint(f"{side}{f}Proximal", f"{side}Hand", (ox * s, oy, oz)))
            j.append(Joint(f"{side}{f}Intermediate", f"{side}{f}Proximal", tuple(lens[0] * d)))
            j.append(Joint(f"{side}{f}Distal", f"{side}{f}Intermediate", tuple(lens[1] * d)))
    for side, s in SIDES:
        j += [
            Joint(f"{side}UpperLeg", "hips", (0.085 * s, -0.05, 0.0)),
            Joint(f"{side}LowerLeg", f"{side}UpperLeg", (0.0, -0.40, 0.005)),
            Joint(f"{side}Foot", f"{side}LowerLeg", (0.0, -0.39, -0.01)),
            Joint(f"{side}Toes", f"{side}Foot", (0.0, -0.06, 0.12)),
        ]
    return [Joint(x.name, x.parent, tuple(float(v) for v in x.t)) for x in j]


JOINTS = _joints()
NAMES = [j.name for j in JOINTS]
INDEX = {n: i for i, n in enumerate(NAMES)}
PARENT = {j.name: j.parent for j in JOINTS}
TRANS = {j.name: np.array(j.t) for j in JOINTS}
TRUNK = ("spine", "chest", "upperChest", "neck", "head")
UPPER_BODY = list(TRUNK) + [n for n in NAMES if n.startswith(("left", "right"))
                            and not any(k in n for k in ("Leg", "Foot", "Toes"))]


def fk(R: dict[str, np.ndarray], hips_t: np.ndarray | None = None):
    """World rotations and positions from local rotation matrices."""
    W: dict[str, np.ndarray] = {}
    P: dict[str, np.ndarray] = {}
    for j in JOINTS:
        if j.parent is None:
            W[j.name] = R[j.name]
            P[j.name] = TRANS[j.name] if hips_t is None else hips_t
        else:
            W[j.name] = W[j.parent] @ R[j.name]
            P[j.name] = P[j.parent] + W[j.parent] @ TRANS[j.name]
    return W, P


# --------------------------------------------------------------------------------------
# pose parameters and the solver
# --------------------------------------------------------------------------------------
DIRECTIONS = ("pole", "fdir", "palm")  # per-arm parameters that are directions
FINGER_ANGLES = {  # degrees at curl 1 for proximal, intermediate, distal
    "Thumb": (35.0, 40.0, 55.0),
    "Index": (80.0, 95.0, 65.0),
    "Middle": (85.0, 100.0, 65.0),
    "Ring": (85.0, 100.0, 65.0),
    "Little": (85.0, 95.0, 65.0),
}


def mirror(v) -> np.ndarray:
    return np.array([-v[0], v[1], v[2]], dtype=float)


def shoulder_world(side: str) -> np.ndarray:
    s = 1.0 if side == "left" else -1.0
    return TRANS["hips"] + TRANS["spine"] + TRANS["chest"] + TRANS["upperChest"] + \
        np.array([0.03 * s, 0.08, 0.0]) + np.array([0.13 * s, 0.0, 0.0])


def _rest_arm(side: str, s: float) -> dict[str, np.ndarray]:
    S = shoulder_world(side)
    d1 = unit([0.24 * s, -1.0, 0.0])
    d2 = unit([0.20 * s, -1.0, 0.20])
    E = S + L_UPPER * d1
    H = E + L_LOWER * d2
    return {"hand": H, "pole": d1, "fdir": unit(d2 + np.array([0.03 * s, 0, 0.04])),
            "palm": unit([-s, 0.0, -0.35]), "curl": np.array([0.15, 0.18, 0.22, 0.27, 0.32]),
            "sh": np.zeros(2)}


REST = {"hips": np.zeros(3), "spine": np.zeros(3), "head": np.zeros(3), "legs": np.zeros(3)}
for _side, _s in SIDES:
    for _k, _v in _rest_arm(_side, _s).items():
        REST[f"{_k}_{_side}"] = _v


def pose(**over) -> dict[str, np.ndarray]:
    """A key pose: the rest parameters with some replaced (``hand_right=(...)``)."""
    p = {k: np.array(v, dtype=float) for k, v in REST.items()}
    for k, v in over.items():
        if k not in p:
            raise KeyError(k)
        p[k] = np.array(v, dtype=float)
        if k.split("_")[0] in DIRECTIONS:
            p[k] = unit(p[k])
    return p


# wrist bend limits (radians): a human wrist deviates toward the little finger by about 30
# to 35 degrees and toward the thumb by about 20; flexion and extension reach about 70
ULNAR, RADIAL, FLEX = np.radians(27.0), np.radians(17.0), np.radians(65.0)


def soft_limit(x: float, lo: float, hi: float) -> float:
    """x unchanged near 0, approaching lo < 0 < hi smoothly (tanh), never beyond."""
    return float(hi * np.tanh(x / hi)) if x >= 0 else float(-lo * np.tanh(x / -lo))


def wrist_limit(bend: np.ndarray, s: float) -> np.ndarray:
    """The wrist's bend (its swing from the forearm, without the twist) kept in the human
    range: deviation about the palm normal (+Y rotation is toward the little finger on
    the left, s = 1) and flexion about the thumb axis, each softly limited."""
    v = rotation_vector(bend)
    v = np.array([0.0, s * soft_limit(s * v[1], -RADIAL, ULNAR), soft_limit(v[2], -FLEX, FLEX)])
    return rotvec(v)


def solve(p: dict[str, np.ndarray]):
    """Local rotation matrices for a parameter set; returns (R, W, P)."""
    R = {n: np.eye(3) for n in NAMES}
    R["hips"] = rotvec(p["hips"])
    for n in ("spine", "chest", "upperChest"):
        R[n] = rotvec(p["spine"] / 3.0)
    R["neck"] = rotvec(p["head"] * 0.4)
    R["head"] = rotvec(p["head"] * 0.6)
    R["leftUpperLeg"] = rotvec(p["legs"])
    R["rightUpperLeg"] = rotvec(p["legs"])
    for side, s in SIDES:
        a = s * X
        raise_, fwd = p[f"sh_{side}"]
        R[f"{side}Shoulder"] = rotvec(s * Z * raise_) @ rotvec(-s * Y * fwd)
    W, P = fk(R)
    for side, s in SIDES:
        a = s * X
        f = Z  # the forearm flexes towards local +Z of the upper arm
        S = P[f"{side}UpperArm"]
        target = p[f"hand_{side}"]
        u = target - S
        d = float(np.clip(np.linalg.norm(u), 0.06, 0.995 * (L_UPPER + L_LOWER)))
        u = unit(u)
        ca = (L_UPPER**2 + d * d - L_LOWER**2) / (2 * L_UPPER * d)
        al = np.arccos(np.clip(ca, -1, 1))
        pole = p[f"pole_{side}"]
        pp = unit(pole - np.dot(pole, u) * u)
        E = S + L_UPPER * (np.cos(al) * u + np.sin(al) * pp)
        H = S + d * u
        d1, d2 = unit(E - S), unit(H - E)
        M_up = frame(d1, d2) @ frame(a, f).T
        R[f"{side}UpperArm"] = W[f"{side}Shoulder"].T @ M_up
        theta = np.arccos(np.clip(np.dot(d1, d2), -1, 1))
        flex = rotvec(np.cross(a, f) * theta)
        M_low = M_up @ flex
        M_hand = frame(p[f"fdir_{side}"], p[f"palm_{side}"]) @ frame(a, PALM_N).T
        r = M_low.T @ M_hand
        tw = twist_about(r, a)
        # the lower arm is a pure hinge and the wrist joint carries the forearm's twist
        # (pronation): blends and transitions of hinge rotations about one axis stay in
        # the hinge plane, which twisted elbows do not
        R[f"{side}LowerArm"] = flex
        R[f"{side}Hand"] = tw @ wrist_limit(tw.T @ r, s)
        curl = p[f"curl_{side}"]
        for fi, fname in enumerate(FINGERS):
            if fname == "Thumb":
                # the thumb flexes toward the palm and, as much, across it toward the
                # index (opposition): curled, it lies along the fist instead of hanging
                # below it, and relaxed it does not jut away from the palm
                td = thumb_dir(s)
                axis = unit(0.6 * unit(np.cross(td, PALM_N)) + 0.8 * unit(np.cross(td, a)))
            else:
                axis = np.cross(a, PALM_N)
            for k, seg in enumerate(SEGMENTS):
                ang = np.radians(FINGER_ANGLES[fname][k]) * curl[fi]
                R[f"{side}{fname}{seg}"] = rotvec(axis * ang)
    W, P = fk(R)
    return R, W, P


REST_R, REST_W, REST_P = solve(REST)
REST_Q = {n: np.array([f32(v) for v in q_from_m(REST_R[n])]) for n in NAMES}


# --------------------------------------------------------------------------------------
# collision checks (forward kinematics)
# --------------------------------------------------------------------------------------
# obstacles: ellipsoids in a trunk joint's local frame: (joint, centre (world rest), semi axes)
OBSTACLES = (
    ("hips", (0.0, 0.93, 0.0), (0.145, 0.10, 0.10)),
    ("spine", (0.0, 1.035, 0.0), (0.117, 0.125, 0.085)),
    ("chest", (0.0, 1.15, 0.005), (0.132, 0.125, 0.095)),
    ("upperChest", (0.0, 1.255, 0.0), (0.15, 0.095, 0.09)),
    ("neck", (0.0, 1.41, -0.005), (0.042, 0.07, 0.042)),
    ("head", (0.0, 1.515, 0.01), (0.085, 0.10, 0.095)),
)


def tip(W, P, side: str, finger: str) -> np.ndarray:
    s = 1.0 if side == "left" else -1.0
    d = thumb_dir(s) if finger == "Thumb" else s * X
    n = f"{side}{finger}Distal"
    return P[n] + W[n] @ (FINGER_GEOM[finger][1][2] * d)


def arm_points(W, P, side: str) -> list[tuple[np.ndarray, float]]:
    """Points on forearm and hand with their radius."""
    E, H = P[f"{side}LowerArm"], P[f"{side}Hand"]
    pts = [(E + (H - E) * k, 0.032) for k in (0.3, 0.5, 0.7, 0.9)]
    pts.append((H + W[f"{side}Hand"] @ (np.array([0.045, 0, 0]) * (1 if side == "left" else -1)),
                0.02))
    for f in FINGERS:
        pts.append((P[f"{side}{f}Intermediate"], 0.01))
        pts.append((tip(W, P, side, f), 0.008))
    return pts


def penetration(W, P) -> float:
    """Largest penetration depth-ish measure (>0 means a point is inside an obstacle)."""
    worst = -1.0
    for side, _ in SIDES:
        for p, r in arm_points(W, P, side):
            for joint, c, semi in OBSTACLES:
                c_local = np.array(c) - REST_P[joint]
                q = W[joint].T @ (p - P[joint]) - c_local
                k = float(np.linalg.norm(q / (np.array(semi) + r)))
                worst = max(worst, 1.0 - k)
    return worst


def point_segment_distance(p, a, b) -> float:
    ab = b - a
    t = float(np.clip(np.dot(p - a, ab) / np.dot(ab, ab), 0.0, 1.0))
    return float(np.linalg.norm(p - (a + ab * t)))


def hand_contact(W, P) -> float:
    """How deep (metres, > 0 is inside) a finger or hand point of one side goes into the
    other arm (upper arm, forearm, palm and fingers as capsules a little larger than the
    mesh's ellipsoids)."""
    worst = -1.0
    for side, s in SIDES:
        other = "right" if side == "left" else "left"
        o = -s
        palm_end = P[f"{other}Hand"] + W[f"{other}Hand"] @ (0.07 * o * X)
        capsules = [(P[f"{other}UpperArm"], P[f"{other}LowerArm"], 0.046),
                    (P[f"{other}LowerArm"], P[f"{other}Hand"], 0.036),
                    (P[f"{other}Hand"], palm_end, 0.024)]
        for f in FINGERS:
            chain = [P[f"{other}{f}{seg}"] for seg in SEGMENTS] + [tip(W, P, other, f)]
            capsules += [(a, b, 0.011) for a, b in itertools.pairwise(chain)]
        for p, r in arm_points(W, P, side)[4:]:  # the palm point, finger joints and tips
            for a, b, rad in capsules:
                worst = max(worst, rad + r - point_segment_distance(p, a, b))
    return worst


def segment_distance(a0, a1, b0, b1) -> float:
    t = np.linspace(0.0, 1.0, 13)
    A = a0 + (a1 - a0) * t[:, None]
    B = b0 + (b1 - b0) * t[:, None]
    return float(np.min(np.linalg.norm(A[:, None, :] - B[None, :, :], axis=2)))


def forearm_gap(P) -> float:
    return segment_distance(P["leftLowerArm"], P["leftHand"], P["rightLowerArm"], P["rightHand"])


# --------------------------------------------------------------------------------------
# motions
# --------------------------------------------------------------------------------------
@dataclass
class Sample:
    name: str
    position: tuple[float, ...]
    keys: list[tuple[float, dict[str, np.ndarray]]]  # (time, params)
    boundaries: list[float]
    loop_fn: object = None  # secondary: t -> local rotation dict
    duration: float = 0.0


@dataclass
class Motion:
    name: str
    kind: str
    phases: list[tuple[str, bool, bool]]  # name, vital, hold
    adverbs: list[tuple[str, float, float, float]] = field(default_factory=list)
    samples: list[Sample] = field(default_factory=list)
    joints: list[str] = field(default_factory=list)
    loop: bool = False
    translate_hips: bool = False


def lerp(a, b, t):
    return a + (b - a) * t


def free_arm(side: str, lift: float, forward: float, curl: float = 0.0) -> dict:
    """Overrides that move the arm a one-handed gesture leaves free a little away from
    rest (lifted and brought forward, metres; fingers curled by ``curl`` more), so that
    it follows the body instead of hanging frozen."""
    return {f"hand_{side}": REST[f"hand_{side}"] + np.array([0.0, lift, forward]),
            f"curl_{side}": REST[f"curl_{side}"] + curl}


# Adverb samples sit at the ends of each adverb's range (a Shepard blend cannot
# extrapolate, so a range end without a sample pulls back toward the others): with
# samples at the ends every quantity a motion's adverb names changes monotonically with
# it (docs/library.md, "The bundled motions").
def hello_samples() -> list[Sample]:
    out = []
    for name, energy in (("hello_calm", 0.0), ("hello_energetic", 1.0)):
        amp = lerp(0.06, 0.10, energy)
        tilt = lerp(0.28, 0.45, energy)
        beat = lerp(0.36, 0.26, energy)
        y = lerp(1.36, 1.41, energy)
        t_raise = lerp(0.75, 0.6, energy)
        # beside the head and forward of it, the palm to the viewer: 20 cm or more from
        # the face, so that from a three-quarter view the hand never covers the eyes
        centre = np.array([-0.41, y, 0.17])
        up = dict(hand_right=centre, pole_right=(-1.0, -0.55, -0.15), fdir_right=(-0.1, 1, 0.05),
                  palm_right=(0.05, 0.0, 1.0), curl_right=(0.1, 0.05, 0.05, 0.08, 0.1),
                  sh_right=(0.06, 0.0), head=(0.02, -0.12, 0.07), spine=(0.0, -0.06, 0.03),
                  **free_arm("left", 0.03, 0.05))
        keys = [(0.0, pose()), (t_raise, pose(**up))]
        t = t_raise
        sides = [1, -1, 1, -1, 1, -1]  # 3 waves: in, out, in, out, in, out
        for k, sd in enumerate(sides):
            t += beat if k else beat * 0.6
            hand = centre + np.array([sd * amp, -0.01 * (1 if sd > 0 else 0), 0.0])
            # the head nods a little with the waves and the trunk leans into them
            head = (0.02 + 0.05 * (k % 2), -0.12 - 0.03 * sd, 0.07 - 0.03 * sd)
            keys.append((t, pose(**{**up, "hand_right": hand, "head": head,
                                    "spine": (0.01 * (k % 2), -0.06 - 0.015 * sd, 0.03),
                                    "fdir_right": (sd * tilt - 0.1, 1.0, 0.05)})))
        t += beat * 0.6
        keys.append((t, pose(**up)))
        t_wave_end = t
        t_end = t + lerp(0.8, 0.65, energy)
        t_end = np.ceil(t_end * 4) / 4
        keys.append((t_end, pose()))
        out.append(Sample(name, (energy,), keys, [0.0, t_raise, round(t_wave_end, 4), t_end]))
    return out


def beat_samples() -> list[Sample]:
    out = []
    for vol in (0.0, 10.0):
        for tempo in (0.0, 1.0):
            v = vol / 10.0
            amp = lerp(0.05, 0.17, v)
            sc = lerp(1.0, 0.55, tempo)
            dp, dd, dr, dt_ = 0.55 * sc, 0.26 * sc, 0.32 * sc, 0.70 * sc
            top = np.array([-0.21, 1.11 + amp * 0.55, 0.31])
            bottom = np.array([-0.19, 1.11 - amp * 0.45, 0.33 + 0.03 * v])
            mid = np.array([-0.205, 1.11 + amp * 0.15, 0.31])
            common = {"pole_right": (-1.0, -0.9, -0.2), "palm_right": (0.55, -0.75, 0.1),
                          "curl_right": (0.35, 0.35, 0.45, 0.55, 0.6), "sh_right": (0.03, 0.05)}
            # the head nods with the stroke and the trunk leans into it (less when the
            # stroke is quicker: the head stays under 2 rad/s, LP060); the free arm
            # follows a little
            k_top = pose(hand_right=top, fdir_right=(0.05, 0.15, 1.0),
                         spine=((-0.01 - 0.01 * v) * sc, -0.05, 0.0),
                         head=(-0.03 * sc, -0.07, 0.02),
                         **free_arm("left", 0.015, 0.04), **common)
            k_bot = pose(hand_right=bottom, fdir_right=(0.05, -0.35 - 0.2 * v, 1.0),
                         spine=((0.02 + 0.04 * v) * sc, -0.06, 0.0),
                         head=((0.04 + 0.03 * v) * sc, -0.05, 0.0),
                         **free_arm("left", 0.01, 0.05), **common)
            k_mid = pose(hand_right=mid, fdir_right=(0.05, 0.0, 1.0),
                         spine=(0.0, -0.05, 0.0), head=(0.01 * sc, -0.06, 0.01),
                         **free_arm("left", 0.01, 0.04), **common)
            b = np.cumsum([0.0, dp, dd, dr, dt_])
            b[-1] = np.ceil(b[-1] * 4) / 4
            b = [round(float(x), 4) for x in b]
            keys = [(b[0], pose()), (b[1], k_top), (b[2], k_bot), (b[3], k_mid), (b[4], pose())]
            name = f"beat_{'strong' if vol else 'soft'}_{'fast' if tempo else 'slow'}"
            out.append(Sample(name, (vol, tempo), keys, b))
    return out


def both(hand_right, pole_right, fdir_right, palm_right, curl, **extra):
    return pose(hand_right=hand_right, pole_right=pole_right, fdir_right=fdir_right,
                palm_right=palm_right, curl_right=curl,
                hand_left=mirror(hand_right), pole_left=mirror(pole_right),
                fdir_left=mirror(fdir_right), palm_left=mirror(palm_right), curl_left=curl,
                **extra)


def show_size_samples() -> list[Sample]:
    out = []
    for name, size in (("show_size_small", 0.0), ("show_size_medium", 0.5),
                       ("show_size_large", 1.0)):
        half = lerp(0.07, 0.30, size)  # half the distance between the palms
        y, z = 1.14, lerp(0.33, 0.30, size)
        curl = (0.1, 0.08, 0.1, 0.12, 0.15)
        raise_ = both((-max(half * 0.6, 0.07), y - 0.02, z - 0.02), (-1, -0.8, -0.3),
                      (-0.05, 0.25, 1.0), (1.0, 0.0, 0.0), curl, spine=(0.02, 0, 0),
                      head=(-0.04, 0.03, 0.05))
        # the head nods into the stroke and tilts; the hold keeps that pose (LP030)
        stroke = both((-half, y, z), (-1, -0.8, -0.3 - 0.3 * size), (-0.1 * size, 0.2, 1.0),
                      (1.0, 0.0, -0.15 * size), curl, spine=(0.05, 0, 0),
                      head=(0.09, -0.02, -0.03))
        b = [0.0, 0.55, 0.95, 1.55, 2.25]
        keys = [(0.0, pose()), (b[1], raise_), (b[2], stroke), (b[3], stroke), (b[4], pose())]
        out.append(Sample(name, (size,), keys, b))
    return out


def point_samples() -> list[Sample]:
    curl = (0.55, 0.0, 0.95, 1.0, 1.0)
    k_raise = pose(hand_right=(-0.22, 1.12, 0.25), pole_right=(-1, -1, -0.2),
                   fdir_right=(-0.3, 0.2, 1.0), palm_right=(0.4, -1.0, 0.0),
                   curl_right=(0.5, 0.1, 0.8, 0.85, 0.9), spine=(0.0, -0.04, 0.0),
                   head=(-0.02, -0.08, 0.0), **free_arm("left", 0.01, 0.03))
    k_point = pose(hand_right=(-0.37, 1.32, 0.41), pole_right=(-1, -1.0, -0.1),
                   fdir_right=(-0.45, 0.1, 1.0), palm_right=(0.25, -1.0, 0.0),
                   curl_right=curl, sh_right=(0.05, 0.10), spine=(0.03, -0.10, 0.0),
                   head=(0.04, -0.22, 0.0), **free_arm("left", 0.02, 0.06))
    b = [0.0, 0.45, 1.35, 2.0]
    keys = [(0.0, pose()), (b[1], k_raise), (0.8, k_point), (b[2], k_point), (b[3], pose())]
    return [Sample("point_forward_right", (), keys, b)]


def fold_samples() -> list[Sample]:
    # left forearm in front and lower, right forearm behind it and higher
    prep = pose(hand_left=(0.17, 1.00, 0.25), pole_left=(1, -1, -0.3), fdir_left=(-0.3, 0.1, 1),
                palm_left=(-1, 0, 0), curl_left=(0.3, 0.4, 0.45, 0.5, 0.55),
                hand_right=(-0.17, 1.04, 0.23), pole_right=(-1, -1, -0.3),
                fdir_right=(0.3, 0.15, 1), palm_right=(1, 0, 0),
                curl_right=(0.3, 0.4, 0.45, 0.5, 0.55))
    mid = pose(hand_left=(0.03, 1.03, 0.28), pole_left=(1, -1, 0.1), fdir_left=(-1, 0.1, 0.4),
               palm_left=(0, -0.3, -1), curl_left=(0.3, 0.4, 0.45, 0.5, 0.55),
               hand_right=(-0.04, 1.12, 0.22), pole_right=(-1, -1, 0.1),
               fdir_right=(1, 0.1, 0.3), palm_right=(0, -0.3, -1),
               curl_right=(0.3, 0.4, 0.45, 0.5, 0.55))
    sl, sr = shoulder_world("left"), shoulder_world("right")
    # at the lower chest, not the navel; the fingers curl around the other arm (gripping,
    # not splayed) and stay outside it: author.hand_contact checks every frame
    grip = (0.3, 0.7, 0.8, 0.85, 0.9)
    folded = pose(hand_left=(-0.04, 1.10, 0.26), pole_left=np.array([0.19, 1.06, 0.12]) - sl,
                  fdir_left=(-1, 0.0, -0.4), palm_left=(0.0, -0.4, -1), curl_left=grip,
                  hand_right=(0.02, 1.17, 0.20), pole_right=np.array([-0.19, 1.045, 0.10]) - sr,
                  fdir_right=(1, 0.15, -0.7), palm_right=(0.0, -0.1, -1), curl_right=grip,
                  spine=(-0.03, 0.02, 0), head=(-0.06, 0.05, -0.04))
    b = [0.0, 0.5, 1.1, 2.6, 3.2, 3.75]
    keys = [(0.0, pose()), (b[1], prep), (0.8, mid), (b[2], folded), (b[3], folded),
            (2.9, mid), (b[4], prep), (b[5], pose())]
    return [Sample("fold_arms", (), keys, b)]


def shrug_samples() -> list[Sample]:
    curl = (0.1, 0.1, 0.12, 0.15, 0.18)
    # elbows near the body and palms turned up and a little inward: about 80 degrees of
    # supination from the relaxed hand (a human forearm stops near 90)
    half = both((-0.27, 1.00, 0.20), (-0.2, -1, 0.1), (-0.6, -0.2, 1.0), (0.5, 0.6, 0.3),
                curl, head=(0.03, 0.0, 0.05))
    up = both((-0.34, 1.02, 0.22), (-0.2, -1, 0.15), (-0.7, 0.0, 1.0), (0.3, 1.0, 0.15),
              curl, sh_right=(0.22, 0.03), sh_left=(0.22, 0.03), head=(-0.05, 0.0, 0.15),
              spine=(-0.03, 0, 0))
    b = [0.0, 0.35, 1.15, 2.0]
    keys = [(0.0, pose()), (b[1], half), (0.7, up), (0.95, up), (b[2], half), (b[3], pose())]
    return [Sample("shrug", (), keys, b)]


# The idle is these two loops added together. Each is a sum of harmonics of its period
# with their own phases (C1 at the seam, but no cycle a plain sine): breathing that
# inhales faster than it exhales; a slow weight shift (the hips roll over one leg, the
# trunk and head balance it) with the head turning a little; the two arms swing each
# with its own amplitude and phase, so the hands never move as mirror images.
BREATHE_PERIOD, SWAY_PERIOD = 4.0, 9.0


def harmonics(t: np.ndarray, period: float, terms: tuple[tuple[int, float, float], ...]):
    """sum of amplitude * sin(k * 2 pi t / period + phase) over (k, amplitude, phase)."""
    ph = 2 * np.pi * t / period
    return sum(amp * np.sin(k * ph + phase) for k, amp, phase in terms)


def breathe_fn(t: np.ndarray) -> dict[str, np.ndarray]:
    a = harmonics(t, BREATHE_PERIOD, ((1, 1.0, 0.0), (2, 0.28, -1.3), (3, 0.08, 0.5)))
    b = harmonics(t, BREATHE_PERIOD, ((1, 1.0, 0.35), (2, 0.25, -0.9)))
    return {"spine": -0.006 * a * X, "chest": -0.014 * a * X, "upperChest": -0.018 * a * X,
            "leftShoulder": 0.013 * a * Z, "rightShoulder": -0.009 * b * Z,
            "neck": 0.02 * a * X}


def sway_fn(t: np.ndarray) -> dict[str, np.ndarray]:
    def h(*terms: tuple[int, float, float]) -> np.ndarray:
        return harmonics(t, SWAY_PERIOD, terms)
    roll = 0.022 * h((1, 1.0, 0.0), (2, 0.35, 0.9), (3, 0.12, -0.4))
    pitch = 0.006 * h((2, 1.0, 0.3), (3, 0.4, 1.7))
    yaw = 0.05 * h((1, 0.6, 2.0), (2, 0.5, -0.7), (3, 0.3, 0.4))
    nod = 0.03 * h((2, 0.7, 1.1), (3, 0.5, -1.9))
    # lower arms bend about their hinge (local -s Y), upper arms swing forward and out
    left_arm = h((1, 1.0, 0.8), (2, 0.5, -0.3), (3, 0.3, 2.2))
    right_arm = h((1, 0.7, 2.9), (2, 0.6, 1.4), (3, 0.4, -1.0))
    return {"hips": roll * Z + pitch * X, "leftUpperLeg": -roll * Z - pitch * X,
            "rightUpperLeg": -roll * Z - pitch * X, "spine": -0.6 * roll * Z,
            "chest": -0.3 * roll * Z, "neck": -0.1 * roll * Z + 0.4 * yaw * Y + 0.4 * nod * X,
            "head": 0.6 * yaw * Y + 0.6 * nod * X,
            "leftUpperArm": 0.008 * left_arm * Y + 0.005 * left_arm * Z,
            "rightUpperArm": -0.007 * right_arm * Y - 0.004 * right_arm * Z,
            "leftLowerArm": -0.018 * left_arm * Y, "rightLowerArm": 0.015 * right_arm * Y}


GESTURE_JOINTS = UPPER_BODY


def motions() -> list[Motion]:
    return [
        Motion("hello", "gesture", [("raise", False, False), ("wave", False, False),
                                    ("lower", False, False)],
               [("energy", 0.0, 1.0, 0.5)], hello_samples(), GESTURE_JOINTS),
        Motion("beat", "gesture", [("prepare", False, False), ("downstroke", False, False),
                                   ("rebound", False, False), ("return", False, False)],
               [("volume", 0.0, 10.0, 5.0), ("tempo", 0.0, 1.0, 0.5)], beat_samples(),
               GESTURE_JOINTS),
        Motion("show_size", "gesture", [("raise", False, False), ("stroke", False, False),
                                        ("hold", False, True), ("lower", False, False)],
               [("size", 0.0, 1.0, 0.5)], show_size_samples(), GESTURE_JOINTS),
        Motion("point", "gesture", [("raise", False, False), ("stroke", False, False),
                                    ("retract", False, False)], [], point_samples(),
               GESTURE_JOINTS),
        Motion("fold_arms", "gesture", [("prepare", False, False), ("wind", True, False),
                                        ("folded", True, True), ("unwind", True, False),
                                        ("return", False, False)], [], fold_samples(),
               GESTURE_JOINTS),
        Motion("shrug", "gesture", [("prepare", False, False), ("shrug", False, False),
                                    ("release", False, False)], [], shrug_samples(),
               GESTURE_JOINTS),
        Motion("breathe", "secondary", [("cycle", False, False)], [],
               [Sample("breathe", (), [], [0.0, BREATHE_PERIOD], breathe_fn, BREATHE_PERIOD)],
               sorted(breathe_fn(np.zeros(1)), key=INDEX.get), loop=True),
        Motion("sway", "secondary", [("cycle", False, False)], [],
               [Sample("sway", (), [], [0.0, SWAY_PERIOD], sway_fn, SWAY_PERIOD)],
               sorted(sway_fn(np.zeros(1)), key=INDEX.get), loop=True),
    ]


# --------------------------------------------------------------------------------------
# sampling footage
# --------------------------------------------------------------------------------------
def smootherstep(u: float) -> float:
    return u * u * u * (u * (6 * u - 15) + 10)


def key_times(keys_t: list[float], end: float) -> np.ndarray:
    n = round(end * FPS)
    t = list(np.linspace(0.0, end, n + 1))
    for k in keys_t:
        t += [k - 1 / 60, k - 1 / 120, k, k + 1 / 120, k + 1 / 60]
    t = np.array(sorted(x for x in t if -1e-9 <= x <= end + 1e-9))
    t = np.clip(t, 0.0, end)
    keep = [0]
    for i in range(1, len(t)):  # drop near-duplicates, but keep exact key times
        if t[i] - t[keep[-1]] > 1 / 240 - 1e-9:
            keep.append(i)
        elif any(abs(t[i] - k) < 1e-9 for k in keys_t):
            keep[-1] = i
    t = t[keep]
    t[0], t[-1] = 0.0, end
    return t


def params_at(keys, t: float) -> dict[str, np.ndarray]:
    ts = [k[0] for k in keys]
    i = int(np.clip(np.searchsorted(ts, t, side="right") - 1, 0, len(keys) - 2))
    t0, t1 = ts[i], ts[i + 1]
    w = smootherstep(float(np.clip((t - t0) / (t1 - t0), 0.0, 1.0)))
    a, b = keys[i][1], keys[i + 1][1]
    p = {}
    for k in a:
        v = a[k] + (b[k] - a[k]) * w
        if k.split("_")[0] in DIRECTIONS:
            v = unit(v)
        p[k] = v
    for side, _ in SIDES:
        # the hand turns as one rigid frame (the shortest rotation between the keys):
        # finger direction and palm normal eased apart let the palm pass nearly opposite
        # the fingers and snap the forearm's twist
        fa = frame(a[f"fdir_{side}"], a[f"palm_{side}"])
        fb = frame(b[f"fdir_{side}"], b[f"palm_{side}"])
        f = fa @ rotvec(rotation_vector(fa.T @ fb) * w)
        p[f"fdir_{side}"], p[f"palm_{side}"] = f[:, 0], f[:, 1]
    return p


@dataclass
class Clip:
    name: str
    times: np.ndarray  # (F,)
    rot: dict[str, np.ndarray]  # joint -> (F, 4) xyzw
    worst_penetration: float = -1.0
    min_forearm_gap: float = 1.0
    worst_contact: float = -1.0


def continuous(qs: np.ndarray) -> np.ndarray:
    qs = qs.copy()
    for i in range(1, len(qs)):
        if np.dot(qs[i], qs[i - 1]) < 0:
            qs[i] = -qs[i]
    return qs


def sample_clip(m: Motion, s: Sample) -> Clip:
    if s.loop_fn is not None:
        n = round(s.duration * FPS)
        times = np.linspace(0.0, s.duration, n + 1)
        rot = {j: [] for j in m.joints}
        for k, t in enumerate(times):
            d = s.loop_fn(np.array(t if k < n else 0.0))  # the seam key equals the first
            for j in m.joints:
                rot[j].append(q_from_m(REST_R[j] @ rotvec(d[j])))
        return Clip(s.name, times, {j: continuous(np.array(v)) for j, v in rot.items()})
    end = s.keys[-1][0]
    # the last boundary must equal the animation's end exactly, also as float32
    assert float(np.float32(end)) == end == s.boundaries[-1], (s.name, end)
    times = key_times([k[0] for k in s.keys] + list(s.boundaries), end)
    rot = {j: [] for j in m.joints}
    worst, gap, contact = -1.0, 1.0, -1.0
    for t in times:
        R, W, P = solve(params_at(s.keys, float(t)))
        worst = max(worst, penetration(W, P))
        gap = min(gap, forearm_gap(P))
        contact = max(contact, hand_contact(W, P))
        for j in m.joints:
            rot[j].append(q_from_m(R[j]))
    return Clip(s.name, times, {j: continuous(np.array(v)) for j, v in rot.items()}, worst, gap,
                contact)


# --------------------------------------------------------------------------------------
# mesh
# --------------------------------------------------------------------------------------
MATERIALS = (
    ("dress", (0.16, 0.46, 0.60, 1.0), 0.0, 0.75),
    ("skin", (0.93, 0.74, 0.62, 1.0), 0.0, 0.6),
    ("hair", (0.28, 0.15, 0.08, 1.0), 0.0, 0.55),
    ("dark", (0.06, 0.05, 0.07, 1.0), 0.0, 0.35),
)


# Morph targets (mouth shapes named after mpmlc's visemes, docs/speech.md, and a blink):
# per target, the part it moves and that part's scale about its centre (x, y, z) and
# offset (metres). The mouth is a flat dark ellipsoid: open vowels stretch it down.
MORPHS: tuple[Morph, ...] = (
    ("aa", "mouth", (0.95, 4.2, 1.0), (0.0, -0.008, 0.0)),
    ("ih", "mouth", (1.1, 2.2, 1.0), (0.0, -0.003, 0.0)),
    ("ou", "mouth", (0.55, 2.4, 1.2), (0.0, -0.003, 0.003)),
    ("ee", "mouth", (1.3, 1.8, 1.0), (0.0, -0.002, 0.0)),
    ("oh", "mouth", (0.75, 3.4, 1.1), (0.0, -0.006, 0.002)),
    ("closed", "mouth", (1.05, 0.3, 1.0), (0.0, 0.0, 0.0)),
    ("blink", "eye", (1.05, 0.08, 1.0), (0.0, -0.004, 0.0)),
)


def ellipsoid(joint, material, centre, axes, semi, nu=16, nv=10) -> Part:
    th = np.linspace(0, 2 * np.pi, nu + 1)
    ph = np.linspace(0, np.pi, nv + 1)
    P, T = np.meshgrid(ph, th, indexing="ij")
    u = np.stack([np.sin(P) * np.cos(T), np.cos(P), np.sin(P) * np.sin(T)], axis=-1).reshape(-1, 3)
    semi = np.asarray(semi, float)
    pos = np.asarray(centre, float) + (u * semi) @ np.asarray(axes).T
    nrm = (u / semi) @ np.asarray(axes).T
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    tri = []
    w = nu + 1
    for i in range(nv):
        for j in range(nu):
            a, b, c, d = i * w + j, i * w + j + 1, (i + 1) * w + j + 1, (i + 1) * w + j
            if i != nv - 1:
                tri.append((a, d, c))
            if i != 0:
                tri.append((a, c, b))
    return _oriented(Part(joint, material, pos, nrm, np.array(tri),
                          centre=np.asarray(centre, float)))


def frustum(joint, material, y0, r0, y1, r1, depth=0.8, nu=24) -> Part:
    th = np.linspace(0, 2 * np.pi, nu + 1)
    ring = np.stack([np.cos(th), np.zeros_like(th), np.sin(th) * depth], axis=1)
    pos = np.concatenate([ring * r0 + [0, y0, 0], ring * r1 + [0, y1, 0]])
    slope = (r1 - r0) / (y0 - y1)
    n = np.stack([np.cos(th), np.full_like(th, slope), np.sin(th) / depth], axis=1)
    nrm = np.concatenate([n, n])
    nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
    w = nu + 1
    tri = [(j, j + 1, w + j + 1) for j in range(nu)] + [(j, w + j + 1, w + j) for j in range(nu)]
    return _oriented(Part(joint, material, pos, nrm, np.array(tri)))


def _oriented(p: Part) -> Part:
    v = p.pos[p.tri]
    cr = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
    if np.sum(cr * p.nrm[p.tri].mean(axis=1)) < 0:
        p.tri = p.tri[:, ::-1].copy()
    return p


def bone_part(joint, child_pos, material, radius, extra=0.015, flat=1.0, nu=14, nv=8):
    a, b = REST_P[joint], child_pos
    W = REST_W[joint]
    axis = unit(b - a)
    # the bone's side axes from the joint's frame, so flattened parts (hands) follow it
    side = W[:, 2] - np.dot(W[:, 2], axis) * axis
    axes = frame(axis, side)
    half = np.linalg.norm(b - a) / 2 + extra
    return ellipsoid(joint, material, (a + b) / 2, axes, (half, radius * flat, radius), nu, nv)


def body_parts() -> list[Part]:
    P, W = REST_P, REST_W
    parts = []
    for joint, c, semi in OBSTACLES[:4]:
        parts.append(ellipsoid(joint, "dress", c, np.eye(3), semi, 22, 14))
    parts.append(ellipsoid("neck", "skin", (0, 1.405, -0.005), np.eye(3), (0.04, 0.07, 0.04)))
    parts.append(ellipsoid("head", "skin", (0, 1.515, 0.012), np.eye(3), (0.083, 0.10, 0.093),
                           22, 16))
    parts.append(ellipsoid("head", "hair", (0, 1.535, -0.012), np.eye(3),
                           (0.091, 0.097, 0.091), 22, 16))
    parts.append(ellipsoid("head", "hair", (0, 1.47, -0.06), np.eye(3), (0.088, 0.085, 0.05),
                           18, 12))
    for s in (1.0, -1.0):
        parts.append(ellipsoid("head", "dark", (0.031 * s, 1.522, 0.094), np.eye(3),
                               (0.011, 0.013, 0.008), 10, 6))
        parts[-1].role = "eye"
        parts.append(ellipsoid("head", "hair", (0.032 * s, 1.551, 0.093), rotvec(Z * 0.15 * s),
                               (0.02, 0.004, 0.006), 8, 4))
    parts.append(ellipsoid("head", "dark", (0, 1.466, 0.097), np.eye(3), (0.018, 0.005, 0.006),
                           10, 4))
    parts[-1].role = "mouth"
    parts.append(ellipsoid("head", "skin", (0, 1.495, 0.105), np.eye(3), (0.011, 0.018, 0.012),
                           8, 6))
    parts.append(frustum("hips", "dress", 0.98, 0.14, 0.60, 0.215, 0.8))
    for side, s in SIDES:
        parts.append(bone_part(f"{side}Shoulder", P[f"{side}UpperArm"], "dress", 0.05, 0.03))
        parts.append(bone_part(f"{side}UpperArm", P[f"{side}LowerArm"], "dress", 0.042, 0.02))
        parts.append(bone_part(f"{side}LowerArm", P[f"{side}Hand"], "skin", 0.032, 0.02))
        palm_end = P[f"{side}Hand"] + W[f"{side}Hand"] @ (0.085 * s * X)
        parts.append(bone_part(f"{side}Hand", palm_end, "skin", 0.04, 0.0, flat=0.4))
        for f in FINGERS:
            chain = [f"{side}{f}{seg}" for seg in SEGMENTS]
            ends = [P[chain[1]], P[chain[2]], tip(W, P, side, f)]
            for k, (jn, e) in enumerate(zip(chain, ends)):
                r = (0.0105 if f == "Thumb" else 0.0095) * (1.0 - 0.08 * k)
                parts.append(bone_part(jn, e, "skin", r, 0.006, nu=8, nv=6))
        parts.append(bone_part(f"{side}UpperLeg", P[f"{side}LowerLeg"], "skin", 0.062, 0.02))
        parts.append(bone_part(f"{side}LowerLeg", P[f"{side}Foot"], "skin", 0.046, 0.02))
        foot = P[f"{side}Foot"]
        parts.append(ellipsoid(f"{side}Foot", "dark", (foot[0], 0.045, foot[2] + 0.04),
                               np.eye(3), (0.045, 0.045, 0.1)))
        toes = P[f"{side}Toes"]
        parts.append(ellipsoid(f"{side}Toes", "dark", (toes[0], 0.025, toes[2] + 0.03),
                               np.eye(3), (0.042, 0.025, 0.05)))
    return parts


# --------------------------------------------------------------------------------------
# glTF and VRM writing
# --------------------------------------------------------------------------------------
GIRL_RIG = Rig(JOINTS, REST_Q)
GENERATOR = "mpmlc girl author.py"


def write_girl(path: Path) -> None:
    write_model(path, "girl", GENERATOR, GIRL_RIG, body_parts(), MATERIALS, MORPHS,
                double_sided=("dress",))


EYES = (0.0, 1.522, 0.094)  # between the eyes (the eye parts of body_parts)


def tpose_rig(joints: list[Joint]) -> Rig:
    """The rig resting in the VRM T-pose: every joint of ``joints`` (the girl's names,
    tree and bone axes) unrotated, so arms, hands and fingers lie along X, but the
    thumbs, turned level to 45 degrees between X and +Z."""
    R = {j.name: np.eye(3) for j in joints}
    for side, s in SIDES:
        R[f"{side}ThumbProximal"] = thumb_rotation(thumb_dir(s), s)
    return Rig(joints, {n: np.array([f32(v) for v in q_from_m(m)]) for n, m in R.items()})


def write_girl_vrm(path: Path) -> None:
    """girl.vrm: the girl in the VRM T-pose (same nodes and translations as girl.glb, only
    the rest rotations differ), her mesh moved rigidly with its joints from her A pose."""
    rig = tpose_rig(JOINTS)
    wm = world_matrices(rig)
    to = {n: wm[i] for i, n in enumerate(NAMES)}
    a_pose = {}
    for n in NAMES:
        a_pose[n] = np.eye(4)
        a_pose[n][:3, :3], a_pose[n][:3, 3] = REST_W[n], REST_P[n]
    parts = repose(body_parts(), a_pose, to)
    eyes = np.array(EYES) - wm[INDEX["head"]][:3, 3]
    write_model(path, "girl", GENERATOR, rig, parts, MATERIALS, MORPHS,
                double_sided=("dress",),
                extend=lambda g, body: vrmc_vrm(g, body, NAMES, [m[0] for m in MORPHS],
                                                "girl", "1.0", eyes))


def write_footage(path: Path, clips: list[Clip]) -> None:
    b = Builder(GENERATOR)
    b.skeleton_nodes(GIRL_RIG)
    b.g.scenes.append(G.Scene(name="footage", nodes=[0]))
    b.g.scene = 0
    for c in clips:
        anim = G.Animation(name=c.name)
        t_acc = b.accessor(c.times.astype(np.float32), G.FLOAT, G.SCALAR, minmax=True)
        for j in sorted(c.rot, key=INDEX.get):
            q = c.rot[j].astype(np.float32)
            q /= np.linalg.norm(q, axis=1, keepdims=True)
            o = b.accessor(q, G.FLOAT, G.VEC4)
            anim.samplers.append(G.AnimationSampler(input=t_acc, output=o, interpolation="LINEAR"))
            anim.channels.append(G.AnimationChannel(
                sampler=len(anim.samplers) - 1, target=G.AnimationChannelTarget(
                    node=INDEX[j], path="rotation")))
        b.g.animations.append(anim)
    b.finish(path)


def fmt(x: float) -> str:
    s = f"{x:.4f}".rstrip("0")
    return s + "0" if s.endswith(".") else s


def library_xml(ms: list[Motion]) -> str:
    out = ['<?xml version="1.0" encoding="UTF-8"?>',
           "<!-- Generated by samples/characters/girl/author.py; edit that and rebuild. -->",
           '<MotionLibrary version="1.0" skeleton="girl.glb" transitionRate="0.5">']
    for m in ms:
        loop = ' loop="true"' if m.loop else ""
        out.append(f'  <Motion name="{m.name}" kind="{m.kind}"{loop}>')
        for name, lo, hi, de in m.adverbs:
            out.append(f'    <Adverb name="{name}" min="{fmt(lo)}" max="{fmt(hi)}" '
                       f'default="{fmt(de)}"/>')
        for name, vital, hold in m.phases:
            flags = (' vital="true"' if vital else "") + (' hold="true"' if hold else "")
            out.append(f'    <Phase name="{name}"{flags}/>')
        for s in m.samples:
            pos = " ".join(f"{v:.6g}" for v in s.position)
            out.append(f'    <Sample name="{s.name}" footage="footage.glb" animation="{s.name}" '
                       f'position="{pos}">')
            out.append("      " + " ".join(f'<Boundary time="{fmt(t)}"/>' for t in s.boundaries))
            out.append("    </Sample>")
        out.append("  </Motion>")
    out.append("</MotionLibrary>")
    return "\n".join(out) + "\n"


README = """\
# girl: the bundled character and default motion library

Everything in this folder is **generated** by `samples/characters/girl/author.py`; do not
edit these files by hand. Change the generator and rebuild from the repository root:

    .venv/bin/python samples/characters/girl/author.py

The output is byte-identical on every run (`tests/library/test_bundled_girl.py` checks that
the committed files equal a fresh build).

| file | what |
|---|---|
| `girl.glb` | the character: 52 joints with VRM-style names (`hips` is the root), one skin, a rigidly skinned low-poly body (ellipsoids per bone), 4 materials, 7 morph targets (sparse): the mouth shapes `aa`, `ih`, `ou`, `ee`, `oh`, `closed` (the visemes of docs/speech.md) and `blink`, no animation |
| `girl.vrm` | the same character as a VRM 1.0 avatar (`VRMC_vrm`): the same nodes, translations, mesh and materials, resting in the VRM T-pose (arms, hands and fingers along X, palms down, thumbs level at 45 degrees forward; only the rest rotations and the mesh's pose differ), the humanoid bones from the joint names (the thumb's three as VRM 1.0's `ThumbMetacarpal`, `ThumbProximal`, `ThumbDistal`), the expressions `aa`, `ih`, `ou`, `ee`, `oh`, `blink` (presets) and `closed` (custom) bound to the morph targets of the same names, `lookAt` and `firstPerson` |
| `footage.glb` | the same skeleton nodes (same names and rest TRS), one animation per library sample, LINEAR rotation channels |
| `library.xml` | the motion library (`spec/library.md`): motions, adverbs, phases, samples, boundaries |

Conventions: Y up, the character faces +Z, her left hand is on +X, metres, seconds,
quaternions `(x, y, z, w)`. About 1.6 m tall, feet on y = 0. The rest pose is a relaxed
A pose (arms down, elbows a little bent); the rest rotations of the arm and finger joints
encode it, the trunk and legs have identity rest rotations. Every footage starts and ends
exactly at the rest pose; the gestures animate the same 43 upper-body joints (trunk from
`spine` up, shoulders, arms, hands, fingers); `breathe` and `sway` animate only their few
joints and loop C1 (first key equals last key).

Motions: `hello` (adverb `energy`), `beat` (`volume`, `tempo`), `show_size` (`size`),
`point`, `fold_arms` (vital wind/folded/unwind, the fold is a hold), `shrug`, and the
secondary loops `breathe` (4 s) and `sway` (9 s, a weight shift, head and arms).

Pictures of every gesture at its stroke: `.venv/bin/python
samples/characters/girl/render_gestures.py` (headless Blender 3.4) writes
`docs/images/gestures/<motion>.png` and `overview.png`.

Licence: made for this project and dedicated to the public domain (CC0 1.0): use, change
and redistribute it for any purpose, without conditions.
"""


def build(out_dir: Path | str = DEFAULT_OUT, check: bool = True) -> dict[str, object]:
    """Write girl.glb, footage.glb, library.xml and README.md into ``out_dir``."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    ms = motions()
    clips, report = [], {}
    for m in ms:
        for s in m.samples:
            c = sample_clip(m, s)
            clips.append(c)
            report[s.name] = (c.worst_penetration, c.min_forearm_gap)
            if check and m.kind == "gesture":
                if c.worst_penetration > 0:
                    raise AssertionError(f"{s.name}: a hand or forearm enters the body "
                                         f"({c.worst_penetration:.3f})")
                if c.worst_contact > 0:
                    raise AssertionError(f"{s.name}: a finger or hand enters the other arm "
                                         f"({c.worst_contact:.3f} m)")
                if c.min_forearm_gap < 0.064:
                    raise AssertionError(f"{s.name}: the forearms pass through each other "
                                         f"(gap {c.min_forearm_gap:.3f} m)")
    write_girl(out / "girl.glb")
    write_girl_vrm(out / "girl.vrm")
    write_footage(out / "footage.glb", clips)
    (out / "library.xml").write_text(library_xml(ms), encoding="utf-8")
    (out / "README.md").write_text(README, encoding="utf-8")
    return report


if __name__ == "__main__":
    rep = build(sys.argv[1] if len(sys.argv) > 1 else DEFAULT_OUT)
    for k, (pen, gap) in rep.items():
        print(f"{k:24s} penetration {pen:+.3f}  forearm gap {gap:.3f} m")
