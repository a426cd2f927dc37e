"""The bake stage's options, built by cli.py (frozen: no settings dictionaries)."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import field
from pathlib import Path

from mpmlc.records import dataclass
from mpmlc.timeline.options import TimelineOptions

Progress = Callable[[float], None]  # called with the fraction done, 0..1


@dataclass(frozen=True)
class BakeOptions:
    output: Path
    fps: float = 30.0
    tolerance: float = 0.0  # radians; 0 keeps every key
    trace: Path | None = None
    captions: Path | None = None
    secondary: bool = True
    timeline: TimelineOptions = field(default_factory=TimelineOptions)
    strict: bool = False  # --strict: a warning fails the bake before anything is written
    audio: Path | None = None  # the WAV; None: `<output stem>.wav` when the document speaks
    no_audio: bool = False
    entity: str | None = None  # --entity: bake this agent only (a .vrma holds one)
