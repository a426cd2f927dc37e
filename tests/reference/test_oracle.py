"""The fast evaluator (mpmlc.bake.evaluate) against the plain per-frame reference
(tests/reference/evaluator.py): within 1e-9 on timelines that exercise every path."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from mpmlc import pipeline
from mpmlc.bake.evaluate import evaluate_track
from mpmlc.diagnostics import Sink
from mpmlc.front.options import FrontOptions
from mpmlc.timeline.options import TimelineOptions
from mpmlc.timeline.types import Timeline
from tests.reference import evaluator

pytestmark = pytest.mark.slow  # the per-frame reference evaluator is slow by design

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "samples" / "presentations"
TOLERANCE = 1e-9


def _timeline(path: Path, events: tuple[tuple[str, float], ...] = ()) -> Timeline:
    sink = Sink()
    timeline = pipeline.simulate(path, FrontOptions(),
                                 TimelineOptions(events=events), sink)
    assert timeline is not None and not sink.has_errors
    return timeline


def _generated(tmp_path: Path) -> Path:
    sys.path.insert(0, str(ROOT / "tests" / "bench"))
    try:
        from generate import long_presentation
    finally:
        sys.path.remove(str(ROOT / "tests" / "bench"))
    path = tmp_path / "generated.mpml"
    path.write_text(long_presentation(0.4), encoding="utf-8")
    return path


def _times(timeline: Timeline, count: int = 240) -> np.ndarray:
    """Evenly spread times plus every segment junction and times just around it."""
    out = [np.linspace(0.0, timeline.duration, count)]
    for track in timeline.tracks:
        starts = np.array([s.start for s in track.segments])
        out += [starts, starts - 1e-4, starts + 1e-4]
    t = np.unique(np.concatenate(out))
    return t[(t >= 0.0) & (t <= timeline.duration)]


def _compare(timeline: Timeline, secondary: bool = True) -> None:
    times = _times(timeline)
    for track in timeline.tracks:
        fast_rot, fast_root = evaluate_track(track, times, timeline.duration, secondary)
        ref_rot, ref_root = evaluator.evaluate_track(track, list(times), timeline.duration,
                                                     secondary)
        rot_err = float(np.max(np.abs(fast_rot - ref_rot)))
        root_err = float(np.max(np.abs(fast_root - ref_root)))
        worst = np.unravel_index(np.argmax(np.abs(fast_rot - ref_rot)), fast_rot.shape)
        assert rot_err <= TOLERANCE, (track.entity.name, rot_err, times[worst[0]], worst)
        assert root_err <= TOLERANCE, (track.entity.name, root_err)


def test_showroom_state_ramps_during_gestures_and_a_bound_layer() -> None:
    timeline = _timeline(SAMPLES / "showroom.mpml")
    kinds = {s.kind for s in timeline.tracks[0].segments}
    assert {"gesture", "transition", "rest"} <= kinds
    _compare(timeline)


def test_interruption_by_a_higher_priority_task() -> None:
    timeline = _timeline(SAMPLES / "interruption.mpml", (("user_waves", 6.5),))
    assert any(e.event == "interrupted" for e in timeline.events)
    _compare(timeline)


def test_vital_delay() -> None:
    timeline = _timeline(SAMPLES / "fold_arms.mpml")
    assert any(e.event == "vital-delay" for e in timeline.events)
    _compare(timeline)


def test_generated_presentation_two_agents_interruptions_ramps(tmp_path: Path) -> None:
    timeline = _timeline(_generated(tmp_path))
    assert len(timeline.tracks) == 2
    assert sum(e.event == "interrupted" for e in timeline.events) >= 4
    _compare(timeline)


def test_primary_only() -> None:
    _compare(_timeline(SAMPLES / "dialogue.mpml"), secondary=False)


@pytest.mark.parametrize("u", [0.0, 0.3, 1.0])
def test_reference_slerp_is_not_the_fast_one_but_agrees(u: float) -> None:
    from mpmlc.motion import quat

    a = quat.exp_map([0.1, 0.2, 0.3])
    b = -quat.exp_map([0.4, -0.2, 0.1])
    ref = evaluator.slerp(tuple(a), tuple(b), u)
    assert np.allclose(ref, quat.slerp(a, b, u), atol=1e-15)


def test_the_comparison_is_sensitive() -> None:
    """Negative control: a fast path 1 ms off in time is far outside the tolerance."""
    timeline = _timeline(SAMPLES / "showroom.mpml")
    track = timeline.tracks[0]
    times = _times(timeline)
    fast_rot, _ = evaluate_track(track, np.clip(times + 1e-3, 0.0, timeline.duration),
                                 timeline.duration)
    ref_rot, _ = evaluator.evaluate_track(track, list(times), timeline.duration)
    assert float(np.max(np.abs(fast_rot - ref_rot))) > 1e3 * TOLERANCE
