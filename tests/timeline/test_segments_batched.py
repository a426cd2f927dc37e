"""evaluate_segments evaluates hundreds of gesture segments together (their adverb values
per spec and state curves, their Shepard weights per motion, their blends per motion and
samples in use, all transitions at once): on a generated presentation with state ramps
bound to adverbs, interruptions and outside events, every segment's frames are bit for
bit what that segment alone gives (`segment.evaluate` at its own frames). A negative
control shows that the comparison sees a change in the last bits."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mpmlc.bake.evaluate import frame_times
from mpmlc.diagnostics import Sink
from mpmlc.pipeline import FrontOptions, simulate
from mpmlc.timeline.events import read_events_file
from mpmlc.timeline.options import TimelineOptions
from mpmlc.timeline.segments import GestureSegment, evaluate_segments
from tests.bench.generate import event_presentation, outside_events


def _same_bits(x: np.ndarray, y: np.ndarray) -> bool:
    return x.shape == y.shape and np.array_equal(x.view(np.int64), y.view(np.int64))


def test_batched_segments_give_each_segments_own_bits(tmp_path: Path) -> None:
    path = tmp_path / "events.mpml"
    path.write_text(event_presentation(1.5), encoding="utf-8")
    events = tmp_path / "events.txt"
    events.write_text(outside_events(1.5), encoding="utf-8")
    sink = Sink()
    options = TimelineOptions(read_events_file(events, sink), speech_library=None)
    timeline = simulate(path, FrontOptions(), options, sink)
    assert timeline is not None and not sink.has_errors
    times = frame_times(timeline.duration, 30.0)
    for track in timeline.tracks:
        segments = sorted(track.segments, key=lambda s: (s.start, s.end))
        gestures = [s for s in segments if isinstance(s, GestureSegment)]
        assert len(gestures) > 20 and any(s.adverbs.bound for s in gestures)
        assert len({id(s.adverbs) for s in gestures}) < len(gestures)  # shared specs
        skeleton = track.library.skeleton
        rest = (skeleton.rest_rotations, skeleton.rest_translations[skeleton.root])
        rot, root = evaluate_segments(segments, times, rest)
        cuts = np.searchsorted(times, [s.start for s in segments[1:]], side="left")
        bounds = zip(np.concatenate([[0], cuts]), np.concatenate([cuts, [times.shape[0]]]))
        for segment, (a, b) in zip(segments, bounds):
            if b <= a:
                continue
            local = np.clip(times[a:b], segment.start, max(segment.end, segment.start))
            alone_rot, alone_root = segment.evaluate(local)
            assert _same_bits(rot[a:b], alone_rot), segment
            assert _same_bits(root[a:b], alone_root), segment
        # negative control: the same segments a femtosecond later differ somewhere
        later = evaluate_segments(segments, times + 1e-12, rest)[0]
        assert not _same_bits(rot, later)
