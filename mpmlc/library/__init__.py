"""The library stage: motion libraries and their footage (spec/library.md).

`read_library_decl` is pure Python (validate uses it); `load_library` reads the skeleton
and every footage into numpy arrays and is imported only when called, so that importing
this package never loads numpy or pygltflib.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from mpmlc.diagnostics import Sink
from mpmlc.library.reader import read_library_decl

if TYPE_CHECKING:
    from mpmlc.library.types import Library

__all__ = ["load_library", "read_library_decl"]


def load_library(path: Path, sink: Sink) -> Library | None:
    """Read a library, its skeleton and all footage (see mpmlc/library/load.py)."""
    from mpmlc.library.load import load_library as _load

    return _load(path, sink)
