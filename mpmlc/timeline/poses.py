"""What a body computes again and again from the same inputs, computed once per body.

Each is a pure function of numpy inputs, cached by their bytes (and the motion, kept to
check its id), so a hit returns exactly the bits a fresh computation would:

- `weights`: a motion's Shepard weights at one row of adverb values.
- `entry`: a gesture's `C_E` (pose and velocity at the start of phase 1), a function of
  the motion and the adverb values; these repeat (literal adverbs, a state that holds
  between ramps).
- `end_pose`: a gesture's pose at its end, a function of the motion, the adverb values
  and the normalised time.
- `held_lengths`: the blended phase lengths at one row of adverb values, for the
  stretches of a gesture's clock where the states its adverbs are bound to hold
  (`GestureProfile.held`, `StateCurve.hold_span`): the clock integrates those in closed
  form, and asks for the boundaries over grid steps (`GestureProfile.__call__`) only
  during a ramp.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from mpmlc.library.types import MotionData
from mpmlc.motion.blend import evaluate_blend
from mpmlc.motion.timewarp import blended_boundaries, normalised_from_blended
from mpmlc.motion.transition import Junction, junction_from_poses
from mpmlc.timeline.state import AdverbSpec
from mpmlc.timeline.types import StateCurve

# The junction's difference step. motion.md asks for h = 1/240 s, but footage keyed LINEAR
# has a velocity kink at every key, and a window of 2h that straddles one measures the mean
# of both sides: up to 0.2 rad/s off the velocity the junction continues, on the bundled
# gestures. A 0.2 ms window takes the velocity of the right side (rounding in the log
# differences stays near 1e-12 rad/s); see docs/bake.md.
H = 1e-4


def _frozen(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.setflags(write=False)


class PoseCache:
    """One body's cached weights, entries, end poses and held phase lengths (read-only)."""

    def __init__(self) -> None:
        self._entries: dict[tuple[int, bytes], tuple[MotionData, Junction]] = {}
        self._end_poses: dict[tuple[int, bytes, bytes],
                              tuple[MotionData, np.ndarray, np.ndarray]] = {}
        self._lengths: dict[tuple[int, bytes], tuple[MotionData, list[float]]] = {}
        self._weights: dict[tuple[int, bytes], tuple[MotionData, np.ndarray]] = {}

    def weights(self, m: MotionData, values: np.ndarray) -> np.ndarray:
        """The Shepard weights (1, K) of `m` at adverb values `values (1, D)`."""
        key = (id(m), values.tobytes())
        hit = self._weights.get(key)
        if hit is not None and hit[0] is m:
            return hit[1]
        w = m.weights(values)
        _frozen(w)
        self._weights[key] = (m, w)
        return w

    def entry(self, m: MotionData, values: np.ndarray) -> Junction:
        """`C_E` of motion `m` at adverb values `values (1, D)`: poses at t, t + H, t + 2H
        after the start of phase 1, by forward differences."""
        key = (id(m), values.tobytes())
        hit = self._entries.get(key)
        if hit is not None and hit[0] is m:
            return hit[1]
        w = self.weights(m, values)
        prof = blended_boundaries(w, m.boundaries)[0]
        tb = prof[1] + np.array([0.0, H, 2 * H])
        tn = normalised_from_blended(tb, np.broadcast_to(prof, (3, prof.shape[0])))
        rot, root = evaluate_blend(m.tracks, m.boundaries, np.repeat(w, 3, axis=0), tn)
        junction = junction_from_poses(rot, root, H, "forward")
        _frozen(junction.rotations, junction.angular_velocity, junction.translation,
                junction.velocity)
        self._entries[key] = (m, junction)
        return junction

    def end_pose(self, m: MotionData, values: np.ndarray, tn: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray]:
        """The blend of `m` at adverb values `values (1, D)` and normalised time `tn (1,)`:
        ``(rotations (J, 4), root (3,))``. Keyed by the values, not the weights, so that a
        hit skips the Shepard weights too."""
        key = (id(m), values.tobytes(), tn.tobytes())
        hit = self._end_poses.get(key)
        if hit is not None and hit[0] is m:
            return hit[1], hit[2]
        rot, root = evaluate_blend(m.tracks, m.boundaries, self.weights(m, values), tn)
        rot, root = rot[0], root[0]
        _frozen(rot, root)
        self._end_poses[key] = (m, rot, root)
        return rot, root

    def profile(self, m: MotionData, adverbs: AdverbSpec,
                curves: Mapping[str, StateCurve]) -> GestureProfile:
        """The clock's profile of a gesture of `m` styled by `adverbs` under `curves`."""
        return GestureProfile(self, m, adverbs, curves)

    def held_lengths(self, m: MotionData, values: np.ndarray) -> list[float]:
        """The blended phase lengths (n,) of `m` at adverb values `values (1, D)`."""
        key = (id(m), values.tobytes())
        hit = self._lengths.get(key)
        if hit is not None and hit[0] is m:
            return hit[1]
        lengths: list[float] = np.diff(blended_boundaries(self.weights(m, values),
                                                          m.boundaries)[0]).tolist()
        self._lengths[key] = (m, lengths)
        return lengths


class GestureProfile:
    """A gesture's blended phase boundaries over presentation time, for its clock
    (clock.py): over a grid chunk (`__call__`), or, where every state its adverbs are
    bound to holds, as one set of phase lengths and how long they hold (`held`)."""

    def __init__(self, cache: PoseCache, m: MotionData, adverbs: AdverbSpec,
                 curves: Mapping[str, StateCurve]) -> None:
        self.cache, self.motion, self.adverbs, self.curves = cache, m, adverbs, curves
        self.params = adverbs.parameters

    def held(self, t: float) -> tuple[list[float] | None, float]:
        """``(phase lengths, until)`` when the adverbs give one value from `t` until
        `until` (a bound state's next ramp; inf: none is known); ``(None, when)`` when a
        bound state ramps at `t`, `when` the end of that ramp."""
        until = math.inf
        for p in self.params:
            holding, when = self.curves[p].hold_span(t)
            if not holding:
                return None, when
            until = min(until, when)
        values = self.adverbs.values_at(t, self.curves)
        return self.cache.held_lengths(self.motion, values), until

    def longest(self, first: int, stop: int) -> float:
        """The longest sample's time from boundary `first` to `stop` (a bound for any
        blend, whose boundaries are a convex combination of the samples')."""
        b = self.motion.boundaries
        return float(np.max(b[:, stop] - b[:, first]))

    def __call__(self, grid: np.ndarray) -> np.ndarray:
        """Grid times (S,) -> blended boundaries (S, P)."""
        # the clock asks only over a ramp of a bound state: where the states hold (and
        # always for adverbs bound to none) `held` answers
        return self.motion.blended_boundaries(self.adverbs.values(grid, self.curves))
