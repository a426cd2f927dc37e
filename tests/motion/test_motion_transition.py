"""Transitions are C1 at both junctions; interruptions honour vital and hold phases.

The key test composes A (until the real transition start, with vital runs played and
holds jumped over), the transition, then B from its phase 1, and measures across every
junction with finite differences: pose jump 0, velocity jump below 1e-3 rad/s.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mpmlc.motion import quat, timewarp
from mpmlc.motion.blend import SampleTrack, evaluate_blend
from mpmlc.motion.phases import InterruptionPlan, plan_interruption
from mpmlc.motion.timewarp import blended_from_normalised, normalised_from_blended
from mpmlc.motion.transition import (
    Junction,
    evaluate_transition,
    junction_from_poses,
    plan_transition,
)

DELTA = 1e-5  # finite-difference step across junctions



# The reference clock of an interrupted gesture (constant profile): what body.py does with
# its own integration, written plainly for the composition below.
H = 1.0 / 240.0  # h of the central differences (motion.md section 4)


def interruption_delay(plan: InterruptionPlan, blended: np.ndarray) -> float:
    """Wall-clock seconds from the request to the transition start, constant profile.

    ``blended (P,)``: the gesture's blended phase boundaries (weights held constant
    during the delay). Blended time from ``request_tn`` to ``start_tn`` minus the time
    of the jumps. With a changing profile integrate with
    ``timewarp.advance_normalised_time`` and apply ``plan.jumps`` instead.

    >>> p = InterruptionPlan(0.25, 0.75, (1,), ((0.5, 0.75),), True)
    >>> interruption_delay(p, [0.0, 1.0, 2.0, 3.0, 4.0])
    1.0
    """
    b = np.asarray(blended, dtype=np.float64).reshape(1, -1)

    def tb(x: float) -> float:
        return float(blended_from_normalised(np.array([x]), b)[0])

    total = tb(plan.start_tn) - tb(plan.request_tn)
    for a, c in plan.jumps:
        total -= tb(c) - tb(a)
    return max(total, 0.0)


def phase_end_times(tn0: float, blended: np.ndarray) -> np.ndarray:
    """Seconds from ``tn0`` until the end of every phase, constant profile ``(P,)``.

    Returns ``(n,)``: entry ``m`` is the wall-clock time (from now) at which phase ``m``
    ends, negative for phases already over. The essential part ends at entry ``n - 2``.

    >>> phase_end_times(0.25, [0.0, 1.0, 3.0]).tolist()
    [0.5, 2.5]
    """
    b = np.asarray(blended, dtype=np.float64).reshape(-1)
    now = float(blended_from_normalised(np.array([tn0]), b[None])[0])
    return b[1:] - now


def interrupted_clock(elapsed: np.ndarray, plan: InterruptionPlan,
                      blended: np.ndarray) -> np.ndarray:
    """Normalised time of the interrupted gesture ``elapsed (Q,)`` seconds after the request.

    Constant profile ``blended (P,)``; the gesture plays on from ``plan.request_tn``,
    jumping over ``plan.jumps`` (reaching a jump's start it is at its end at once), and
    stops at ``plan.start_tn`` (the transition takes over from there): ``(Q,) -> (Q,)``.

    >>> p = InterruptionPlan(0.25, 0.75, (1,), ((0.5, 0.75),), True)
    >>> interrupted_clock([0.0, 0.5, 0.99, 1.0, 3.0], p, [0.0, 1.0, 2.0, 3.0, 4.0]).tolist()
    [0.25, 0.375, 0.4975, 0.75, 0.75]
    """
    b = np.asarray(blended, dtype=np.float64).reshape(1, -1)

    def tb(x: float) -> float:
        return float(blended_from_normalised(np.array([x]), b)[0])

    t = tb(plan.request_tn) + np.asarray(elapsed, dtype=np.float64)
    for a, c in plan.jumps:
        ta, tc = tb(a), tb(c)
        t = np.where(t >= ta, t + (tc - ta), t)
    t = np.minimum(t, tb(plan.start_tn))
    out = normalised_from_blended(t, np.broadcast_to(b, (t.shape[0], b.shape[1])))
    # the transition starts exactly at start_tn (no round trip through blended time)
    return np.where(t >= tb(plan.start_tn), plan.start_tn, out)


def _omega(q0: np.ndarray, q1: np.ndarray, q2: np.ndarray, side: str) -> np.ndarray:
    """Second-order one-sided angular velocity at q0 (side 'right': q1, q2 after it)."""
    r1 = quat.log_map(quat.multiply(quat.inverse(q0), q1))
    r2 = quat.log_map(quat.multiply(quat.inverse(q0), q2))
    w = (4.0 * r1 - r2) / (2.0 * DELTA)
    return w if side == "right" else -w


def _vel(p0: np.ndarray, p1: np.ndarray, p2: np.ndarray, side: str) -> np.ndarray:
    v = (-3.0 * p0 + 4.0 * p1 - p2) / (2.0 * DELTA)
    return v if side == "right" else -v


def _random_junction(rng: np.random.Generator, j: int, scale: float) -> Junction:
    return Junction(quat.normalize(rng.normal(size=(j, 4))), rng.normal(size=(j, 3)) * scale,
                    rng.normal(size=3), rng.normal(size=3) * scale)


@settings(max_examples=40)
@given(st.integers(0, 100_000), st.floats(0.0, 4.0))
def test_transition_is_c1_at_both_ends(seed: int, scale: float) -> None:
    rng = np.random.default_rng(seed)
    j = 6
    s, e = _random_junction(rng, j, scale), _random_junction(rng, j, scale)
    lengths = rng.uniform(0.0, 0.7, size=j)
    plan = plan_transition(s, e, lengths)
    assert 0.1 <= plan.duration <= 2.0
    assert plan.durations.shape == (j + 1,)
    assert np.isclose(plan.duration, np.clip(plan.durations.max(), 0.1, 2.0))
    d, dur = DELTA * 1e-2, plan.duration
    rot, root = evaluate_transition(plan, [0.0, d, 2 * d, dur - 2 * d, dur - d, dur])
    assert np.allclose(np.linalg.norm(rot, axis=-1), 1.0, atol=1e-12)
    assert np.all(quat.angle_between(rot[0], s.rotations) < 1e-12)
    assert np.all(quat.angle_between(rot[-1], e.rotations) < 1e-12)
    assert np.allclose(root[0], s.translation, atol=1e-12)
    assert np.allclose(root[-1], e.translation, atol=1e-12)

    def om(a: np.ndarray, b: np.ndarray, c: np.ndarray, side: str) -> np.ndarray:
        r1 = quat.log_map(quat.multiply(quat.inverse(a), b))
        r2 = quat.log_map(quat.multiply(quat.inverse(a), c))
        w = (4.0 * r1 - r2) / (2.0 * d)
        return w if side == "right" else -w

    assert np.abs(om(rot[0], rot[1], rot[2], "right") - s.angular_velocity).max() < 1e-4
    assert np.abs(om(rot[5], rot[4], rot[3], "left") - e.angular_velocity).max() < 1e-4
    v0 = (-3.0 * root[0] + 4.0 * root[1] - root[2]) / (2.0 * d)
    v1 = (3.0 * root[5] - 4.0 * root[4] + root[3]) / (2.0 * d)
    assert np.abs(v0 - s.velocity).max() < 1e-6
    assert np.abs(v1 - e.velocity).max() < 1e-6
    # and inside: unit, continuous (no pops where the head/tail Beziers meet L)
    t = np.linspace(0.0, dur, 4001)
    rot, root = evaluate_transition(plan, t)
    assert np.allclose(np.linalg.norm(rot, axis=-1), 1.0, atol=1e-12)
    step = quat.angle_between(rot[1:], rot[:-1]).max()
    assert step < 20 * dur / 4000 * (1 + scale + np.pi)


def test_duration_eq5_examples() -> None:
    still = Junction(quat.identity((2,)), np.zeros((2, 3)), np.zeros(3), np.zeros(3))
    plan = plan_transition(still, still, [0.5, 0.5])
    assert plan.duration == 0.1 and np.all(plan.durations == 0)
    far = Junction(quat.exp_map([[0, 0, 2.0], [0, 0, 0.5]]), np.zeros((2, 3)), np.zeros(3),
                   np.zeros(3))
    plan = plan_transition(still, far, [0.5, 0.5], k=0.5)
    # P = 2 * angle (b1 = b0, b2 = b3), dur = k l P / 2 = k l angle
    assert np.allclose(plan.durations, [0.5, 0.125, 0.0])
    assert plan.duration == 0.5
    # eq. 5 gives 0.25 to the second joint; rotations ease over at least half (the
    # documented deviation, EASE_FRACTION); the root keeps its floor
    assert np.allclose(plan.durations / plan.duration, [1.0, 0.25, 0.0])
    assert np.allclose(plan.fractions, [1.0, 0.5, 0.05])


def test_a_light_joint_eases_instead_of_snapping_onto_the_straight_line() -> None:
    """A finger (limb 2 cm) that moves 35 degrees in a transition whose duration an arm
    (limb 50 cm, 1 rad) sets: eq. 5 gives it f = 0.014 (floored to 0.05), so it would
    reach the constant-speed straight interpolation within 0.05 dur_max; eased, its
    acceleration stays near what a smooth start and stop over dur_max need."""
    still = Junction(quat.identity((2,)), np.zeros((2, 3)), np.zeros(3), np.zeros(3))
    end = Junction(quat.exp_map([[0, 0, 1.0], [0, 0, np.radians(35.0)]]), np.zeros((2, 3)),
                   np.zeros(3), np.zeros(3))
    plan = plan_transition(still, end, [0.5, 0.02], k=0.5)
    dur = plan.duration
    t = np.linspace(0.0, dur, 2001)
    rot, _ = evaluate_transition(plan, t)
    angle = np.unwrap(2.0 * np.arctan2(rot[:, 1, 2], rot[:, 1, 3]))
    accel = np.abs(np.gradient(np.gradient(angle, t), t))[5:-5].max()
    # a smoothstep over dur_max peaks at 6 angle / dur^2; eased over half of it: 9.9;
    # the paper's fraction floor (0.05): 75
    assert accel < 12.0 * np.radians(35.0) / dur ** 2


def test_junction_schemes_agree_on_smooth_motion() -> None:
    h = H
    w = np.array([0.3, -1.0, 0.7])
    q = lambda t: quat.exp_map(np.outer(np.sin(t), w))[:, None]  # noqa: E731
    p = lambda t: np.outer(np.cos(t), [1.0, 2.0, 3.0])  # noqa: E731
    t0 = 0.4
    for scheme, ts in (("central", [t0 - h, t0, t0 + h]), ("backward", [t0 - 2 * h, t0 - h, t0]),
                       ("forward", [t0, t0 + h, t0 + 2 * h])):
        jn = junction_from_poses(q(np.array(ts)), p(np.array(ts))[:, :], h, scheme=scheme)
        assert np.allclose(jn.angular_velocity[0], np.cos(t0) * w, atol=1e-4)
        assert np.allclose(jn.velocity, -np.sin(t0) * np.array([1.0, 2.0, 3.0]), atol=1e-4)
        assert np.allclose(jn.rotations, q(np.array([t0]))[0])
    with pytest.raises(ValueError):
        junction_from_poses(q(np.zeros(3)), p(np.zeros(3)), h, scheme="sideways")


def test_plan_interruption_rules() -> None:
    vital = [False, False, True, True, True, False, False]
    hold = [False, False, False, True, False, False, True]
    n = 7
    assert plan_interruption(0.05, vital, hold).start_tn == 0.05  # before phase 1
    assert plan_interruption(1.5 / n, vital, hold).start_tn == 1.5 / n  # not vital
    assert plan_interruption(6.5 / n, vital, hold).start_tn == 6.5 / n  # last phase
    p = plan_interruption(2.5 / n, vital, hold)
    assert (p.start_tn, p.skipped, p.jumps, p.delayed) == (5 / n, (3,), ((3 / n, 4 / n),), True)
    p = plan_interruption(3.25 / n, vital, hold)  # in a vital hold: jump at once
    assert (p.start_tn, p.skipped, p.jumps) == (5 / n, (3,), ((3.25 / n, 4 / n),))
    p = plan_interruption(4.5 / n, vital, hold)
    assert (p.start_tn, p.skipped, p.jumps) == (5 / n, (), ())
    # a vital hold at the end of the run: the jump lands on the transition start
    p = plan_interruption(2.5 / n, [0, 0, 1, 1, 0, 0, 0], [0, 0, 0, 1, 0, 0, 0])
    assert (p.start_tn, p.jumps) == (4 / n, ((3 / n, 4 / n),))
    # adjacent holds merge into one jump, the run never enters the last phase
    p = plan_interruption(1.5 / n, [0, 1, 1, 1, 1, 1, 1], [0, 0, 1, 1, 0, 0, 0])
    assert (p.start_tn, p.skipped, p.jumps) == (6 / n, (2, 3), ((2 / n, 4 / n),))
    prof = np.array([0.0, 0.4, 0.8, 1.2, 1.6, 2.0, 2.4, 2.8])
    p = plan_interruption(2.5 / n, vital, hold)
    assert np.isclose(interruption_delay(p, prof), 0.2 + 0.4)
    assert np.allclose(phase_end_times(2.5 / n, prof)[[2, 4]], [0.2, 1.0])


# ---------------------------------------------------------------------------------------
# The key test: interrupt A at 50 random times, compose A -> transition -> B, check C1.

FPS = 5000.0


def _footage(bounds: np.ndarray, alpha: float, amp: float, seed: int, hold: int | None,
             j: int) -> SampleTrack:
    """A smooth synthetic footage over alpha * bounds; constant with zero velocity on the
    hold phase (so that a hold begins and ends in the same pose and velocity)."""
    rng = np.random.default_rng(seed)
    end = bounds[-1] * alpha
    times = np.union1d(np.arange(0.0, end, 1.0 / FPS), bounds * alpha)
    t = times / alpha  # reference time
    if hold is not None:
        h0, h1 = bounds[hold], bounds[hold + 1]
        t = np.where(t < h0, t, np.where(t <= h1, h0, t - (h1 - h0)))
        period = h0
    else:
        period = bounds[-1] / 2
    # terms with zero derivative at multiples of `period` (the hold's ends)
    def theta(c: float, d: float) -> np.ndarray:
        x = np.pi * t / period
        return amp * (c * (1.0 - np.cos(x)) + d * np.sin(x) ** 2)

    base = quat.normalize(np.random.default_rng(seed // 2).normal(size=(j, 4)))
    axes = quat.normalize(np.random.default_rng(seed // 2 + 1).normal(size=(2, j, 4)))[..., :3]
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    cs = rng.uniform(-0.25, 0.25, size=(4, j))
    th1 = np.stack([theta(cs[0, i], cs[1, i]) for i in range(j)], axis=1)
    th2 = np.stack([theta(cs[2, i], cs[3, i]) for i in range(j)], axis=1)
    rot = quat.multiply(quat.multiply(base, quat.exp_map(th1[..., None] * axes[0])),
                        quat.exp_map(th2[..., None] * axes[1]))
    root = theta(0.1, -0.05)[:, None] * np.array([0.3, 0.1, 1.0])
    return SampleTrack(times, rot, root)


class _Gesture:
    """A motion with constant weights: its blended profile and pose at normalised times."""

    def __init__(self, tracks: list[SampleTrack], bounds: np.ndarray, weights: np.ndarray):
        self.tracks = tracks
        self.bounds = bounds
        self.weights = weights
        self.blended = timewarp.blended_boundaries(weights[None], bounds)[0]

    def pose(self, tn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        tn = np.asarray(tn, dtype=np.float64).reshape(-1)
        w = np.broadcast_to(self.weights, (tn.shape[0], self.weights.shape[0]))
        return evaluate_blend(self.tracks, self.bounds, w, tn)

    def tn_at(self, tb: np.ndarray) -> np.ndarray:
        tb = np.asarray(tb, dtype=np.float64).reshape(-1)
        shape = (tb.shape[0], self.blended.shape[0])
        return timewarp.normalised_from_blended(tb, np.broadcast_to(self.blended, shape))

    def tb_at(self, tn: float) -> float:
        return float(timewarp.blended_from_normalised(np.array([tn]), self.blended[None])[0])


@pytest.fixture(scope="module")
def gestures() -> tuple[_Gesture, _Gesture, np.ndarray, np.ndarray, np.ndarray]:
    j = 5
    ref_a = np.array([0.0, 0.4, 0.8, 1.2, 1.6, 2.0, 2.4, 2.8])
    alphas = (1.0, 1.25)
    a = _Gesture([_footage(ref_a, al, amp, 10, 3, j) for al, amp in zip(alphas, (1.0, 0.7))],
                 np.stack([ref_a * al for al in alphas]), np.array([0.6, 0.4]))
    ref_b = np.array([0.0, 0.3, 0.9, 1.4, 1.8, 2.2])
    b = _Gesture([_footage(ref_b, al, amp, 20, None, j) for al, amp in zip((1.0, 1.1), (1.0, 1.3))],
                 np.stack([ref_b * al for al in (1.0, 1.1)]), np.array([0.5, 0.5]))
    vital = np.array([False, False, True, True, True, False, False])
    hold = np.array([False, False, False, True, False, False, False])
    lengths = np.array([0.5, 0.35, 0.3, 0.2, 0.1])
    return a, b, vital, hold, lengths


def _request_times(a: _Gesture) -> np.ndarray:
    rng = np.random.default_rng(1234)
    bl = a.blended
    inside = [rng.uniform(bl[m], bl[m + 1]) for m in (2, 3, 4, 2, 3, 4, 3)]
    rest = rng.uniform(bl[0], bl[-1], size=50 - len(inside))
    return np.sort(np.concatenate([inside, rest]))


def test_interruptions_are_c1(gestures: tuple[_Gesture, _Gesture, np.ndarray, np.ndarray,
                                              np.ndarray]) -> None:
    a, b, vital, hold, lengths = gestures
    n = vital.shape[0]
    h = H
    tb_b1 = b.tb_at(1.0 / (b.blended.shape[0] - 1))  # the start of B's phase 1
    seen_phases: set[int] = set()
    worst_pos, worst_vel = 0.0, 0.0
    for t_req in _request_times(a):
        tn_req = float(a.tn_at(np.array([t_req]))[0])
        m = int(timewarp.phase_of(np.array([tn_req]), n)[0])
        seen_phases.add(m)
        plan = plan_interruption(tn_req, vital, hold)
        if m in (2, 3, 4):
            assert plan.delayed and plan.start_tn == 5 / n  # waits for the vital run
            assert plan.skipped == ((3,) if m <= 3 else ())
        else:
            assert not plan.delayed and plan.start_tn == tn_req
        t_start = t_req + interruption_delay(plan, a.blended)

        def a_tn(t: np.ndarray, left: bool) -> np.ndarray:
            t = np.asarray(t, dtype=np.float64)
            el = t - t_req
            tb = a.tb_at(tn_req) + el
            for ja, jb in plan.jumps:
                ta, tc = a.tb_at(ja), a.tb_at(jb)
                tb = np.where(tb > ta if left else tb >= ta, tb + (tc - ta), tb)
            tn = a.tn_at(np.minimum(tb, a.tb_at(plan.start_tn)))
            tn = np.where(tb >= a.tb_at(plan.start_tn), plan.start_tn, tn)
            return np.where(el < 0, a.tn_at(t), tn)

        # the timeline's clock helper agrees with this one
        el = np.linspace(0, t_start - t_req + 0.3, 37)
        assert np.allclose(interrupted_clock(el, plan, a.blended),
                           a_tn(t_req + el, left=False), atol=1e-12)

        # junctions: C_S from A's played past when delayed (its velocity may change at a
        # phase boundary), central otherwise; C_E forward from B's phase 1
        # (A as it would have gone on, for t + h)
        if plan.delayed:
            ra, pa = a.pose(a_tn(t_start + np.array([-2 * h, -h, 0.0]), left=True))
            scheme = "backward"
        else:
            ra, pa = a.pose(a.tn_at(t_start + np.array([-h, 0.0, h])))
            scheme = "central"
        js = junction_from_poses(ra, pa, h, scheme=scheme)
        rb, pb = b.pose(b.tn_at(tb_b1 + np.array([0.0, h, 2 * h])))
        je = junction_from_poses(rb, pb, h, scheme="forward")
        tr = plan_transition(js, je, lengths)
        t_end = t_start + tr.duration

        def composed(t: np.ndarray, left: bool) -> tuple[np.ndarray, np.ndarray]:
            t = np.asarray(t, dtype=np.float64)
            in_a = (t < t_start) | ((t == t_start) & left)
            in_b = (t > t_end) | ((t == t_end) & (not left))
            rot = np.empty((t.shape[0], lengths.shape[0], 4))
            root = np.empty((t.shape[0], 3))
            for mask, fn in (
                (in_a, lambda x: a.pose(a_tn(x, left))),
                (in_b, lambda x: b.pose(b.tn_at(tb_b1 + (x - t_end)))),
                (~in_a & ~in_b, lambda x: evaluate_transition(tr, x - t_start)),
            ):
                if np.any(mask):
                    rot[mask], root[mask] = fn(t[mask])
            return rot, root

        junctions = [t_start, t_end]
        shift = 0.0
        for ja, jb in plan.jumps:  # wall times at which A's clock jumps
            junctions.append(t_req + max(a.tb_at(ja) - a.tb_at(tn_req), 0.0) - shift)
            shift += a.tb_at(jb) - a.tb_at(ja)
        for tj in junctions:
            lr, lp = composed(tj - np.array([0.0, DELTA, 2 * DELTA]), left=True)
            rr, rp = composed(tj + np.array([0.0, DELTA, 2 * DELTA]), left=False)
            pos = max(float(quat.angle_between(lr[0], rr[0]).max()),
                      float(np.abs(lp[0] - rp[0]).max()))
            vel = max(
                float(np.abs(_omega(lr[0], lr[1], lr[2], "left")
                             - _omega(rr[0], rr[1], rr[2], "right")).max()),
                float(np.abs(_vel(lp[0], lp[1], lp[2], "left")
                             - _vel(rp[0], rp[1], rp[2], "right")).max()))
            worst_pos, worst_vel = max(worst_pos, pos), max(worst_vel, vel)
            assert pos < 1e-9, (t_req, tj, pos)
            assert vel < 1e-3, (t_req, tj, vel, pos,
                                _omega(lr[0], lr[1], lr[2], "left")
                                - _omega(rr[0], rr[1], rr[2], "right"),
                                _vel(lp[0], lp[1], lp[2], "left")
                                - _vel(rp[0], rp[1], rp[2], "right"))
        # unit quaternions throughout, and the motion is not trivially still
        rot, _ = composed(np.linspace(0.0, t_end + 0.5, 1500), left=False)
        assert np.allclose(np.linalg.norm(rot, axis=-1), 1.0, atol=1e-12)
        assert np.abs(js.angular_velocity).max() + np.abs(je.angular_velocity).max() > 0.05
    assert {2, 3, 4} <= seen_phases and len(seen_phases) >= 6
    assert worst_pos < 1e-9 and worst_vel < 1e-3


def test_nearly_opposite_junctions_do_not_pop() -> None:
    # C_S and C_E 171 degrees apart on one joint: tr0 and tr1 end up more than 90 degrees
    # apart in the middle, where a shortest-path blend would flip
    s = Junction(quat.identity((1,)), np.array([[0.0, 1.0, 0.0]]), np.zeros(3), np.zeros(3))
    e = Junction(quat.exp_map([[0.0, 0.0, 2.99]]), np.array([[1.0, 0.0, 0.0]]), np.zeros(3),
                 np.zeros(3))
    for lengths in ([0.7], [0.3], [0.05]):
        plan = plan_transition(s, e, lengths)
        rot, _ = evaluate_transition(plan, np.linspace(0.0, plan.duration, 4001))
        assert quat.angle_between(rot[1:], rot[:-1]).max() < 0.01
        assert np.all(np.sum(rot[1:] * rot[:-1], axis=-1) > 0.99)  # no sign flips either
