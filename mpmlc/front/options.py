"""The front stage's options, built by cli.py (frozen: no settings dictionaries)."""

from __future__ import annotations

from pathlib import Path

from mpmlc.records import dataclass


@dataclass(frozen=True)
class FrontOptions:
    """How the front end reads a document: resource folders, typography fixes."""

    resource_dirs: tuple[Path, ...] = ()
    fix_typography: bool = False
