"""StateCurve.values with many ramps equals the plain loop over every ramp, bit for bit."""

from __future__ import annotations

import numpy as np

from mpmlc.timeline.types import StateCurve


def _loop(curve: StateCurve, times: np.ndarray) -> np.ndarray:
    out = np.full(times.shape, curve.default)
    for t0, t1, v0, v1 in curve.ramps:
        if t1 > t0:
            u = np.clip((times - t0) / (t1 - t0), 0.0, 1.0)
            ramp = v0 + (v1 - v0) * (u * u * (3.0 - 2.0 * u))
        else:
            ramp = np.full(times.shape, v1)
        out = np.where(times >= t0, ramp, out)
    return out


def test_many_ramps_match_the_loop_exactly() -> None:
    rng = np.random.default_rng(7)
    for _ in range(200):
        starts = np.sort(np.round(rng.uniform(0.0, 10.0, rng.integers(0, 9)), 1))
        ramps = tuple((float(a), float(a + rng.choice([0.0, 0.5, 3.0])), float(rng.uniform()),
                       float(rng.uniform())) for a in starts)
        curve = StateCurve("x", 0.3, ramps)
        times = np.concatenate([rng.uniform(-1.0, 12.0, 60), starts, starts + 0.5])
        assert np.array_equal(curve.values(times), _loop(curve, times))


def test_ramps_out_of_order_still_use_the_loop() -> None:
    curve = StateCurve("x", 0.0, ((5.0, 6.0, 0.0, 1.0), (1.0, 2.0, 0.0, 0.5)))
    times = np.linspace(0.0, 8.0, 33)
    assert np.array_equal(curve.values(times), _loop(curve, times))


def test_one_time_matches_the_loop_exactly() -> None:
    """The one-time path (the timeline asks at every junction) gives the loop's bits."""
    rng = np.random.default_rng(11)
    for _ in range(100):
        starts = np.sort(np.round(rng.uniform(0.0, 10.0, rng.integers(2, 9)), 1))
        ramps = tuple((float(a), float(a + rng.choice([0.0, 0.5, 3.0])), float(rng.uniform()),
                       float(rng.uniform())) for a in starts)
        curve = StateCurve("x", 0.3, ramps)
        for t in np.concatenate([rng.uniform(-1.0, 12.0, 20), starts, starts + 0.5]):
            one = np.array([t])
            assert curve.values(one).tobytes() == _loop(curve, one).tobytes()
            assert curve.values(np.float64(t)).tobytes() == _loop(curve, one)[0].tobytes()
