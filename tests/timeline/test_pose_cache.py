"""The body's caches (timeline/poses.py) give exactly the bits of a fresh computation.

`StateCurve.holds` says when a curve gives one value over a window; the clock's profile
of a gesture whose bound states hold is one set of phase lengths until the next ramp."""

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


def test_held_profile_is_the_profile_while_the_states_hold() -> None:
    """GestureProfile.held: where both bound states hold, the phase lengths of the grid
    profile at every step up to `until` (the next ramp's start), computed once per row;
    inside a ramp, None and the ramp's end."""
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
    profile = PoseCache().profile(beat, spec, curves)
    expected_until = {0.0: 2.0, 1.9: 2.0, 3.1: 4.5, 6.2: 9.0, 9.0: np.inf, 12.0: np.inf}
    for start, until in expected_until.items():
        lengths, got_until = profile.held(start)
        assert lengths is not None and got_until == until, start
        grid = start + np.arange(0, 256, dtype=np.float64) * GRID_STEP
        grid = grid[grid < until]
        fresh = np.diff(beat.blended_boundaries(spec.values(grid, curves)), axis=1)
        assert fresh.tobytes() == np.broadcast_to(lengths, fresh.shape).tobytes(), start
    assert profile.held(0.0)[0] is profile.held(1.0)[0]  # one computation per row
    assert profile.held(2.5) == (None, 3.0) and profile.held(5.0) == (None, 6.0)
    assert profile.held(4.5) == (None, 6.0)  # a ramp that starts now is under way
