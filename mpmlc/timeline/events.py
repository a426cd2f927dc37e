"""Outside events, `--event NAME@SECONDS` and `--events FILE` (one a line), read into the
(perception, seconds) pairs of TimelineOptions."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.diagnostics.lines import split_lines

if TYPE_CHECKING:
    from mpmlc.timeline.options import TimelineOptions


def parse_event(text: str) -> tuple[str, float] | None:
    """NAME@SECONDS as (name, seconds), or None when it is not one (seconds >= 0).

    >>> parse_event("user_waves@6.5"), parse_event("x@-1"), parse_event("@3")
    (('user_waves', 6.5), None, None)
    """
    name, sep, when = text.rpartition("@")
    if not sep or not name:
        return None
    try:
        seconds = float(when)
    except ValueError:
        return None
    if not math.isfinite(seconds) or seconds < 0:
        return None
    return name.strip(), seconds


def read_events_file(path: Path | None, sink: Sink) -> tuple[tuple[str, float], ...]:
    """One NAME@SECONDS a line; blank lines and '#' comments are skipped (T304 else)."""
    if path is None:
        return ()
    try:
        lines = split_lines(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError) as exc:
        sink.error(codes.BAD_EVENT, f"cannot read the events file: {exc.__class__.__name__}",
                   Span(str(path)))
        return ()
    events = []
    for number, line in enumerate(lines, 1):
        text = line.split("#", 1)[0].strip()
        if not text:
            continue
        parsed = parse_event(text)
        if parsed is None:
            sink.error(codes.BAD_EVENT,
                       f"'{text}' is not NAME@SECONDS", Span.at(str(path), number, 1,
                       len(line)), hint="for example: user_waves@12.5")
        else:
            events.append(parsed)
    return tuple(events)


def timeline_options(event: tuple[tuple[str, float], ...], events_file: Path | None,
                     max_duration: float, sink: Sink) -> TimelineOptions:
    """The command line's events (--event, then --events FILE, sorted by time), the
    duration limit and the eSpeak NG library (MPMLC_ESPEAK: a path, or "none")."""
    from mpmlc.timeline.options import TimelineOptions

    events = tuple(event) + read_events_file(events_file, sink)
    library = os.environ.get("MPMLC_ESPEAK", "libespeak-ng.so.1")
    return TimelineOptions(tuple(sorted(events, key=lambda e: e[1])), max_duration,
                           None if library.lower() == "none" else library)
