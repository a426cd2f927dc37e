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


def _random_curve(rng: np.random.Generator, ordered: bool = True) -> StateCurve:
    starts = np.round(rng.uniform(0.0, 10.0, rng.integers(0, 9)), 1)
    if ordered:
        starts = np.sort(starts)
    scale = rng.choice([1.0, 1e300])
    ramps = tuple((float(a), float(a + rng.choice([0.0, 0.5, 3.0])),
                   float(rng.uniform(-scale, scale)), float(rng.uniform(-scale, scale)))
                  for a in starts)
    return StateCurve("x", float(rng.uniform(-1.0, 1.0)), ramps)


def test_value_at_gives_the_bits_of_values() -> None:
    """value_at (Python floats, also `values` at one time) against the numpy loop over
    every ramp, ramps in and out of order, huge values whose differences overflow."""
    rng = np.random.default_rng(12)
    for k in range(300):
        curve = _random_curve(rng, ordered=k % 4 != 0)
        starts = [r[0] for r in curve.ramps]
        for t in np.concatenate([rng.uniform(-1.0, 14.0, 20), starts,
                                 np.array(starts) + 0.25]).tolist():
            one = np.array([t])
            assert np.float64(curve.value_at(t)).tobytes() == _loop(curve, one).tobytes()


def test_adverb_values_at_one_time_give_the_bits_of_many() -> None:
    """AdverbSpec.values at one time (the scalar path) against the same time asked among
    others (the vectorised path): bindings of degree 0 to 3, clamped, overflowing."""
    from mpmlc.timeline.state import AdverbSpec, mapped, mapped_at

    rng = np.random.default_rng(13)
    for _ in range(200):
        curves = {"a": _random_curve(rng), "b": _random_curve(rng)}
        mappings = [tuple(float(c) for c in rng.normal(size=rng.integers(1, 5)) *
                          rng.choice([1.0, 1e200])) for _ in range(2)]
        spec = AdverbSpec(literal=np.array([np.nan, 0.25, np.nan]),
                          bound=((0, "a", mappings[0]), (2, "b", mappings[1])),
                          lo=np.array([-2.0, 0.0, -1e300]), hi=np.array([2.0, 1.0, 1e300]),
                          default=np.array([0.0, 0.5, 0.1]))
        times = rng.uniform(-1.0, 14.0, 8)
        many = spec.values(np.concatenate([times, [0.0]]), curves)
        for i, t in enumerate(times.tolist()):
            assert spec.values(np.array([t]), curves).tobytes() == many[i:i + 1].tobytes()
        for x in [*rng.normal(size=5).tolist(), 1e308, -1e308, 0.0]:
            for m in mappings:
                assert (np.float64(mapped_at(m, x, -3.0, 3.0)).tobytes()
                        == mapped(m, np.array([x]), -3.0, 3.0).tobytes())


def test_the_bit_comparison_tells_a_changed_value() -> None:
    """Negative control: one ulp apart is caught by the comparison used above."""
    curve = StateCurve("x", 0.0, ((1.0, 3.0, 0.0, 1.0),))
    bumped = np.nextafter(curve.value_at(2.0), 2.0)
    assert np.float64(bumped).tobytes() != _loop(curve, np.array([2.0])).tobytes()
