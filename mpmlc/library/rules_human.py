"""Lint rules on how human a gesture's footage moves (LP060-LP064, docs/library.md).

Joints are grouped by name (VRM, Mixamo and CMU spellings, any case): forearm
(`lowerArm`, `ForeArm`, `elbow`), wrist (`hand`, `wrist`, no finger word), neck, head,
knee (`lowerLeg`, `shin`, `knee`, CMU's `LeftLeg`), fingers. Each gesture sample is
read at its footage's keys from its first to its last boundary; speeds are key to key
(exact for slerp, which turns at a constant speed between keys), a key interval under
1/120 s taken as 1/120 s (a STEP key's jump shows for one frame at 120 fps).

- LP060 a joint group's peak angular speed above the human limit (LIMITS: the 99.5th
  percentiles of the real conversational capture, rounded up; the head's in the world,
  the others local);
- LP061 the forearm's twist (pronation and supination: the turn of the wrist about the
  forearm's axis from rest, whichever of elbow and wrist carries it) beyond TWIST_LIMIT;
- LP062 an elbow or knee leaving its hinge plane by more than HINGE_LIMIT;
- LP063 a still body: no joint outside the arms and fingers turns faster than
  STILL_SPEED (in the world) during the whole gesture;
- LP064 a hand or finger vertex of the skeleton's mesh inside another body part (a closed
  convex piece of the mesh) at a hold phase, or, for a gesture without one, where its
  essential part begins and ends.
"""

from __future__ import annotations

import math
import re

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.library.rules_motion import _valid_boundaries
from mpmlc.library.types import LoadedLibrary, Skeleton
from mpmlc.motion import quat, sampling
from mpmlc.motion.blend import SampleTrack
from mpmlc.records import dataclass

# rad/s: the 99.5th percentiles of the real conversational capture (Greta, CMU, MocapBank;
# docs/library.md has the table), rounded up: forearm up to 11.6, wrist 18.6, neck 1.5,
# head in the world 1.74; percentiles, because raw capture has spikes (strong_gesture's
# elbow reaches 33.9, a CMU Euler flip)
FRAME = 1.0 / 120.0  # seconds: the shortest time a change takes on screen
LIMITS = {"forearm": 15.0, "wrist": 22.0, "neck": 2.5, "head": 2.0}
TWIST_LIMIT = math.radians(95.0)  # supination stops near 90 degrees
HINGE_LIMIT = math.radians(5.0)
STILL_SPEED = 0.4  # rad/s: every clip of the capture moves its head at 0.6 to 1.6
_BENT = math.radians(10.0)  # a hinge at least this bent tells its plane
_FINGER = re.compile(r"thumb|index|middle|ring|little|pinky|finger", re.IGNORECASE)
_GROUPS = (("forearm", re.compile(r"lower_?arm|fore_?arm|elbow", re.IGNORECASE)),
           ("wrist", re.compile(r"hand|wrist", re.IGNORECASE)),
           ("neck", re.compile(r"neck", re.IGNORECASE)),
           ("head", re.compile(r"head", re.IGNORECASE)),
           ("knee", re.compile(r"lower_?leg|shin|knee|^(left|right|l|r)?_?leg$", re.IGNORECASE)))
_ARM = re.compile(r"shoulder|clavicle|collar|arm|elbow|hand|wrist", re.IGNORECASE)


def group(name: str) -> str | None:
    """The joint group of a joint name, or None.

    >>> [group(n) for n in ("leftLowerArm", "RightForeArm", "LeftHand", "leftIndexDistal",
    ...                     "Neck1", "head", "LeftLeg", "leftUpperLeg")]
    ['forearm', 'forearm', 'wrist', None, 'neck', 'head', 'knee', None]
    """
    if _FINGER.search(name):
        return None
    for label, pattern in _GROUPS:
        if pattern.search(name):
            return label
    return None


def _children(skeleton: Skeleton) -> dict[int, list[int]]:
    out: dict[int, list[int]] = {}
    for j, p in enumerate(skeleton.parents):
        out.setdefault(int(p), []).append(j)
    return out


def _descendants(skeleton: Skeleton, j: int) -> set[int]:
    kids, out, todo = _children(skeleton), set(), [j]
    while todo:
        k = todo.pop()
        out.add(k)
        todo.extend(kids.get(k, []))
    return out


def _order(skeleton: Skeleton) -> list[int]:
    kids = _children(skeleton)
    order = [int(j) for j in np.flatnonzero(skeleton.parents < 0)]
    for j in order:
        order.extend(kids.get(j, []))
    return order


def world_rotations(skeleton: Skeleton, local: np.ndarray) -> np.ndarray:
    """World rotations (F, J, 4) of local rotations (F, J, 4)."""
    rot = np.zeros_like(local)
    for j in _order(skeleton):
        p = int(skeleton.parents[j])
        rot[:, j] = local[:, j] if p < 0 else quat.multiply(rot[:, p], local[:, j])
    return rot


def world(skeleton: Skeleton, local: np.ndarray, root: np.ndarray | None = None
          ) -> tuple[np.ndarray, np.ndarray]:
    """World rotations (F, J, 4) and positions (F, J, 3) of local rotations (F, J, 4)."""
    frames, count = local.shape[:2]
    rot, pos = np.zeros((frames, count, 4)), np.zeros((frames, count, 3))
    for j in _order(skeleton):
        p = int(skeleton.parents[j])
        if p < 0:
            rot[:, j] = local[:, j]
            pos[:, j] = skeleton.rest_translations[j] if root is None else root
        else:
            rot[:, j] = quat.multiply(rot[:, p], local[:, j])
            pos[:, j] = pos[:, p] + quat.rotate(rot[:, p], skeleton.rest_translations[j])
    return rot, pos


@dataclass(frozen=True)
class Sampled:
    """One gesture sample between its first and last boundary: the footage's key times
    there (F,) (key to key, slerp turns at a constant speed, so speeds between keys are
    exact), local and world rotations (F, J, 4) there, and their speeds."""

    motion: str
    sample: str
    span: Span
    track: SampleTrack
    boundaries: tuple[float, ...]
    times: np.ndarray
    local: np.ndarray
    world: np.ndarray
    speed: np.ndarray  # (F - 1, J) rad/s of the local rotations, key to key
    world_speed: np.ndarray  # (F - 1, J) rad/s of the world rotations


_CACHE: dict[int, tuple[LoadedLibrary, list[Sampled]]] = {}


def gesture_samples(lib: LoadedLibrary) -> list[Sampled]:
    """Every gesture sample whose footage was read and whose boundaries are valid,
    sampled once per library (the rules of this module and rules_contact share it)."""
    cached = _CACHE.get(id(lib))
    if cached is not None and cached[0] is lib:
        return cached[1]
    skeleton = lib.skeleton
    found = []
    for motion in lib.decl.motions:
        if motion.kind != "gesture" or skeleton is None:
            continue
        for sample, track, _ in lib.samples(motion):
            b = sample.boundaries
            if track is None or not _valid_boundaries(track, b, len(motion.phases)):
                continue
            lo, hi = max(b[0], track.times[0]), min(b[-1], track.times[-1])
            keys = np.flatnonzero((track.times > lo) & (track.times < hi))
            ends = np.array([lo, max(hi, lo + 1e-3)])
            at_ends = sampling.sample_rotations(track.times, track.rotations, ends)
            t = np.concatenate([ends[:1], track.times[keys], ends[1:]])
            local = np.concatenate([at_ends[:1], track.rotations[keys], at_ends[1:]])
            found.append((motion.name, sample, track, t, local))
    out: list[Sampled] = []
    if found and skeleton is not None:  # all samples at once: one FK, one speed pass
        ends = np.cumsum([len(f[3]) for f in found])
        local = np.concatenate([f[4] for f in found])
        w = world_rotations(skeleton, local)
        t = np.concatenate([f[3] for f in found])
        # a STEP key (or keys closer than a frame) shows its jump over one frame at 120 fps
        step = np.maximum(np.diff(t), FRAME)[:, None]
        speed = quat.angle_between(local[1:], local[:-1]) / step
        world_speed = quat.angle_between(w[1:], w[:-1]) / step
        starts = np.concatenate([[0], ends[:-1]])
        out = [Sampled(m, smp.name, smp.span, track, smp.boundaries, times, loc, w[a:e],
                       speed[a:e - 1], world_speed[a:e - 1])
               for (m, smp, track, times, loc), a, e in zip(found, starts, ends)]
    _CACHE.clear()
    _CACHE[id(lib)] = (lib, out)
    return out


def check_speed(lib: LoadedLibrary, sink: Sink) -> None:
    """LP060: a joint group faster than a human's."""
    skeleton = lib.skeleton
    if skeleton is None:
        return
    groups = {j: g for j, n in enumerate(skeleton.names) if (g := group(n)) in LIMITS}
    heads = [j for j, label in groups.items() if label == "head"]
    for smp in gesture_samples(lib):
        motion, name, span, t = smp.motion, smp.sample, smp.span, smp.times
        speeds = smp.speed.copy()
        speeds[:, heads] = smp.world_speed[:, heads]
        worst = max(groups, key=lambda j: speeds[:, j].max() / LIMITS[groups[j]], default=None)
        if worst is None:
            continue
        peak, limit = float(speeds[:, worst].max()), LIMITS[groups[worst]]
        if peak > limit:
            at = float(t[int(np.argmax(speeds[:, worst])) + 1])
            sink.warning(codes.TOO_FAST, f"motion '{motion}', sample '{name}': joint "
                       f"'{skeleton.names[worst]}' turns at {peak:.1f} rad/s at {at:.3f} s, "
                       f"faster than a human {groups[worst]} ({limit:g} rad/s)", span,
                       hint="spread the movement over more time, or smooth the keys there")


def _axis(skeleton: Skeleton, j: int) -> tuple[int, np.ndarray] | None:
    """The child of `j` its bone points at (the longest offset) and that offset's unit."""
    kids = [k for k in _children(skeleton).get(j, [])
            if np.linalg.norm(skeleton.rest_translations[k]) > 1e-6]
    if not kids:
        return None
    k = max(kids, key=lambda c: float(np.linalg.norm(skeleton.rest_translations[c])))
    v = skeleton.rest_translations[k]
    return k, v / np.linalg.norm(v)


def _swing_between(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Shortest rotations (F, 4) taking unit vectors a (F, 3) onto b (F, 3)."""
    w = 1.0 + np.einsum("fi,fi->f", a, b)
    q = np.concatenate([np.cross(a, b), w[:, None]], axis=-1)
    opposite = w < 1e-9
    if opposite.any():  # half a turn about any axis normal to a
        normal = np.cross(a[opposite], [1.0, 0.0, 0.0])
        weak = np.linalg.norm(normal, axis=-1) < 1e-6
        normal[weak] = np.cross(a[opposite][weak], [0.0, 1.0, 0.0])
        q[opposite] = np.concatenate([normal, np.zeros((len(normal), 1))], axis=-1)
    return quat.normalize(q)


def forearm_twist(skeleton: Skeleton, local: np.ndarray, elbow: int, wrist: int,
                  axis: np.ndarray) -> np.ndarray:
    """Twist angles (F,) from rest of the wrist about the forearm's own axis, in the upper
    arm's frame, once the swing taking the rest forearm onto the current one is out."""
    rest = skeleton.rest_rotations
    chain = quat.multiply(local[:, elbow], local[:, wrist])
    rest_chain = quat.multiply(rest[elbow], rest[wrist])
    d0 = np.broadcast_to(quat.rotate(rest[elbow], axis), (*chain.shape[:1], 3))
    d = quat.rotate(local[:, elbow], np.broadcast_to(axis, d0.shape))
    swing = _swing_between(np.ascontiguousarray(d0), d)
    rel = quat.multiply(chain, quat.inverse(quat.multiply(swing, rest_chain)))
    rel = rel * np.where(rel[:, 3:] < 0.0, -1.0, 1.0)  # the short way round
    along: np.ndarray = np.einsum("fi,fi->f", rel[:, :3], d)
    twist: np.ndarray = np.abs(2.0 * np.arctan2(along, rel[:, 3]))
    return twist


def check_twist(lib: LoadedLibrary, sink: Sink) -> None:
    """LP061: a forearm twisted beyond pronation and supination."""
    skeleton = lib.skeleton
    if skeleton is None:
        return
    arms = []
    for j, n in enumerate(skeleton.names):
        bone = _axis(skeleton, j) if group(n) == "forearm" else None
        if bone is not None and group(skeleton.names[bone[0]]) == "wrist":
            arms.append((j, bone[0], bone[1]))
    samples = gesture_samples(lib)
    if not samples or not arms:
        return
    cuts = np.cumsum([len(g.times) for g in samples])[:-1]
    local = np.concatenate([g.local for g in samples])
    twists = [np.split(forearm_twist(skeleton, local, e, w, a), cuts) for e, w, a in arms]
    for k, g in enumerate(samples):
        motion, name, span, t = g.motion, g.sample, g.span, g.times
        for (elbow, _, _), per_sample in zip(arms, twists):
            twist = per_sample[k]
            if twist.max() > TWIST_LIMIT:
                at = float(t[int(np.argmax(twist))])
                sink.warning(codes.TWIST_RANGE, f"motion '{motion}', sample '{name}': the "
                             "forearm "
                           f"'{skeleton.names[elbow]}' twists {math.degrees(twist.max()):.0f} "
                           f"deg from rest at {at:.3f} s (a human forearm turns at most "
                           f"{math.degrees(TWIST_LIMIT):.0f})", span,
                           hint="turn the palm less, or let the upper arm rotate too")
                break


def check_hinges(lib: LoadedLibrary, sink: Sink) -> None:
    """LP062: an elbow or knee bent out of its hinge plane. The plane holds the parent
    bone and the rest direction of the bone; a joint straight at rest takes the plane its
    bent frames share over the whole library."""
    skeleton = lib.skeleton
    if skeleton is None:
        return
    samples = gesture_samples(lib)
    locals_ = [g.local for g in samples]
    for j, n in enumerate(skeleton.names):
        bone = _axis(skeleton, j) if group(n) in ("forearm", "knee") else None
        parent_bone = skeleton.rest_translations[j]
        if bone is None or np.linalg.norm(parent_bone) < 1e-6:
            continue
        upper = parent_bone / np.linalg.norm(parent_bone)
        dirs = [quat.rotate(q[:, j], np.broadcast_to(bone[1], (len(q), 3))) for q in locals_]
        normal = np.cross(upper, quat.rotate(skeleton.rest_rotations[j], bone[1]))
        if np.linalg.norm(normal) < math.sin(_BENT):
            crosses = np.cross(upper, np.concatenate(dirs)) if dirs else np.zeros((0, 3))
            crosses = crosses[np.linalg.norm(crosses, axis=-1) > math.sin(_BENT)]
            if len(crosses) == 0:
                continue
            # a hinge bends one way: orient the crosses alike, then average
            crosses *= np.sign(crosses @ crosses[0])[:, None]
            normal = crosses.mean(axis=0)
        normal = normal / np.linalg.norm(normal)
        for g, d in zip(samples, dirs):
            motion, name, span, t = g.motion, g.sample, g.span, g.times
            off = np.arcsin(np.clip(np.abs(d @ normal), 0.0, 1.0))
            if off.max() > HINGE_LIMIT:
                at = float(t[int(np.argmax(off))])
                sink.warning(codes.OFF_HINGE, f"motion '{motion}', sample '{name}': joint "
                             f"'{n}' bends "
                           f"{math.degrees(off.max()):.1f} deg out of its hinge plane at "
                           f"{at:.3f} s (at most {math.degrees(HINGE_LIMIT):.0f})", span,
                           hint="bend it about its hinge axis only; turn the upper bone "
                           "instead")


def check_still_body(lib: LoadedLibrary, sink: Sink) -> None:
    """LP063: a gesture that moves nothing but the arms (a mannequin's)."""
    skeleton = lib.skeleton
    if skeleton is None:
        return
    limbs: set[int] = set()
    for j, n in enumerate(skeleton.names):
        if _ARM.search(n):
            limbs |= _descendants(skeleton, j)
    body = [j for j in range(len(skeleton.names)) if j not in limbs]
    if not body:
        return
    for g in gesture_samples(lib):
        motion, name, span = g.motion, g.sample, g.span
        peak = float(g.world_speed[:, body].max())
        if peak < STILL_SPEED:
            sink.warning(codes.STILL_BODY, f"motion '{motion}', sample '{name}': nothing but "
                         f"the arms moves (head and trunk peak at {peak:.2f} rad/s, a person's at "
                         f"least {STILL_SPEED:g})", span,
                         hint="let the head and trunk follow the gesture a little")
