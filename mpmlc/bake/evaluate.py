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

import numpy as np

from mpmlc.library.types import Skeleton
from mpmlc.motion import quat
from mpmlc.records import dataclass
from mpmlc.timeline.segments import evaluate_segments
from mpmlc.timeline.types import EntityTrack, Timeline

# Two frame times closer than this (seconds) would collapse to one float32 key, so the
# exact end replaces the last grid frame instead of being added after it.
_MIN_KEY_GAP = 1e-3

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
    """The segments' poses at sorted ``times (Q,)``: ``((Q, J, 4), (Q, 3))``, by the
    timeline's one pose evaluator (`timeline.segments.evaluate_segments`): times outside
    every segment hold the nearest segment's end pose; a body without segments rests."""
    skeleton = track.library.skeleton
    segments = sorted(track.segments, key=lambda s: (s.start, s.end))
    rest = (skeleton.rest_rotations, skeleton.rest_translations[skeleton.root])
    return evaluate_segments(segments, times, rest)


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
    # the arrays are this call's own: normalised and made continuous in place
    rotations = quat.make_continuous(quat.normalize(rotations, in_place=True), axis=0,
                                     in_place=True)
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
