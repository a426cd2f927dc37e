"""plan_transition's batched form (two tangent controls in one call, the polygon's four
sides in one, the four points on the straight interpolation in one slerp) gives exactly,
bit for bit, the plan of the form with one call per control point and side: the form
mpmlc had before issue 20, kept here as the reference."""

from __future__ import annotations

import numpy as np

from mpmlc.motion import quat
from mpmlc.motion.bezier import hermite_controls_points, hermite_controls_rotations
from mpmlc.motion.transition import (
    EASE_FRACTION,
    MAX_DURATION,
    MAX_TANGENT_ANGLE,
    MIN_DURATION,
    MIN_FRACTION,
    Junction,
    plan_transition,
    time_transition,
)


def _one_call_each(start: Junction, end: Junction, lengths: np.ndarray, k: float
                   ) -> dict[str, np.ndarray]:
    q_s, w_s = start.rotations, start.angular_velocity
    q_e = quat.align_hemisphere(end.rotations, q_s)
    w_e = end.angular_velocity
    b = hermite_controls_rotations(q_s, w_s, q_e, w_e, 1.0)
    per_rot = sum((quat.angle_between(b[i], b[(i + 1) % 4]) for i in range(4)),
                  np.zeros(q_s.shape[0]))
    c = hermite_controls_points(start.translation, start.velocity, end.translation,
                                end.velocity, 1.0)
    per_root = sum((np.linalg.norm(c[(i + 1) % 4] - c[i], axis=-1) for i in range(4)),
                   np.zeros(()))
    durations = k * np.append(lengths, 1.0) * np.append(per_rot, per_root) / 2.0
    dur = float(np.clip(np.max(durations), MIN_DURATION, MAX_DURATION))
    f = np.clip(durations / dur, MIN_FRACTION, 1.0)
    f[:-1] = np.maximum(f[:-1], EASE_FRACTION)

    def capped(w: np.ndarray) -> np.ndarray:
        speed = np.linalg.norm(w, axis=-1) * dur / 3.0
        cap = np.where(speed > 0.0, MAX_TANGENT_ANGLE / np.where(speed > 0.0, speed, 1.0), 1.0)
        return np.append(np.minimum(f[:-1], cap), f[-1])

    f0, f1 = capped(w_s), capped(w_e)
    a0, a1 = f0[:-1], f1[:-1]
    head = np.stack([q_s, quat.multiply(q_s, quat.exp_map(w_s * (a0 * dur / 3.0)[:, None])),
                     quat.slerp(q_s, q_e, 2.0 * a0 / 3.0), quat.slerp(q_s, q_e, a0)])
    tail = np.stack([quat.slerp(q_s, q_e, 1.0 - a1), quat.slerp(q_s, q_e, 1.0 - 2.0 * a1 / 3.0),
                     quat.multiply(q_e, quat.exp_map(-w_e * (a1 * dur / 3.0)[:, None])), q_e])
    return {"durations": durations, "duration": np.float64(dur), "fractions": f,
            "head_fractions": f0, "tail_fractions": f1, "end_rotations": q_e,
            "head_rotations": head, "tail_rotations": tail}


def _junction(rng: np.random.Generator, joints: int, speed: float) -> Junction:
    return Junction(quat.normalize(rng.normal(size=(joints, 4))),
                    rng.normal(scale=speed, size=(joints, 3)), rng.normal(size=3),
                    rng.normal(scale=speed, size=3))


def test_batched_plan_is_bit_identical_to_one_call_per_control() -> None:
    rng = np.random.default_rng(20)
    checked = 0
    for joints in (1, 3, 52):
        for speed in (0.0, 0.05, 1.0, 30.0):  # still, slow, fast, capped tangents
            for _ in range(6):
                start, end = _junction(rng, joints, speed), _junction(rng, joints, speed)
                lengths = rng.uniform(0.0, 0.6, joints)
                plan = plan_transition(start, end, lengths, 0.5)
                want = _one_call_each(start, end, lengths, 0.5)
                for name, value in want.items():
                    got = np.asarray(getattr(plan, name))
                    assert got.shape == value.shape and got.tobytes() == value.tobytes(), name
                timing = time_transition(start, end, lengths, 0.5)
                assert timing.duration == plan.duration
                assert timing.durations.tobytes() == plan.durations.tobytes()
                checked += 1
    assert checked == 72


def test_the_reference_tells_a_changed_plan() -> None:
    """Negative control: the comparison above fails on a plan one ulp off."""
    rng = np.random.default_rng(1)
    start, end = _junction(rng, 4, 1.0), _junction(rng, 4, 1.0)
    plan = plan_transition(start, end, np.full(4, 0.3))
    want = _one_call_each(start, end, np.full(4, 0.3), 0.5)
    nudged = np.nextafter(plan.head_rotations, 2.0)
    assert nudged.tobytes() != want["head_rotations"].tobytes()
    assert plan.head_rotations.tobytes() == want["head_rotations"].tobytes()


def test_plans_of_many_timings_have_the_bits_of_each_alone() -> None:
    """plans_from_timings (a bake plans a track's transitions at once) against the
    one-call-per-control reference for each transition, and the root's head and tail
    controls against their formulas (motion.md section 4)."""
    from mpmlc.motion.transition import plans_from_timings

    rng = np.random.default_rng(21)
    lengths = rng.uniform(0.0, 0.6, 52)
    pairs = [(_junction(rng, 52, speed), _junction(rng, 52, speed))
             for speed in (0.0, 0.05, 1.0, 30.0) for _ in range(5)]
    timings = [time_transition(s, e, lengths, 0.5) for s, e in pairs]
    plans = plans_from_timings(timings)
    assert len(plans) == len(pairs)
    for (start, end), plan in zip(pairs, plans):
        want = _one_call_each(start, end, lengths, 0.5)
        for name, value in want.items():
            got = np.asarray(getattr(plan, name))
            assert got.shape == value.shape and got.tobytes() == value.tobytes(), name
        ft, dur = plan.fractions[-1], plan.duration
        p_s, p_e = start.translation, end.translation
        d = p_e - p_s
        head = np.stack([p_s, p_s + start.velocity * (ft * dur / 3.0),
                         p_s + d * (2.0 * ft / 3.0), p_s + d * ft])
        tail = np.stack([p_s + d * (1.0 - ft), p_s + d * (1.0 - 2.0 * ft / 3.0),
                         p_e - end.velocity * (ft * dur / 3.0), p_e])
        assert plan.head_translation.tobytes() == head.tobytes()
        assert plan.tail_translation.tobytes() == tail.tobytes()
    assert plans_from_timings([]) == []


def test_plan_all_keeps_each_plan_with_its_timing() -> None:
    from mpmlc.motion.transition import plan_all, plan_from_timing

    rng = np.random.default_rng(22)
    lengths = rng.uniform(0.0, 0.6, 5)
    timings = [time_transition(_junction(rng, 5, 1.0), _junction(rng, 5, 1.0), lengths)
               for _ in range(4)]
    first = timings[0].plan  # built on its own, before
    plans = plan_all([*timings, timings[1]])
    assert plans[0] is first and plans[1] is plans[4] is timings[1].plan
    assert all(p is t.plan for p, t in zip(plans, timings))
    alone = plan_from_timing(timings[2])
    assert plans[2].head_rotations.tobytes() == alone.head_rotations.tobytes()
    assert plans[2].tail_translation.tobytes() == alone.tail_translation.tobytes()
