"""Every sample presentation bakes without a warning (no T303: aligned gestures land)."""

from __future__ import annotations

from pathlib import Path

import pytest

from mpmlc.bake.options import BakeOptions
from mpmlc.diagnostics import Severity, Sink
from mpmlc.front.options import FrontOptions
from mpmlc.pipeline import bake, simulate
from mpmlc.timeline.options import TimelineOptions

pytestmark = pytest.mark.slow  # bakes every sample

SAMPLES = sorted((Path(__file__).resolve().parents[2] / "samples" / "presentations")
                 .glob("*.mpml"))
# the outside events the samples are shown with (README, tutorial, e2e)
EVENTS = {"interruption": ((), (("user_waves", 2.0),), (("user_waves", 6.5),))}


@pytest.mark.parametrize("path", SAMPLES, ids=[p.stem for p in SAMPLES])
def test_sample_bakes_without_warnings(path: Path, tmp_path: Path) -> None:
    for events in EVENTS.get(path.stem, ((),)):
        sink = Sink()
        options = BakeOptions(tmp_path / f"{path.stem}.glb", timeline=TimelineOptions(events))
        timeline = bake(path, FrontOptions(()), options, sink)
        assert timeline is not None, sink.diagnostics
        bad = [d for d in sink.diagnostics if d.severity in (Severity.WARNING, Severity.ERROR)]
        assert not bad, (events, [f"{d.code}: {d.message}" for d in bad])


def test_word_beats_land_on_their_words() -> None:
    sink = Sink()
    path = next(p for p in SAMPLES if p.stem == "word_beats")
    timeline = simulate(path, FrontOptions(()), TimelineOptions(()), sink)
    assert timeline is not None and not sink.diagnostics
    words = {e.detail["index"]: e.time for e in timeline.events if e.event == "word"}
    strokes = [e.time for e in timeline.events
               if e.event == "phase" and e.detail["phase"] == "downstroke"]
    assert len(strokes) == 5
    for index, t in zip((1, 4, 8, 10, 13), strokes):
        assert abs(t - words[index]) < 1e-6, (index, t, words[index])
