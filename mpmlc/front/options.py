"""The front stage's options, built by cli.py (frozen: no settings dictionaries)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class FrontOptions:
    resource_dirs: tuple[Path, ...] = ()
    fix_typography: bool = False
