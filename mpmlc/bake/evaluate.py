"""Evaluate a timeline at the frame times: one pose array per entity (motion.md section 6).

The frames are ``0, 1/fps, 2/fps, ...`` up to the end of the presentation, plus the exact
end. Each segment of a body is evaluated once, over all the frames inside it, vectorised
(the gesture segments of one motion together, all transitions together); secondary
layers (`mpmlc.bake.layers`) are added on top; the result is made sign-continuous frame to
frame so that no viewer spins a joint the long way round.

Evaluation depends only on the times asked for, never on the frame rate, so
`evaluate_track(track, t)` at any times gives exactly what a client sees at the keys.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from mpmlc.library.types import Skeleton
from mpmlc.motion import quat
from mpmlc.motion.blend import evaluate_blend
from mpmlc.motion.transition import TransitionPlan, evaluate_transitions
from mpmlc.timeline.segments import GestureSegment, TransitionSegment
from mpmlc.timeline.types import EntityTrack, Timeline

# Two frame times closer than this (seconds) would collapse to one float32 key, so the
# exact end replaces the last grid frame instead of being added after it.
_MIN_KEY_GAP = 1e-3

# one gesture segment's share of a batched blend: its rows a:b of the output, its
# weights (b - a, K) and normalised times (b - a,)
_Part = tuple[int, int, np.ndarray, np.ndarray]


def frame_times(duration: float, fps: float) -> np.ndarray:
    """Frame times ``(F,)`` float64: ``i / fps`` for every frame up to ``duration``, and
    ``duration`` itself (the exact end) unless the grid already ends there.

    >>> frame_times(0.1, 30.0).tolist()
    [0.0, 0.03333333333333333, 0.06666666666666667, 0.1]
    >>> frame_times(0.0, 30.0).tolist()
    [0.0]
    """
    duration = max(float(duration), 0.0)
    count = int(np.floor(duration * fps + 1e-9)) + 1
    times = np.arange(count, dtype=np.float64) / fps
    if duration - times[-1] > _MIN_KEY_GAP / fps:
        times = np.append(times, duration)
    elif count > 1:
        times[-1] = duration
    return times


@dataclass(frozen=True)
class BakedTrack:
    """One entity's baked motion.

    times (F,) float64; rotations (F, J, 4) float64 xyzw local joint rotations, unit and
    sign-continuous along F; root_translation (F, 3) float64 metres (the root joint's
    local translation).
    """

    track: EntityTrack
    times: np.ndarray
    rotations: np.ndarray
    root_translation: np.ndarray

    @property
    def skeleton(self) -> Skeleton:
        return self.track.library.skeleton


def evaluate_primary(track: EntityTrack, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The segments' poses at sorted ``times (Q,)``: ``((Q, J, 4), (Q, 3))``.

    Each time belongs to the segment whose ``[start, end)`` holds it (the last segment
    also takes its end); each segment is evaluated once, over all its times (gesture
    segments of one motion that use the same samples in one blend, all transitions in one
    call: fewer, larger numpy calls, the same bits). Times outside every segment hold the
    nearest segment's end pose; a body without segments rests.
    """
    skeleton = track.library.skeleton
    times = np.asarray(times, dtype=np.float64)
    q_count = times.shape[0]
    joints = len(skeleton.names)
    rotations = np.broadcast_to(skeleton.rest_rotations, (q_count, joints, 4)).copy()
    root = np.broadcast_to(skeleton.rest_translations[skeleton.root], (q_count, 3)).copy()
    segments = sorted(track.segments, key=lambda s: (s.start, s.end))
    if not segments or q_count == 0:
        return rotations, root
    starts = np.array([s.start for s in segments], dtype=np.float64)
    # the first time of each segment after the first; the first segment also takes any
    # time before its start, the last any time after its end
    cuts = np.searchsorted(times, starts[1:], side="left")
    lo = np.concatenate([[0], cuts])
    hi = np.concatenate([cuts, [q_count]])
    # Gesture segments of one motion are blended together, one evaluate_blend call per
    # (motion, samples in use) instead of one per segment: the blend works query by query
    # (slerp per element), so this gives each segment's bits. Segments that use different
    # samples stay apart (a one-sample query skips the blend's normalisation).
    batches: dict[tuple[int, bytes], tuple[Any, list[_Part]]] = {}
    transitions: list[tuple[int, int, TransitionPlan, np.ndarray]] = []
    for segment, a, b in zip(segments, lo, hi):
        if b <= a:
            continue
        local = np.clip(times[a:b], segment.start, max(segment.end, segment.start))
        if isinstance(segment, GestureSegment):
            w, tn = segment.blend_inputs(local)
            key = (id(segment.motion), np.any(w > 0.0, axis=0).tobytes())
            batches.setdefault(key, (segment.motion, []))[1].append((a, b, w, tn))
            continue
        if isinstance(segment, TransitionSegment):  # all of them in one call, below
            transitions.append((a, b, segment.plan, local - segment.start))
            continue
        seg_rot, seg_root = segment.evaluate(local)
        rotations[a:b] = seg_rot
        root[a:b] = seg_root
    if transitions:
        rows = np.concatenate([np.arange(a, b) for a, b, _, _ in transitions])
        owner = np.concatenate([np.full(b - a, i) for i, (a, b, _, _) in enumerate(transitions)])
        seg_rot, seg_root = evaluate_transitions([p for _, _, p, _ in transitions], owner,
                                                 np.concatenate([t for _, _, _, t in transitions]))
        rotations[rows] = seg_rot
        root[rows] = seg_root
    for motion, parts in batches.values():
        rows = np.concatenate([np.arange(a, b) for a, b, _, _ in parts])
        seg_rot, seg_root = evaluate_blend(motion.tracks, motion.boundaries,
                                           np.concatenate([w for _, _, w, _ in parts]),
                                           np.concatenate([tn for _, _, _, tn in parts]))
        rotations[rows] = seg_rot
        root[rows] = seg_root
    return rotations, root


def evaluate_track(track: EntityTrack, times: np.ndarray, duration: float,
                   secondary: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Full pose of one body at sorted ``times (Q,)``: primary motion, then secondary
    layers (unless ``secondary`` is False), normalised and sign-continuous along Q.

    ``duration`` is the presentation's length (the secondary layers' rate is integrated
    over ``[0, duration]`` on a fixed grid, independent of ``times``).
    """
    from mpmlc.bake.layers import apply_secondary_layers

    rotations, root = evaluate_primary(track, times)
    if secondary:
        rotations = apply_secondary_layers(track, times, rotations, duration, in_place=True)
    rotations = quat.make_continuous(quat.normalize(rotations), axis=0)
    return rotations, root


def iter_timeline(timeline: Timeline, fps: float, secondary: bool = True,
                  progress: Callable[[float], None] | None = None) -> Iterator[BakedTrack]:
    """Every animated entity at the frame times of ``timeline``, in track order, one at
    a time: the generator keeps no reference to a track once it is handed out, so a
    consumer that drops it holds one entity's float64 poses at a time (a long bake of
    several agents stays within one agent's memory)."""
    times = frame_times(timeline.duration, fps)
    count = max(len(timeline.tracks), 1)
    for i, track in enumerate(timeline.tracks):
        yield BakedTrack(track, times, *evaluate_track(track, times, timeline.duration,
                                                       secondary))
        if progress is not None:
            progress((i + 1) / count)


def evaluate_timeline(timeline: Timeline, fps: float, secondary: bool = True,
                      progress: Callable[[float], None] | None = None) -> list[BakedTrack]:
    """Every animated entity at the frame times of ``timeline``, in track order."""
    return list(iter_timeline(timeline, fps, secondary, progress))
