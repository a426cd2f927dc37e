"""The front stage's options, built by cli.py (frozen: no settings dictionaries)."""

from __future__ import annotations

from pathlib import Path

from mpmlc.records import dataclass


@dataclass(frozen=True)
class FrontOptions:
    resource_dirs: tuple[Path, ...] = ()
    fix_typography: bool = False
