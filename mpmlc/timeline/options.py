"""The timeline stage's options, built by cli.py (frozen: no settings dictionaries)."""

from __future__ import annotations

from mpmlc.records import dataclass


@dataclass(frozen=True)
class TimelineOptions:
    """The timeline stage's options: outside events, the duration limit, the speech library."""

    events: tuple[tuple[str, float], ...] = ()  # (perception, seconds) from outside
    max_duration: float = 3600.0
    # the eSpeak NG library to load; None: estimate speech timing, no audio
    speech_library: str | None = "libespeak-ng.so.1"
