"""Walk tests/data/timeline/*.mpml: each sibling .json states the expected events.

A .json holds `events` (outside events), `expect` (trace events that must be there, as
field subsets; `time` exact within 1e-6, or "@NAME+x" relative to the time of the
expectation called NAME), `absent` (subsets that must not match), `diagnostics` (the
exact list of codes, when given), `transitions` (their count), `captions`.
The documents run with the synthetic library of synth.py (their motions resource is a
placeholder; the front end checks names against the same synthetic declaration).
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from mpmlc.diagnostics import Sink
from mpmlc.front import load_document
from mpmlc.timeline import Timeline, build_timeline
from mpmlc.timeline.options import TimelineOptions
from tests.timeline.synth import synthetic_library

DATA = Path(__file__).resolve().parents[1] / "data" / "timeline"
CASES = sorted(DATA.glob("*.mpml"))
LIB = synthetic_library()


def run_case(path: Path,
             events: tuple[tuple[str, float], ...] = ()) -> tuple[Timeline | None, Sink]:
    sink = Sink()
    doc = load_document(path, sink, read_library=lambda p, s: LIB.decl)
    assert doc is not None, sink.diagnostics
    assert not sink.has_errors, sink.diagnostics
    libraries = {e.library_path: LIB for e in doc.entities if e.library_path is not None}
    return build_timeline(doc, libraries, TimelineOptions(events), sink), sink


def _matches(event: dict[str, Any], pattern: dict[str, Any], times: dict[str, float]) -> bool:
    for key, want in pattern.items():
        if key == "name":
            continue
        if key == "time":
            if isinstance(want, str):
                ref, _, off = want[1:].partition("+")
                want = times[ref] + (float(off) if off else 0.0)
            if abs(event["time"] - want) > 1e-6:
                return False
            continue
        got = event.get(key)
        if isinstance(want, float) and isinstance(got, (int, float)) and not isinstance(got, bool):
            if abs(got - want) > 1e-6:
                return False
        elif got != want:
            return False
    return True


@pytest.mark.parametrize("path", CASES, ids=[p.stem for p in CASES])
def test_document(path: Path) -> None:
    spec = json.loads(path.with_suffix(".json").read_text())
    events = tuple((name, float(t)) for name, t in spec.get("events", []))
    timeline, sink = run_case(path, events)
    assert timeline is not None, sink.diagnostics
    trace = timeline.trace_json()
    times: dict[str, float] = {}
    for pattern in spec.get("expect", []):
        found = [e for e in trace if _matches(e, pattern, times)]
        assert found, f"{path.name}: no event matches {pattern}\n" + "\n".join(map(str, trace))
        if "name" in pattern:
            times[pattern["name"]] = found[0]["time"]
    for pattern in spec.get("absent", []):
        found = [e for e in trace if _matches(e, pattern, times)]
        assert not found, f"{path.name}: unexpected {found}"
    if "diagnostics" in spec:
        assert sorted(d.code for d in sink.diagnostics) == sorted(spec["diagnostics"])
    if "transitions" in spec:
        assert sum(1 for e in trace if e["event"] == "transition") == spec["transitions"]
    for want in spec.get("captions", []):
        assert any(abs(c.start - want[0]) < 1e-6 and abs(c.end - want[1]) < 1e-6
                   and [c.entity, c.text, c.kind] == want[2:] for c in timeline.captions)
