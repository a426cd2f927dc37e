"""The segments of one body: rest, gesture, transition (the `Segment` protocol of types.py),
and the one pose evaluator, `evaluate_segments`.

Each covers `[start, end)` of presentation time and evaluates poses at any times inside
it, vectorised: `evaluate(times (Q,)) -> (rotations (Q, J, 4) xyzw unit, root (Q, 3))`,
local joint rotations of the entity's library skeleton and the root's translation.
Times outside `[start, end]` are clamped by each segment's own rule (a rest holds, a
gesture holds its clock's ends, a transition clamps to its duration). Nothing depends on
the frame rate.

`evaluate_segments` owns pose evaluation: bake evaluates a track at the frame times with
it, the body samples its own chain with it at a junction, and a segment's `evaluate` is
it on that one segment. Each segment is evaluated once over all its times: gesture
segments of one motion that use the same samples in one blend, all transitions in one
call (blend and transition work query by query, so batching gives each segment's bits).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from mpmlc.library.types import MotionData
from mpmlc.motion.blend import evaluate_blend
from mpmlc.motion.transition import (
    TransitionPlan,
    TransitionTiming,
    evaluate_transitions,
    plan_all,
)
from mpmlc.records import dataclass
from mpmlc.timeline.clock import interpolate_knots
from mpmlc.timeline.state import AdverbSpec
from mpmlc.timeline.types import Segment, StateCurve


@dataclass(frozen=True, eq=False)
class RestSegment:
    """A still pose: rotations (J, 4), root (3,)."""

    start: float
    end: float
    rotations: np.ndarray
    root: np.ndarray
    kind: str = "rest"

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return evaluate_segments((self,), times, clamp=False)


@dataclass(frozen=True, eq=False)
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
        return evaluate_segments((self,), times, clamp=False)


@dataclass(frozen=True)
class TransitionSegment:
    """The compound C1 transition curve of motion.md section 4, started at `start`: its
    timing (eq. 5), whose plan is built when the curve is first evaluated."""

    start: float
    end: float
    timing: TransitionTiming
    target: str = "rest"  # the gesture it leads into (its label), or "rest"
    kind: str = "transition"

    @property
    def plan(self) -> TransitionPlan:
        return self.timing.plan

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        return evaluate_segments((self,), times, clamp=False)


# one gesture segment's share of a batched blend: its rows a:b of the output, its
# weights (b - a, K) and normalised times (b - a,)
_Part = tuple[int, int, np.ndarray, np.ndarray]


def evaluate_segments(segments: Sequence[Segment], times: np.ndarray,
                      rest: tuple[np.ndarray, np.ndarray] | None = None,
                      clamp: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Poses of a body at sorted ``times (Q,)``: ``((Q, J, 4) xyzw, (Q, 3))``.

    `segments` in time order; each time belongs to the segment whose ``[start, end)``
    holds it (the first also takes earlier times, the last later ones). With `clamp`,
    each segment's times are clamped to its ``[start, end]`` (bake: outside every
    segment, the nearest end pose); without, each segment applies its own rule (the
    body's open piece extended as planned). `rest`: the pose ``((J, 4), (3,))`` where
    there is no segment (required when `segments` is empty).
    """
    times = np.asarray(times, dtype=np.float64).reshape(-1)
    q_count = times.shape[0]
    if not segments or q_count == 0:
        assert rest is not None, "no segments and no rest pose"
        return (np.broadcast_to(rest[0], (q_count, *rest[0].shape)).copy(),
                np.broadcast_to(rest[1], (q_count, 3)).copy())
    starts = np.array([s.start for s in segments], dtype=np.float64)
    cuts = np.searchsorted(times, starts[1:], side="left")
    lo = np.concatenate([[0], cuts])
    hi = np.concatenate([cuts, [q_count]])
    # one evaluate_blend call per (motion, samples in use): segments that use different
    # samples stay apart (a one-sample query skips the blend's normalisation)
    batches: dict[tuple[int, bytes], tuple[Any, list[_Part]]] = {}
    transitions: list[tuple[int, int, TransitionTiming, np.ndarray]] = []
    filled: list[tuple[np.ndarray | slice, np.ndarray, np.ndarray]] = []
    gestures: dict[int, list[tuple[GestureSegment, int, int, np.ndarray]]] = {}
    for segment, a, b in zip(segments, lo, hi):
        if b <= a:
            continue
        local = (np.clip(times[a:b], segment.start, max(segment.end, segment.start))
                 if clamp else times[a:b])
        if isinstance(segment, GestureSegment):  # weighed per motion, below
            gestures.setdefault(id(segment.motion), []).append((segment, a, b, local))
        elif isinstance(segment, TransitionSegment):  # all of them in one call, below
            transitions.append((a, b, segment.timing, local - segment.start))
        elif isinstance(segment, RestSegment):
            filled.append((slice(a, b), segment.rotations, segment.root))
        else:  # another Segment (a test's): its own evaluate
            filled.append((slice(a, b), *segment.evaluate(local)))
    for pieces in gestures.values():
        for (segment, a, b, _), w, tn in zip(pieces, *_blend_inputs(pieces)):
            key = (id(segment.motion), np.any(w > 0.0, axis=0).tobytes())
            batches.setdefault(key, (segment.motion, []))[1].append((a, b, w, tn))
    if transitions:
        rows = np.concatenate([np.arange(a, b) for a, b, _, _ in transitions])
        owner = np.concatenate([np.full(b - a, i) for i, (a, b, _, _) in enumerate(transitions)])
        rot, root = evaluate_transitions(plan_all([p for _, _, p, _ in transitions]), owner,
                                         np.concatenate([t for _, _, _, t in transitions]))
        filled.append((rows, rot, root))
    for motion, parts in batches.values():
        rows = np.concatenate([np.arange(a, b) for a, b, _, _ in parts])
        rot, root = evaluate_blend(motion.tracks, motion.boundaries,
                                   np.concatenate([w for _, _, w, _ in parts]),
                                   np.concatenate([tn for _, _, _, tn in parts]))
        filled.append((rows, rot, root))
    joints = filled[0][1].shape[-2] if filled else rest[0].shape[0]  # type: ignore[index]
    # segments in time order split the times into consecutive runs, each filled below:
    # the rest pose would be written only to be overwritten (30 MB a track)
    covered = bool(np.all(cuts[1:] >= cuts[:-1]))
    if rest is not None and not covered:
        rotations = np.broadcast_to(rest[0], (q_count, joints, 4)).copy()
        translations = np.broadcast_to(rest[1], (q_count, 3)).copy()
    else:
        rotations, translations = np.empty((q_count, joints, 4)), np.empty((q_count, 3))
    for rows_or_slice, rot, root in filled:
        rotations[rows_or_slice] = rot
        translations[rows_or_slice] = root
    return rotations, translations


def _blend_inputs(parts: Sequence[tuple[GestureSegment, int, int, np.ndarray]]
                  ) -> tuple[list[np.ndarray], list[np.ndarray]]:
    """Each segment's ``blend_inputs`` at its times, for segments of one motion: the
    adverb values of the segments that share an adverb spec and state curves in one
    call, and the Shepard weights of all of them in one call (both are per time, so each
    segment gets the bits of its own call; a bake has hundreds of segments, of a handful
    of specs)."""
    if len(parts) == 1:
        segment, _, _, local = parts[0]
        w, tn = segment.blend_inputs(local)
        return [w], [tn]
    groups: dict[tuple[int, int], list[int]] = {}
    for n, (segment, _, _, _) in enumerate(parts):
        groups.setdefault((id(segment.adverbs), id(segment.curves)), []).append(n)
    values: list[np.ndarray] = [np.empty(0)] * len(parts)
    for members in groups.values():
        first = parts[members[0]][0]
        times = [parts[n][3] for n in members]
        joined = first.adverbs.values(np.concatenate(times), first.curves)
        for n, v in zip(members, np.split(joined, np.cumsum([t.shape[0] for t in times])[:-1])):
            values[n] = v
    weights = parts[0][0].motion.weights(np.concatenate(values))
    cuts = np.cumsum([v.shape[0] for v in values])[:-1]
    return (np.split(weights, cuts),
            [segment.tn(local) for segment, _, _, local in parts])
