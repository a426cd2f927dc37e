"""The ``--trace`` JSON: the timeline's trace events plus what a reader needs around them.

``events`` is exactly `Timeline.trace_json()` (what ``mpmlc simulate --format json``
prints); around it: the mpmlc version, duration, frame rate and the entities.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from itertools import chain
from typing import Any

from mpmlc.timeline.types import Timeline


def trace_document(timeline: Timeline, fps: float, version: str) -> dict[str, Any]:
    """The trace as a JSON-ready dict (also stored in the glTF scene's extras)."""
    return {
        "generator": f"mpmlc {version}",
        "duration": round(float(timeline.duration), 6),
        "fps": float(fps),
        "synthesiser": timeline.synthesiser,
        "entities": [t.entity.name for t in timeline.tracks],
        "props": [e.name for e in timeline.static_entities],
        "events": timeline.trace_json(),
    }


def trace_bytes(timeline: Timeline, fps: float, version: str,
                secrets: Iterable[str] = ()) -> bytes:
    """The trace file's bytes: indented JSON, one trailing newline, stable key order;
    password-like values (``secrets``) masked (mpmlc/diagnostics/core.py)."""
    from mpmlc.diagnostics.core import mask_all

    text = indented_json(mask_all(trace_document(timeline, fps, version), secrets))
    return (text + "\n").encode("utf-8")


def _indented(value: Any) -> str:
    return json.dumps(value, indent=2, ensure_ascii=False, allow_nan=False)


# json.dumps with an indent runs the pure-Python encoder (65 ms for the 4,934 events of
# a 10-minute presentation); without one, the C encoder. An event is a flat dict, so the
# C encoder with the indented form's separators between its items writes the indented
# text but for the line breaks at its braces, which are put in afterwards: in JSON text
# a line break is never inside a string (it is escaped), so ",\n" is only ever a
# separator, and "},\n      {" only ever the one between two events.
_SCALARS = frozenset((str, int, float, bool, type(None)))
_ITEM = ",\n      "  # between the items of an event: the indent of depth 3
_FLAT = json.JSONEncoder(ensure_ascii=False, allow_nan=False, separators=(_ITEM, ": "))
_TAIL = '"events": []\n}'


def _flat_events(events: Any) -> bool:
    """Whether the fast form applies: a non-empty list of non-empty dicts of scalars."""
    if type(events) is not list or not events:
        return False
    try:
        types = set(map(type, chain.from_iterable(map(dict.values, events))))
    except TypeError:  # not a dict
        return False
    return types <= _SCALARS and all(events)


def indented_json(document: dict[str, Any]) -> str:
    """``json.dumps(document, indent=2, ensure_ascii=False, allow_nan=False)``, the same
    text, faster for the trace's shape: its ``events`` last, a list of flat dicts.

    >>> doc = {"fps": 30.0, "events": [{"time": 0.5, "text": "a {b}"}, {"time": 1.0}]}
    >>> indented_json(doc) == json.dumps(doc, indent=2, ensure_ascii=False)
    True
    """
    events = document.get("events")
    if not document or next(reversed(document)) != "events" or not _flat_events(events):
        return _indented(document)
    head = _indented({**document, "events": []})
    try:
        flat = _FLAT.encode(events)
    except ValueError:  # NaN or infinity: the ordinary encoder's own error
        return _indented(document)
    if not head.endswith(_TAIL):  # not reached: "events" is the last key
        return _indented(document)
    body = flat[2:-2].replace("}" + _ITEM + "{", "\n    },\n    {\n      ")
    return f"{head[:-len(_TAIL)]}\"events\": [\n    {{\n      {body}\n    }}\n  ]\n}}"
