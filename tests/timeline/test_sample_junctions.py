"""C1 at the junctions of the sample presentations, on mpmlc's own evaluation with the
bundled girl: the velocity just before and just after every segment boundary (each side
extrapolated from two steps of 0.1 ms) agrees within 0.15 rad/s for every joint.

Transitions meet their neighbours within about 1e-4 rad/s; what remains is the footage's:
a gesture from rest starts with the velocity of its first LINEAR key interval (up to
0.12 rad/s on the bundled beats). With junction velocities by differences over 1/240 s,
a window straddling a footage key gave 0.2 rad/s (word_beats at 1.85 s, rightLowerArm)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from mpmlc.diagnostics import Sink
from mpmlc.front.options import FrontOptions
from mpmlc.motion import quat
from mpmlc.pipeline import simulate
from mpmlc.timeline.options import TimelineOptions
from mpmlc.timeline.types import EntityTrack

pytestmark = pytest.mark.slow  # simulates every sample

SAMPLES = Path(__file__).resolve().parents[2] / "samples" / "presentations"
STEP = 1e-4
TOLERANCE = 0.15  # rad/s


def poses(track: EntityTrack, times: np.ndarray) -> np.ndarray:
    out = np.zeros((times.size, len(track.library.skeleton.names), 4))
    last = track.segments[-1]
    for segment in track.segments:
        inside = (times >= segment.start) & ((times < segment.end)
                                             | ((segment is last) & (times == segment.end)))
        if inside.any():
            out[inside] = segment.evaluate(times[inside])[0]
    return out


def velocity_jump(track: EntityTrack, t: float) -> np.ndarray:
    """(J,) rad/s: left and right velocities at `t`, each linearly extrapolated."""
    q = poses(track, t + STEP * np.array([-2.0, -1.0, 0.0, 1.0, 2.0]))
    step = [quat.log_map(quat.multiply(quat.inverse(q[k]), q[k + 1])) / STEP for k in range(4)]
    left = step[1] + 0.5 * (step[1] - step[0])
    right = step[2] - 0.5 * (step[3] - step[2])
    return np.linalg.norm(left - right, axis=-1)


@pytest.mark.parametrize(("name", "events"), [
    ("word_beats", ()), ("interruption", (("user_waves", 2.0),)), ("fold_arms", ()),
    ("showroom", ())])
def test_every_segment_boundary_is_c1(name: str, events: tuple[tuple[str, float], ...]) -> None:
    sink = Sink()
    timeline = simulate(SAMPLES / f"{name}.mpml", FrontOptions(), TimelineOptions(events), sink)
    assert timeline is not None, sink.diagnostics
    checked = 0
    for track in timeline.tracks:
        for segment in track.segments[1:]:
            if segment.start < 3 * STEP or segment.start > timeline.duration - 3 * STEP:
                continue
            jump = velocity_jump(track, segment.start)
            assert jump.max() < TOLERANCE, (name, segment.kind, segment.start,
                                            track.library.skeleton.names[int(jump.argmax())],
                                            float(jump.max()))
            checked += 1
    assert checked >= 2
