"""Transitions between two junction points (motion.md section 4, paper 3.2.2-3.2.5).

Per DOF (each joint rotation, then the root translation) a cubic Bezier from the start
junction ``C_S`` (value, velocity) to the end junction ``C_E`` gives the DOF's duration
(eq. 5); all DOFs share ``dur_max``. The curve actually played is the compound blend
``(1 - u) tr0(u) + u tr1(u)`` (eq. 6-7; slerp for rotations), ``u = t / dur_max``:

- ``tr0`` = Bezier ``F`` from ``C_S`` (tangent ``v_S``) to ``L(f_i)`` with its last two
  control points ``L(2 f_i / 3), L(f_i)`` on the straight interpolation ``L``, played at
  ``u / f_i`` for ``u < f_i``, then ``L(u)``;
- ``tr1`` = mirror image: ``L(u)``, then for ``u > 1 - f_i`` the Bezier ``G`` from
  ``L(1 - f_i)`` (first two controls on ``L``) to ``C_E`` with tangent ``v_E``.

``F`` and ``G`` are played over ``f_i dur_max`` seconds, so their inner controls are
built with ``T = f_i dur_max``; with ``tr0(0) = tr1(0) = C_S`` (and ``tr0(1) = tr1(1) =
C_E``) the blend adds no velocity at the ends: the transition is C1 at both junctions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpmlc.motion import quat
from mpmlc.motion.bezier import (
    bezier_points_at,
    bezier_rotations_at,
)
from mpmlc.records import dataclass

Array = NDArray[np.float64]

MIN_DURATION = 0.1
MAX_DURATION = 2.0
# Smallest f_i = dur_i / dur_max: a DOF whose eq. 5 duration is 0 (no movement, or a
# limb length of 0) still gets a short Bezier head and tail, so the velocity at the
# junctions is matched in every case.
MIN_FRACTION = 0.05
# Deviation from the paper (docs/bake.md): a rotation's head and tail Beziers last at
# least this fraction of dur_max. With the paper's f_i, a light joint (a finger, a hand:
# a small limb length l_i gives a small f_i) leaves its junction and joins the
# constant-speed straight interpolation within a few milliseconds, which reads as
# mechanical; with f_i >= 0.5 it eases in and out over the whole transition. The blend
# still starts and ends exactly at the junctions' values and velocities (C1).
EASE_FRACTION = 0.5
# Largest rotation from a junction to its tangent control point (|omega| f_i dur_max / 3).
# A faster junction gets a shorter head (or tail) Bezier instead: still exactly C1, and
# the quaternion Bezier and the tr0/tr1 slerp stay far from antipodal (no pops).
MAX_TANGENT_ANGLE = np.pi / 2


@dataclass(frozen=True, eq=False)
class Junction:
    """A skeleton configuration with its velocity (a junction point).

    rotations (J, 4) xyzw; angular_velocity (J, 3) local-frame rad/s; translation (3,)
    root metres; velocity (3,) root m/s.
    """

    rotations: np.ndarray
    angular_velocity: np.ndarray
    translation: np.ndarray
    velocity: np.ndarray

    @cached_property
    def tail_corner(self) -> tuple[Array, Array]:
        """As the end ``C_E`` of eq. 5's polygon: its inner corner ``b2 = q exp(-w / 3)``
        (``T = 1 s``) and the side from it to ``b3 = q``. Both as if ``C_E`` were not
        moved into the start's hemisphere: the polygon's sides are angles, which a
        joint's sign does not change (bit for bit: negating a factor negates each
        product and sum exactly), so an end junction met again (a gesture's entry, the
        rest pose) has them computed once."""
        q = np.asarray(self.rotations, dtype=np.float64)
        w = np.asarray(self.angular_velocity, dtype=np.float64)
        corner = quat.multiply(q, quat.exp_map(w * (-1.0 / 3.0)))
        return corner, quat.angle_between(corner, q)


def junction_from_poses(rotations: ArrayLike, translations: ArrayLike, h: float,
                        scheme: str = "central") -> Junction:
    """A junction from three poses ``h`` seconds apart: ``(3, J, 4), (3, 3) -> Junction``.

    ``scheme="central"``: poses at ``t - h, t, t + h`` (motion.md, ``h = 1/240``);
    ``"backward"``: at ``t - 2h, t - h, t`` (the end of a motion: a vital run, where the
    motion's velocity may jump after ``t``); ``"forward"``: at ``t, t + h, t + 2h`` (the
    start of B's phase 1). Second-order differences of ``log_map(q_t^-1 q)``, local frame.

    >>> r = quat.exp_map(np.array([[[0, 0, -0.01]], [[0, 0, 0.0]], [[0, 0, 0.01]]]))
    >>> j = junction_from_poses(r, [[0, 0, 0], [1.0, 0, 0], [2.0, 0, 0]], 0.01)
    >>> np.round(j.angular_velocity, 9).tolist(), j.velocity.tolist()
    ([[0.0, 0.0, 1.0]], [100.0, 0.0, 0.0])
    """
    r = np.asarray(rotations, dtype=np.float64)
    p = np.asarray(translations, dtype=np.float64)
    if scheme == "central":
        c = 1
    elif scheme == "backward":
        c = 2
    elif scheme == "forward":
        c = 0
    else:
        raise ValueError(f"unknown scheme {scheme!r}")
    q = r[c]
    inv = quat.inverse(q)
    # the two other poses relative to q in one call (the maps work per quaternion: the
    # same bits as one call each); q relative to itself is 0, and its terms below are
    # left out where that changes no bit (3 * +0 - x is 0.0 - x; -3 * +0 + x is x)
    others = (slice(1, 3), slice(0, 3, 2), slice(0, 2))[c]  # forward, central, backward
    rel = quat.log_map(quat.multiply(inv[None], r[others]))  # (2, J, 3)
    if c == 1:
        w = (rel[1] - rel[0]) / (2.0 * h)
        v = (p[2] - p[0]) / (2.0 * h)
    elif c == 2:
        w = (0.0 - 4.0 * rel[1] + rel[0]) / (2.0 * h)
        v = (3.0 * p[2] - 4.0 * p[1] + p[0]) / (2.0 * h)
    else:
        w = (4.0 * rel[0] - rel[1]) / (2.0 * h)
        v = (-3.0 * p[0] + 4.0 * p[1] - p[2]) / (2.0 * h)
    return Junction(rotations=q.copy(), angular_velocity=w, translation=p[c].copy(), velocity=v)


@dataclass(frozen=True, eq=False)
class TransitionPlan:
    """Everything needed to evaluate a transition; arrays float64.

    durations (J+1,): eq. 5 per DOF (J rotations, then the root translation), unclamped;
    duration: ``dur_max`` clamped to [0.1, 2.0] s; fractions (J+1,): ``f_i`` in
    [MIN_FRACTION, 1]; head_fractions / tail_fractions (J+1,): the ``f_i`` used by tr0 /
    tr1, lowered where a fast junction would put its tangent control point more than
    MAX_TANGENT_ANGLE away (rotations only); end_rotations (J, 4): ``C_E`` in the
    hemisphere of ``C_S``;
    head_rotations / tail_rotations (4, J, 4): controls of ``F`` / ``G``;
    head_translation / tail_translation (4, 3): the same for the root.
    """

    start: Junction
    end: Junction
    durations: np.ndarray
    duration: float
    fractions: np.ndarray
    head_fractions: np.ndarray
    tail_fractions: np.ndarray
    end_rotations: np.ndarray
    head_rotations: np.ndarray
    tail_rotations: np.ndarray
    head_translation: np.ndarray
    tail_translation: np.ndarray


@dataclass(frozen=True, eq=False)
class TransitionTiming:
    """Eq. 5 for one pair of junctions: what a transition's duration needs, and what
    `plan_from_timing` builds the rest of the plan from. ``end_rotations (J, 4)``: ``C_E``
    in the hemisphere of ``C_S``; ``durations (J+1,)``; ``duration``: ``dur_max``.

    `plan` is built on first use: the timeline needs only the duration of most
    transitions (`simulate` none of their curves), the bake every one, once."""

    start: Junction
    end: Junction
    durations: np.ndarray
    duration: float

    @cached_property
    def end_rotations(self) -> Array:
        return quat.align_hemisphere(np.asarray(self.end.rotations, dtype=np.float64),
                                     np.asarray(self.start.rotations, dtype=np.float64))

    @cached_property
    def plan(self) -> TransitionPlan:
        return plan_from_timing(self)


def time_transition(start: Junction, end: Junction, limb_lengths: ArrayLike, k: float = 0.5,
                    root_length: float = 1.0) -> TransitionTiming:
    """Eq. 5: ``dur_i = k l_i P_i / 2`` with ``P_i`` the closed control-polygon perimeter of
    the DOF's Bezier built with ``T = 1 s`` (rotation distance: angle between
    quaternions); the root translation uses ``l = root_length``. A body that looks for a
    transition's end time (a target styled by a ramping state) needs only this.

    The polygon's sides from ``C_S`` in one call, ``C_E``'s inner corner and the side
    from it kept with the end junction (`Junction.tail_corner`): every operation is per
    element, so the bits are those of one call per control and side
    (tests/motion/test_transition_exact.py).
    """
    q_s = np.asarray(start.rotations, dtype=np.float64)
    w_s = np.asarray(start.angular_velocity, dtype=np.float64)
    q_e = np.asarray(end.rotations, dtype=np.float64)
    # hermite_controls_rotations(q_s, w_s, q_e, w_e, 1.0): b0 = q_s, b1, b2, b3 = q_e,
    # with C_E as given, not moved into q_s's hemisphere (the sides are the same angles)
    b1 = quat.multiply(q_s, quat.exp_map(w_s * (1.0 / 3.0)))
    b2, side2 = end.tail_corner
    sides = quat.angle_between(np.stack([q_s, b1, q_e]), np.stack([b1, b2, q_s]))  # >= +0
    per_rot = ((sides[0] + sides[1]) + side2) + sides[2]  # b0b1, b1b2, b2b3, b3b0
    # dur_i = k l_i P_i / 2: the rotations' in one call, the root's in floats (the same
    # operations in the same order)
    rot = k * np.asarray(limb_lengths, dtype=np.float64) * per_rot / 2.0
    root = k * root_length * _root_perimeter(start, end) / 2.0
    durations = np.append(rot, root)
    dur_max = min(max(float(durations.max()), MIN_DURATION), MAX_DURATION)
    return TransitionTiming(start, end, durations, dur_max)


def _root_perimeter(start: Junction, end: Junction) -> float:
    """The root's closed control polygon with ``T = 1 s`` (`hermite_controls_points`), in
    Python floats: three numbers a corner, the operations of the array form in its order
    (``np.linalg.norm`` sums the squares left to right), so the same bits."""
    p0, v0, p1, v1 = (np.asarray(x, dtype=np.float64).tolist() for x in
                      (start.translation, start.velocity, end.translation, end.velocity))
    b = [p0, [p + v * (1.0 / 3.0) for p, v in zip(p0, v0)],
         [p - v * (1.0 / 3.0) for p, v in zip(p1, v1)], p1]
    total = 0.0
    for i in range(4):
        a, c = b[i], b[(i + 1) % 4]
        dx, dy, dz = c[0] - a[0], c[1] - a[1], c[2] - a[2]
        total += math.sqrt((dx * dx + dy * dy) + dz * dz)
    return total


def plan_transition(start: Junction, end: Junction, limb_lengths: ArrayLike, k: float = 0.5,
                    root_length: float = 1.0) -> TransitionPlan:
    """Plan the transition from ``start`` to ``end`` (eq. 5-7); ``limb_lengths (J,)`` metres:
    its timing (`time_transition`), then the rest (`plan_from_timing`).

    >>> s = Junction(quat.identity((1,)), np.zeros((1, 3)), np.zeros(3), np.zeros(3))
    >>> e = Junction(quat.exp_map([[0, 0, 1.0]]), np.zeros((1, 3)), np.zeros(3), np.zeros(3))
    >>> p = plan_transition(s, e, [0.8])
    >>> p.durations.round(6).tolist(), round(p.duration, 6)
    ([0.4, 0.0], 0.4)
    """
    return plan_from_timing(time_transition(start, end, limb_lengths, k, root_length))


def plan_from_timing(timing: TransitionTiming) -> TransitionPlan:
    """The fractions and the head and tail Beziers of a timed transition (eq. 6-7), in a
    few calls: both tangent controls in one, the four points on the straight
    interpolation in one slerp (per element, as in `time_transition`)."""
    return plans_from_timings([timing])[0]


def plans_from_timings(timings: Sequence[TransitionTiming]) -> list[TransitionPlan]:
    """`plan_from_timing` of several timings (of one skeleton) in the same few calls, on
    arrays stacked over the transitions: every operation is per element (or per joint's
    own 3 or 4 numbers), so each plan has the bits of planning it alone (a bake plans
    every transition of a track at once; tests/motion/test_transition_exact.py)."""
    if not timings:
        return []
    f64 = np.float64
    q_s = np.stack([np.asarray(t.start.rotations, dtype=f64) for t in timings])  # (T, J, 4)
    w_s = np.stack([np.asarray(t.start.angular_velocity, dtype=f64) for t in timings])
    w_e = np.stack([np.asarray(t.end.angular_velocity, dtype=f64) for t in timings])
    p_s = np.stack([np.asarray(t.start.translation, dtype=f64) for t in timings])  # (T, 3)
    v_s = np.stack([np.asarray(t.start.velocity, dtype=f64) for t in timings])
    p_e = np.stack([np.asarray(t.end.translation, dtype=f64) for t in timings])
    v_e = np.stack([np.asarray(t.end.velocity, dtype=f64) for t in timings])
    q_e = np.stack([t.end_rotations for t in timings])
    durations = np.stack([t.durations for t in timings])  # (T, J + 1)
    dur_max = np.array([t.duration for t in timings], dtype=f64)[:, None]  # (T, 1)
    f = np.clip(durations / dur_max, MIN_FRACTION, 1.0)
    f[:, :-1] = np.maximum(f[:, :-1], EASE_FRACTION)  # rotations only; the root keeps eq. 5

    # the tangent controls are capped at MAX_TANGENT_ANGLE: a shorter head (tail) instead
    speed = np.linalg.norm(np.stack([w_s, w_e]), axis=-1) * dur_max / 3.0  # (2, T, J)
    cap = np.where(speed > 0.0, MAX_TANGENT_ANGLE / np.where(speed > 0.0, speed, 1.0), 1.0)
    a0, a1 = np.minimum(f[:, :-1], cap[0]), np.minimum(f[:, :-1], cap[1])  # (T, J)
    f0 = np.concatenate([a0, f[:, -1:]], axis=1)
    f1 = np.concatenate([a1, f[:, -1:]], axis=1)

    # the head/tail Beziers are played over f dur_max seconds: their T
    tangents = quat.multiply(np.stack([q_s, q_e]), quat.exp_map(np.stack([
        w_s * (a0 * dur_max / 3.0)[..., None], -w_e * (a1 * dur_max / 3.0)[..., None]])))
    on_line = quat.slerp(q_s, q_e, np.stack([2.0 * a0 / 3.0, a0, 1.0 - a1,
                                             1.0 - 2.0 * a1 / 3.0]))  # (4, T, J, 4)
    head_r = np.stack([q_s, tangents[0], on_line[0], on_line[1]], axis=1)  # (T, 4, J, 4)
    tail_r = np.stack([on_line[2], on_line[3], tangents[1], q_e], axis=1)
    ft = f[:, -1:]
    seg = ft * dur_max
    d = p_e - p_s
    head_t = np.stack([p_s, p_s + v_s * (seg / 3.0), p_s + d * (2.0 * ft / 3.0),
                       p_s + d * ft], axis=1)  # (T, 4, 3)
    tail_t = np.stack([p_s + d * (1.0 - ft), p_s + d * (1.0 - 2.0 * ft / 3.0),
                       p_e - v_e * (seg / 3.0), p_e], axis=1)
    return [TransitionPlan(start=t.start, end=t.end, durations=t.durations,
                           duration=t.duration, fractions=f[i], head_fractions=f0[i],
                           tail_fractions=f1[i], end_rotations=t.end_rotations,
                           head_rotations=head_r[i], tail_rotations=tail_r[i],
                           head_translation=head_t[i], tail_translation=tail_t[i])
            for i, t in enumerate(timings)]


def plan_all(timings: Sequence[TransitionTiming]) -> list[TransitionPlan]:
    """Each timing's `plan`; those not built yet are built together
    (`plans_from_timings`, the same bits) and kept by their timing."""
    missing = list({id(t): t for t in timings if "plan" not in vars(t)}.values())
    for timing, plan in zip(missing, plans_from_timings(missing)):
        vars(timing)["plan"] = plan  # the cached_property's own slot: `timing.plan` from now on
    return [t.plan for t in timings]


def _on_parts(line: Array, parts: Sequence[tuple[NDArray[np.bool_], Array, Array]],
              owner: NDArray[np.intp]) -> list[Array]:
    """For each part ``(played (Q, J), controls (P, 4, J, 4), s (Q, J))``: ``line (Q, J,
    4)`` with the Bezier of the part's controls (query ``q``'s are ``controls[owner[q]]``)
    at ``s`` where ``played``. Every part's Beziers in one call (per element: the bits
    of one call a part)."""
    where = [np.nonzero(played) for played, _, _ in parts]
    counts = [q_idx.size for q_idx, _ in where]
    outs = [line.copy() for _ in parts]
    if sum(counts):
        c = np.concatenate([controls[owner[q_idx], :, j_idx]  # (E, 4, 4)
                            for (q_idx, j_idx), (_, controls, _) in zip(where, parts)])
        at = np.concatenate([s[q_idx, j_idx] for (q_idx, j_idx), (_, _, s) in zip(where, parts)])
        values = bezier_rotations_at(c[:, 0], c[:, 1], c[:, 2], c[:, 3], at, shortest=False)
        first = 0
        for out, (q_idx, j_idx), count in zip(outs, where, counts):
            out[q_idx, j_idx] = values[first:first + count]
            first += count
    return outs


def evaluate_transition(plan: TransitionPlan, t: ArrayLike) -> tuple[Array, Array]:
    """Poses of the transition at ``t (Q,)`` seconds since its start (clipped to
    ``[0, duration]``): ``(rotations (Q, J, 4) unit, root_translation (Q, 3))``.

    Value and velocity equal ``plan.start`` at ``t = 0`` and ``plan.end`` at
    ``t = duration`` (the rotation at the end may be ``-C_E``, the same rotation).

    >>> s = Junction(quat.identity((1,)), np.zeros((1, 3)), np.zeros(3), np.zeros(3))
    >>> e = Junction(quat.exp_map([[0, 0, 1.0]]), np.zeros((1, 3)), np.ones(3), np.zeros(3))
    >>> p = plan_transition(s, e, [0.8])
    >>> rot, root = evaluate_transition(p, [0.0, p.duration])
    >>> np.round(quat.log_map(rot)[:, 0, 2], 12).tolist(), root[1].tolist()
    ([0.0, 1.0], [1.0, 1.0, 1.0])
    """
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    return evaluate_transitions([plan], np.zeros(t.shape[0], dtype=np.intp), t)


def evaluate_transitions(plans: Sequence[TransitionPlan], owner: ArrayLike,
                         t: ArrayLike) -> tuple[Array, Array]:
    """Several transitions (of one skeleton) in one call: query ``i`` is plan
    ``owner[i]`` at ``t[i]`` seconds since its start; ``owner (Q,)`` int, ``t (Q,)`` ->
    ``(rotations (Q, J, 4), root_translation (Q, 3))``, each row exactly what
    ``evaluate_transition`` gives for its plan alone (every operation is per element;
    the plans' arrays are gathered per query).
    """
    owner = np.asarray(owner, dtype=np.intp).reshape(-1)
    t = np.asarray(t, dtype=np.float64).reshape(-1)
    # per plan (P, ...), then per query (Q, ...)
    duration = np.array([p.duration for p in plans], dtype=np.float64)[owner]
    fractions = np.stack([p.fractions for p in plans])
    f0 = np.stack([p.head_fractions[:-1] for p in plans])[owner]  # (Q, J)
    f1 = np.stack([p.tail_fractions[:-1] for p in plans])[owner]
    ft = fractions[owner, -1][:, None]  # (Q, 1): the root's fraction
    q_s = np.stack([np.asarray(p.start.rotations, dtype=np.float64) for p in plans])[owner]
    q_e = np.stack([p.end_rotations for p in plans])[owner]  # (Q, J, 4)
    head_r = np.stack([p.head_rotations for p in plans])  # (P, 4, J, 4)
    tail_r = np.stack([p.tail_rotations for p in plans])
    u = np.clip(t, 0.0, duration) / duration  # (Q,)

    # rotations, (Q, J)
    uq = u[:, None]
    line = quat.slerp(q_s, q_e, np.broadcast_to(uq, f0.shape))
    s0 = np.clip(uq / f0, 0.0, 1.0)
    s1 = np.clip((uq - (1.0 - f1)) / f1, 0.0, 1.0)
    # Signs are kept as built (every control point is in the hemisphere chain of C_S), so
    # each curve is a continuous path of 4-vectors and the blend below never flips: a
    # shortest-path slerp would pop where tr0 and tr1 are more than 90 degrees apart
    # (C_S and C_E nearly opposite).
    # Each Bezier is evaluated only where it is played (a DOF's head for u < f0, its tail
    # for u > 1 - f1; most DOFs have short ones), not over every frame and joint.
    tr0, tr1 = _on_parts(line, [(uq < f0, head_r, s0), (uq > 1.0 - f1, tail_r, s1)], owner)
    rot = quat.slerp(tr0, tr1, np.broadcast_to(uq, s0.shape), shortest=False)

    # root translation, (Q, 3)
    p_s = np.stack([np.asarray(p.start.translation, dtype=np.float64) for p in plans])[owner]
    p_e = np.stack([np.asarray(p.end.translation, dtype=np.float64) for p in plans])[owner]
    lin = p_s + uq * (p_e - p_s)
    ht = np.stack([p.head_translation for p in plans])[owner]  # (Q, 4, 3)
    tt = np.stack([p.tail_translation for p in plans])[owner]
    ftq = ft[:, 0]
    h = bezier_points_at(ht[:, 0], ht[:, 1], ht[:, 2], ht[:, 3], np.clip(u / ftq, 0.0, 1.0))
    g = bezier_points_at(tt[:, 0], tt[:, 1], tt[:, 2], tt[:, 3],
                         np.clip((u - (1.0 - ftq)) / ftq, 0.0, 1.0))
    r0 = np.where(uq < ft, h, lin)
    r1 = np.where(uq > 1.0 - ft, g, lin)
    root = (1.0 - uq) * r0 + uq * r1
    return rot, root
