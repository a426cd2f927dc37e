"""The timeline's text forms (timeline/table.py) held to the forms they replaced, kept
here: `trace_rows` to `timeline_rows(mask_all(trace_json()))`, `plain` and `tsv` to their
cell-by-cell forms, on a sample's timeline and on cells made to hit every branch."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mpmlc.diagnostics import Sink
from mpmlc.diagnostics.core import mask_all
from mpmlc.front.options import FrontOptions
from mpmlc.pipeline import simulate
from mpmlc.timeline.options import TimelineOptions
from mpmlc.timeline.table import COLUMNS, plain, timeline_rows, trace_rows, tsv
from mpmlc.timeline.types import Timeline, TraceEvent

SAMPLES = Path(__file__).resolve().parents[2] / "samples" / "presentations"
_OWN = ("time", "entity", "task", "action", "event")


def old_rows(trace: Any) -> list[tuple[str, ...]]:
    rows: list[tuple[str, ...]] = []
    for row in trace:
        detail = ", ".join(f"{k}={v:.3f}" if isinstance(v, float) else f"{k}={v}"
                           for k, v in row.items() if k not in _OWN)
        rows.append((f"{row['time']:.3f}", str(row["entity"]), str(row["task"] or ""),
                     str(row["action"] or ""), str(row["event"]), detail))
    return rows


def _one_line(text: str) -> str:
    return text.replace("\n", " ").replace("\t", " ").replace("\r", " ")


def old_plain(rows: list[tuple[str, ...]], title: str) -> str:
    cells = [COLUMNS, *rows]
    widths = [max(len(r[i]) for r in cells) for i in range(len(COLUMNS) - 1)]
    lines = [title]
    for r in cells:
        head = [r[0].rjust(widths[0])] + [c.ljust(w) for c, w in zip(r[1:-1], widths[1:])]
        lines.append(_one_line("  ".join([*head, r[-1]])).rstrip())
    return "\n".join(lines) + "\n"


def old_tsv(rows: list[tuple[str, ...]]) -> str:
    return "".join("\t".join(_one_line(c) for c in r) + "\n" for r in [COLUMNS, *rows])


def _timeline(events: list[TraceEvent], secrets: frozenset[str] = frozenset()) -> Timeline:
    return Timeline(duration=3.0, tracks=(), events=tuple(events), captions=(),
                    secrets=secrets)


EVENTS = [
    TraceEvent(0.0, "yuki", "activated", "talk", None, {"reason": "startImmediately"}),
    TraceEvent(-0.0, "yuki", "start", "talk"),  # equal to 0.0, printed apart
    TraceEvent(0.0, "yuki", "start", "talk", "g0", {"verb": "gesture", "volume": 5.0}),
    TraceEvent(0.0014999997, "ken", "phase", "t", "g1", {"phase": "stroke", "tn": 0.25}),
    TraceEvent(0.0014999997, "ken", "phase", "t", "g1", {"index": 2, "cut": True}),
    TraceEvent(0.5, "ken", "x", None, None, {"event": "override", "n": None}),  # own key
    TraceEvent(0.5, "ken", "x", None, None, {"time": 9.0, "v": np.float64(0.125)}),
    TraceEvent(1.0, "ken", "speak", "t", "say\tit\n", {"text": "a\r\nb", "w": "\u3000"}),
    TraceEvent(1.0, "ken", "end", "t", "s", {"x": float("nan"), "y": -0.0005}),
    TraceEvent(float("nan"), "ken", "end"),
    TraceEvent(float("nan"), "ken", "end"),
    TraceEvent(2.0000005, "könig", "end", "t", "écrit", {"pw": "hunter2 hunter2"}),
]


@pytest.mark.parametrize("secrets", [frozenset(), frozenset({"hunter2", "ter"})])
def test_trace_rows_are_the_rows_of_the_masked_trace(secrets: frozenset[str]) -> None:
    timeline = _timeline(EVENTS, secrets)
    want = old_rows(mask_all(timeline.trace_json(), secrets))
    assert trace_rows(timeline, secrets) == want
    assert timeline_rows(mask_all(timeline.trace_json(), secrets)) == want
    # the cases are seen: -0.0 and 0.0, the double rounding of the time, own keys
    assert [r[0] for r in want[:5]] == ["0.000", "-0.000", "0.000", "0.002", "0.002"]
    assert want[5][4] == "override" and want[6][0] == "9.000"


def test_trace_rows_negative_control() -> None:
    timeline = _timeline(EVENTS)
    rows = trace_rows(timeline, ())
    # the unrounded time prints otherwise: the rows do go through round(time, 6)
    assert f"{EVENTS[3].time:.3f}" != rows[3][0]
    assert old_rows([{**e.to_json(), "time": e.time} for e in EVENTS]) != rows


def test_a_samples_rows_and_text_are_the_old_forms() -> None:
    sink = Sink()
    timeline = simulate(SAMPLES / "showroom.mpml", FrontOptions(()),
                        TimelineOptions(speech_library=None), sink)
    assert timeline is not None and len(timeline.events) > 50
    rows = trace_rows(timeline, timeline.secrets)
    assert rows == old_rows(mask_all(timeline.trace_json(), timeline.secrets))
    assert plain(rows, "timeline: 1 s") == old_plain(rows, "timeline: 1 s")
    assert tsv(rows) == old_tsv(rows)


CELLS = [
    ("0.000", "yuki", "talk", "", "start", ""),
    ("10.250", "ken", "t", "a.gesture(\"x\")", "phase", "phase=stroke"),
    ("1.000", "könig", "", "", "end", "w=\u3000"),  # trailing Unicode space: stripped
    ("2.000", "", "", "", "", ""),
    ("3.000", "a%sb", "%d", "%", "100%", "x=%(y)s"),
]
BROKEN = [
    ("1.000", "ken", "t", "say\tit", "speak", "text=a\r\nb"),
    ("1.000", "ken", "t\n", "", "speak", "x\t"),
]


@pytest.mark.parametrize("rows", [[], CELLS, CELLS + BROKEN, BROKEN[:1], [BROKEN[1]]])
def test_plain_and_tsv_are_the_cell_by_cell_forms(rows: list[tuple[str, ...]]) -> None:
    assert plain(rows, "timeline: 1 s") == old_plain(rows, "timeline: 1 s")
    assert tsv(rows) == old_tsv(rows)


def test_rows_of_another_length_take_the_cell_by_cell_form() -> None:
    # five cells and seven: as many tabs as six and six, one of them inside a cell
    rows = [("1.000", "ken", "t", "a\tb", "end"), ("2.0", "a", "b", "c", "d", "e", "f")]
    assert tsv(rows) == old_tsv(rows)
    long_rows = [(*CELLS[1], "more")]
    assert plain(long_rows, "t") == old_plain(long_rows, "t")


def test_plain_and_tsv_negative_control() -> None:
    rows = CELLS + BROKEN
    # the breaks in cells are seen: without the cleaning the text differs
    assert "\t" not in plain(rows, "t") and "\r" not in tsv(rows)
    assert tsv(rows) != "".join("\t".join(r) + "\n" for r in [COLUMNS, *rows])
    assert plain(rows, "t") != old_plain(rows[:-1], "t")
