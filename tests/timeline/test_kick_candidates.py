"""kick's candidates (Scheduler._kick_candidates, with its wake-ups in runs.py) start
exactly the actions the full scan of every pending action starts, in the same order: on
a generated presentation with interruptions, state ramps and outside events that
suspend and resume the talk (tests/bench/generate.py), the traces are identical."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpmlc.diagnostics import Sink
from mpmlc.pipeline import FrontOptions, simulate
from mpmlc.timeline.events import read_events_file
from mpmlc.timeline.options import TimelineOptions
from mpmlc.timeline.scheduler import Scheduler
from tests.bench.generate import event_presentation, outside_events


def _trace(path: Path, events: Path) -> list[tuple[object, ...]]:
    sink = Sink()
    options = TimelineOptions(read_events_file(events, sink), speech_library=None)
    timeline = simulate(path, FrontOptions(), options, sink)
    assert timeline is not None and not sink.has_errors, sink.diagnostics
    return [(e.time, e.entity, e.event, e.task, e.action, sorted(e.detail.items()))
            for e in timeline.events]


def test_candidates_start_what_the_full_scan_starts(tmp_path: Path,
                                                    monkeypatch: pytest.MonkeyPatch) -> None:
    path = tmp_path / "events.mpml"
    path.write_text(event_presentation(1.5), encoding="utf-8")
    events = tmp_path / "events.txt"
    events.write_text(outside_events(1.5), encoding="utf-8")
    fast = _trace(path, events)
    kinds = [e[2] for e in fast]
    assert kinds.count("suspended") >= 3 and kinds.count("resumed") >= 3
    assert kinds.count("interrupted") >= 10 and kinds.count("ramp") >= 5
    # the full scan: every pending action of the task in each pass (what kick does when
    # an alignment pass gave hints; this document has no aligned gesture)
    monkeypatch.setattr(Scheduler, "_kick_candidates", Scheduler._kick_all)
    assert _trace(path, events) == fast
