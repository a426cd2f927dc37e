"""The gesture clock in closed form where its profile holds (timeline/clock.py) against
the grid integration that it replaces there: the same crossings and the same `t_n` to
1e-12 (the grid adds each step's increment, about 1e-16 of rounding a step), far fewer
knots, and the grid's rule kept at a ramp: a step that began before the ramp keeps its
rates."""

from __future__ import annotations

import numpy as np
import pytest

from mpmlc.timeline.clock import Clock, Profile, interpolate_knots
from mpmlc.timeline.poses import PoseCache
from mpmlc.timeline.state import AdverbSpec
from mpmlc.timeline.types import StateCurve
from tests.timeline.synth import synthetic_library


class _GridOnly:
    """The same profile, never held: the clock integrates every step on the grid."""

    def __init__(self, profile: Profile) -> None:
        self.profile = profile

    def __call__(self, grid: np.ndarray) -> np.ndarray:
        return self.profile(grid)

    def held(self, t: float) -> tuple[list[float] | None, float]:
        return None, np.inf

    def longest(self, first: int, stop: int) -> float:
        return self.profile.longest(first, stop)


def _beat_spec() -> tuple[object, AdverbSpec]:
    beat = synthetic_library().motions["beat"]
    d = len(beat.decl.adverbs)
    spec = AdverbSpec(np.full(d, np.nan), ((0, "volume_state", (8.0, 1.0)),
                                           (1, "tempo_state", (1.0, 0.0))),
                      np.asarray(beat.lo, float).reshape(d),
                      np.asarray(beat.hi, float).reshape(d),
                      np.asarray(beat.default, float).reshape(d))
    return beat, spec


def _curves(rng: np.random.Generator) -> dict[str, StateCurve]:
    out = {}
    for name in ("volume_state", "tempo_state"):
        starts = np.sort(np.round(rng.uniform(0.0, 6.0, rng.integers(0, 4)), 3))
        ramps = tuple((float(a), float(a + rng.choice([0.0, 0.002, 0.5, 1.5])),
                       float(rng.uniform()), float(rng.uniform())) for a in starts)
        out[name] = StateCurve(name, float(rng.uniform()), ramps)
    return out


def _tn(clock: Clock, times: np.ndarray) -> np.ndarray:
    return interpolate_knots(*clock.arrays(), times)


def _pair(anchor: float, profile: Profile, skip: frozenset[int] = frozenset()
          ) -> tuple[Clock, Clock]:
    closed, grid = Clock(anchor, 4, 0.0, 0), Clock(anchor, 4, 0.0, 0)
    for clock, p in ((closed, profile), (grid, _GridOnly(profile))):
        clock.integrate(anchor, p, 4, skip, None, 1e9)
    return closed, grid


def _agree(closed: Clock, grid: Clock) -> None:
    assert closed.crossings.keys() == grid.crossings.keys()
    for b, c in grid.crossings.items():
        assert closed.crossings[b] == pytest.approx(c, abs=1e-12), b
    assert closed.jumped == grid.jumped
    times = np.linspace(closed.anchor - 0.1, max(grid.times) + 0.1, 2001)
    assert np.max(np.abs(_tn(closed, times) - _tn(grid, times))) < 1e-12


def test_closed_form_agrees_with_the_grid_on_random_ramps() -> None:
    beat, spec = _beat_spec()
    rng = np.random.default_rng(21)
    fewer = 0
    for _ in range(120):
        curves = _curves(rng)
        anchor = float(rng.uniform(0.0, 5.0))
        closed, grid = _pair(anchor, PoseCache().profile(beat, spec, curves))  # type: ignore[arg-type]
        _agree(closed, grid)
        fewer += len(closed.times) < len(grid.times) / 4
    assert fewer > 60  # most clocks held for most of their length


def test_a_ramp_later_in_the_gesture_reintegrates_from_its_start() -> None:
    """state_changed's path: integrate, then a ramp appears and the clock is integrated
    again from the ramp's start (not on a grid point), as both forms do it."""
    beat, spec = _beat_spec()
    held = {"volume_state": StateCurve("volume_state", 0.2),
            "tempo_state": StateCurve("tempo_state", 0.4)}
    ramped = dict(held, tempo_state=StateCurve("tempo_state", 0.4,
                                               ((1.2345, 2.0, 0.4, 0.9),)))
    clocks = []
    for wrap in (lambda p: p, _GridOnly):
        clock = Clock(0.3, 4, 0.0, 0)
        clock.integrate(0.3, wrap(PoseCache().profile(beat, spec, held)), 4, frozenset(), None, 1e9)
        clock.integrate(1.2345, wrap(PoseCache().profile(beat, spec, ramped)), 4, frozenset(),
                        None, 1e9)
        clocks.append(clock)
    _agree(*clocks)
    # before the ramp's start, t_n is that of the held state
    early = np.linspace(0.3, 1.2345, 50)
    first = Clock(0.3, 4, 0.0, 0)
    first.integrate(0.3, PoseCache().profile(beat, spec, held), 4, frozenset(), None, 1e9)
    assert np.max(np.abs(_tn(clocks[0], early) - _tn(first, early))) < 1e-12


def test_skips_and_forced_jumps_agree() -> None:
    beat, spec = _beat_spec()
    curves = {"volume_state": StateCurve("volume_state", 0.7),
              "tempo_state": StateCurve("tempo_state", 0.1, ((0.9, 1.4, 0.1, 1.0),))}
    for skip in (frozenset({1}), frozenset({2}), frozenset({1, 2})):
        closed, grid = _pair(0.0, PoseCache().profile(beat, spec, curves), skip=skip)
        _agree(closed, grid)
    clocks = []
    for wrap in (lambda p: p, _GridOnly):
        clock = Clock(0.0, 4, 0.0, 0)
        profile = wrap(PoseCache().profile(beat, spec, curves))
        clock.integrate(0.0, profile, 4, frozenset(), None, 1e9)
        t = 0.6 * clock.crossings[2] + 0.4 * clock.crossings[1]  # inside phase 1
        clock.integrate(t, profile, 4, frozenset(), (t, 3), 1e9)
        clocks.append(clock)
    _agree(*clocks)
    assert clocks[0].jumped == {1, 2}


def test_the_comparison_tells_a_wrong_phase_length() -> None:
    """Negative control: a held profile 1e-9 off in one phase is caught."""
    beat, spec = _beat_spec()
    curves = {"volume_state": StateCurve("volume_state", 0.5),
              "tempo_state": StateCurve("tempo_state", 0.5)}
    profile = PoseCache().profile(beat, spec, curves)  # type: ignore[arg-type]

    class _Off:
        def __call__(self, grid: np.ndarray) -> np.ndarray:
            return profile(grid)

        def held(self, t: float) -> tuple[list[float] | None, float]:
            lengths, until = profile.held(t)
            assert lengths is not None
            return [lengths[0], lengths[1] + 1e-9, *lengths[2:]], until

        def longest(self, first: int, stop: int) -> float:
            return profile.longest(first, stop)

    closed, grid = Clock(0.0, 4, 0.0, 0), Clock(0.0, 4, 0.0, 0)
    closed.integrate(0.0, _Off(), 4, frozenset(), None, 1e9)
    grid.integrate(0.0, _GridOnly(profile), 4, frozenset(), None, 1e9)
    with pytest.raises(AssertionError):
        _agree(closed, grid)
    assert len(closed.times) == 5 and len(grid.times) > 100  # a knot a crossing; a step


def test_tn_one_gives_the_bits_of_interpolate_knots() -> None:
    """The body's one-time `t_n` (Python floats on the knot lists) against the vectorised
    interpolation, on held and gridded clocks with skips and jumps, at and between knots."""
    beat, spec = _beat_spec()
    rng = np.random.default_rng(23)
    for k in range(40):
        closed, grid = _pair(float(rng.uniform(0.0, 3.0)),
                             PoseCache().profile(beat, spec, _curves(rng)),  # type: ignore[arg-type]
                             skip=frozenset({2}) if k % 2 else frozenset())
        for clock in (closed, grid):
            times = np.concatenate([clock.times, rng.uniform(clock.anchor - 0.5,
                                                             clock.times[-1] + 0.5, 50)])
            want = _tn(clock, times)
            got = np.array([clock.tn_one(t) for t in times.tolist()])
            assert got.tobytes() == want.tobytes()
