"""`bake.trace.indented_json` is ``json.dumps(indent=2, ensure_ascii=False,
allow_nan=False)`` character for character: on a sample's trace document, on events
made to hit every escape and separator look-alike, and on every shape it hands back to
json.dumps."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mpmlc import __version__
from mpmlc.bake.trace import _flat_events, indented_json, trace_bytes, trace_document
from mpmlc.diagnostics import Sink
from mpmlc.diagnostics.core import mask_all
from mpmlc.front.options import FrontOptions
from mpmlc.pipeline import simulate
from mpmlc.timeline.options import TimelineOptions

SAMPLES = Path(__file__).resolve().parents[2] / "samples" / "presentations"


def dumps(value: Any) -> str:
    return json.dumps(value, indent=2, ensure_ascii=False, allow_nan=False)


def _doc(events: Any, **more: Any) -> dict[str, Any]:
    return {"generator": "mpmlc 0", "duration": 1.5, "fps": 30.0, "synthesiser": "",
            "entities": ["yuki", "ken"], "props": [], **more, "events": events}


TRICKY = [
    {"time": 0.0, "entity": "yuki", "task": None, "action": None, "event": "start"},
    {"time": 1e-07, "text": "},\n      {", "b": "}, {", "c": "{", "d": "}"},
    {"time": -0.0, "q": 'say "hi" \\ there', "u": "könig \u2028 \u00e9 \x00 \x1f \x7f"},
    {"time": 12345678901234567890, "t": True, "f": False, "n": None, "neg": -3},
    {"x": 0.1 + 0.2, "big": 1e300, "small": 5e-324, "e": "", "k": "]\n  }"},
    {"only": 1},
    {"text": "a\tb\r\nc", "emoji": "\U0001f600"},
]


@pytest.mark.parametrize("events", [TRICKY, TRICKY[:1], TRICKY[1:2], TRICKY * 3])
def test_flat_events_are_dumps(events: list[dict[str, Any]]) -> None:
    document = _doc(events)
    assert _flat_events(events)  # the fast form is the one compared
    assert indented_json(document) == dumps(document)


@pytest.mark.parametrize("document", [
    _doc([{1.5: "a", True: "b", None: "c", 2: "d"}]),  # keys of other types
    {"events": [{"a": 1}]},  # nothing before the events
])
def test_other_keys_are_dumps(document: dict[str, Any]) -> None:
    assert _flat_events(document["events"])
    assert indented_json(document) == dumps(document)


@pytest.mark.parametrize("document", [
    _doc([]),  # no events
    _doc([{"a": 1}, {}]),  # an empty event
    _doc([{"a": [1, 2]}]),  # a list in an event
    _doc([{"a": {"b": 1}}]),  # a dict in an event
    _doc([{"a": np.float64(0.5)}]),  # a float subclass
    _doc(({"a": 1},)),  # a tuple of events
    _doc([[1, 2]]),  # an event that is not a dict
    {**_doc([{"a": 1}]), "after": 1},  # events not last
    {},
])
def test_other_shapes_are_dumps(document: dict[str, Any]) -> None:
    assert indented_json(document) == dumps(document)


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_nan_is_refused_as_dumps_refuses_it(bad: float) -> None:
    document = _doc([{"time": 1.0}, {"time": bad}])
    with pytest.raises(ValueError) as ours:
        indented_json(document)
    with pytest.raises(ValueError) as theirs:
        dumps(document)
    assert str(ours.value) == str(theirs.value)


def test_a_samples_trace_is_dumps() -> None:
    sink = Sink()
    timeline = simulate(SAMPLES / "showroom.mpml", FrontOptions(()),
                        TimelineOptions(speech_library=None), sink)
    assert timeline is not None and len(timeline.events) > 50
    secrets = {"secret", "yuki"}  # masking goes first, as before
    document = mask_all(trace_document(timeline, 30.0, __version__), secrets)
    assert trace_bytes(timeline, 30.0, __version__, secrets) == \
        (dumps(document) + "\n").encode("utf-8")


def test_negative_control() -> None:
    document = _doc(TRICKY)
    # a one-space change in the indent is seen, and the fast form is what is compared
    assert indented_json(document) != dumps(document).replace('\n      "', '\n     "')
    assert indented_json(document) != json.dumps(document, ensure_ascii=False)
