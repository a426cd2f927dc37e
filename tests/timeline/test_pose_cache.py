"""The body's caches (timeline/poses.py) give exactly the bits of a fresh computation.

`StateCurve.holds` says when a curve gives one value over a window; the clock's profile
of a gesture whose bound states hold over a chunk is then taken from the first chunk
computed with the same adverb values."""

from __future__ import annotations

import numpy as np

from mpmlc.timeline.clock import GRID_STEP
from mpmlc.timeline.poses import PoseCache
from mpmlc.timeline.state import AdverbSpec
from mpmlc.timeline.types import StateCurve
from tests.timeline.synth import synthetic_library


def _curve(rng: np.random.Generator, name: str) -> StateCurve:
    starts = np.sort(np.round(rng.uniform(0.0, 10.0, rng.integers(0, 7)), 1))
    ramps = tuple((float(a), float(a + rng.choice([0.0, 0.5, 3.0])), float(rng.uniform()),
                   float(rng.uniform())) for a in starts)
    return StateCurve(name, float(rng.uniform()), ramps)


def test_holds_means_one_value_bit_for_bit() -> None:
    rng = np.random.default_rng(5)
    held = changing = 0
    for _ in range(300):
        curve = _curve(rng, "x")
        first = float(rng.uniform(-1.0, 11.0))
        last = first + float(rng.choice([0.0, 0.01, 0.4, 1.07, 4.0]))
        times = np.concatenate([np.linspace(first, last, 40),
                                [r[k] for r in curve.ramps for k in (0, 1)
                                 if first <= r[k] <= last]])
        values = curve.values(times)
        if curve.holds(first, last):
            held += 1
            assert values.tobytes() == np.full(times.shape, values[0]).tobytes()
        elif np.ptp(values) > 0.0:
            changing += 1
    assert held > 100 and changing > 50  # both cases were met


def test_holds_at_the_edges_of_a_ramp() -> None:
    c = StateCurve("x", 0.25, ((1.0, 3.0, 0.25, 1.0), (5.0, 5.0, 1.0, 0.5)))
    assert c.holds(0.0, np.nextafter(1.0, 0.0)) and not c.holds(0.0, 1.0)
    assert not c.holds(np.nextafter(3.0, 0.0), 4.0) and c.holds(3.0, 4.9)
    assert not c.holds(4.0, 5.0) and c.holds(5.0, 50.0)
    unordered = StateCurve("x", 0.0, ((5.0, 6.0, 0.0, 1.0), (1.0, 2.0, 0.0, 0.5)))
    assert not unordered.holds(7.0, 8.0)  # not looked at: computed as before


def test_profile_cache_gives_the_fresh_bits() -> None:
    lib = synthetic_library()
    beat = lib.motions["beat"]
    d = len(beat.decl.adverbs)
    spec = AdverbSpec(np.full(d, np.nan), ((0, "volume_state", (8.0, 1.0)),
                                           (1, "tempo_state", (1.0, 0.0))),
                      np.asarray(beat.lo, float).reshape(d), np.asarray(beat.hi, float).reshape(d),
                      np.asarray(beat.default, float).reshape(d))
    curves = {"volume_state": StateCurve("volume_state", 0.5, ((2.0, 3.0, 0.5, 0.9),
                                                               (9.0, 9.0, 0.9, 0.1))),
              "tempo_state": StateCurve("tempo_state", 0.3, ((4.5, 6.0, 0.3, 0.8),))}
    cache = PoseCache()
    profile = cache.profile(beat, spec, curves)
    results = {}
    for anchor in (0.0, 0.013, 1.9, 3.1, 4.0, 6.2, 7.0, 8.5, 9.0, 12.0, 12.3):
        grid = anchor + np.arange(256, dtype=np.float64) * GRID_STEP
        got = profile(grid)
        fresh = beat.blended_boundaries(spec.values(grid, curves))
        assert got.tobytes() == fresh.tobytes(), anchor
        results[anchor] = got
    # chunks in the same hold share one computation; chunks in a ramp are computed anew
    assert results[0.0] is results[0.013]
    assert results[6.2] is results[7.0]
    assert results[9.0] is results[12.0] is results[12.3]
    assert results[1.9] is not results[0.0] and results[4.0] is not results[3.1]
