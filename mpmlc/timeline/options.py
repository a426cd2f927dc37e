"""The timeline stage's options, built by cli.py (frozen: no settings dictionaries)."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class TimelineOptions:
    events: tuple[tuple[str, float], ...] = ()  # (perception, seconds) from outside
    max_duration: float = 3600.0
