"""The segments of one body: rest, gesture, transition (the `Segment` protocol of types.py).

Each covers `[start, end)` of presentation time and evaluates poses at any times inside
it, vectorised: `evaluate(times (Q,)) -> (rotations (Q, J, 4) xyzw unit, root (Q, 3))`,
local joint rotations of the entity's library skeleton and the root's translation.
Times outside `[start, end]` are clamped by each segment's own rule (a rest holds, a
gesture holds its clock's ends, a transition clamps to its duration). Nothing depends on
the frame rate.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from mpmlc.library.types import MotionData
from mpmlc.motion.blend import evaluate_blend
from mpmlc.motion.transition import TransitionPlan, evaluate_transition
from mpmlc.timeline.clock import interpolate_knots
from mpmlc.timeline.state import AdverbSpec
from mpmlc.timeline.types import StateCurve


@dataclass(frozen=True)
class RestSegment:
    """A still pose: rotations (J, 4), root (3,)."""

    start: float
    end: float
    rotations: np.ndarray
    root: np.ndarray
    kind: str = "rest"

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        q = np.asarray(times, dtype=np.float64).reshape(-1).shape[0]
        return (np.broadcast_to(self.rotations, (q, *self.rotations.shape)).copy(),
                np.broadcast_to(self.root, (q, 3)).copy())


@dataclass(frozen=True)
class GestureSegment:
    """A gesture played on its own clock.

    knot_times (M,), knot_tn (M,): the stored normalised time (see clock.py); the
    weights at each asked time come from the adverbs (literal, bound state curve, or
    default) at that time. `motion`: the library's arrays; `curves`: the entity's final
    state curves; `label`/`task`: the action it performs.
    """

    start: float
    end: float
    motion: MotionData
    adverbs: AdverbSpec
    curves: Mapping[str, StateCurve]
    knot_times: np.ndarray
    knot_tn: np.ndarray
    label: str = ""
    task: str = ""
    kind: str = "gesture"

    def tn(self, times: np.ndarray) -> np.ndarray:
        """Normalised time at `times (Q,)`, interpolated between the stored knots."""
        return interpolate_knots(self.knot_times, self.knot_tn, times)

    def adverb_values(self, times: np.ndarray) -> np.ndarray:
        """The adverbs at `times`: (Q, D)."""
        return self.adverbs.values(times, self.curves)

    def weights(self, times: np.ndarray) -> np.ndarray:
        """The samples' blend weights at `times`: (Q, K)."""
        return self.motion.weights(self.adverb_values(times))

    def blend_inputs(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """What ``evaluate`` hands to ``evaluate_blend``: ``weights (Q, K), tn (Q,)``
        (queries of several segments of one motion can be blended in one call)."""
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        return self.weights(times), self.tn(times)

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        m = self.motion
        return evaluate_blend(m.tracks, m.boundaries, *self.blend_inputs(times))


@dataclass(frozen=True)
class TransitionSegment:
    """The compound C1 transition curve of motion.md section 4, started at `start`."""

    start: float
    end: float
    plan: TransitionPlan
    target: str = "rest"  # the gesture it leads into (its label), or "rest"
    kind: str = "transition"

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        return evaluate_transition(self.plan, times - self.start)
