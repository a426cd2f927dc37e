"""The ``--trace`` JSON: the timeline's trace events plus what a reader needs around them.

``events`` is exactly `Timeline.trace_json()` (what ``mpmlc simulate --format json``
prints); around it: the mpmlc version, duration, frame rate and the entities.
"""

from __future__ import annotations

import json
from collections.abc import Iterable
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

    text = json.dumps(mask_all(trace_document(timeline, fps, version), secrets), indent=2,
                      ensure_ascii=False, allow_nan=False)
    return (text + "\n").encode("utf-8")
