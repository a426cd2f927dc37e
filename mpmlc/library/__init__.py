"""The library stage: motion libraries and their footage (docs/library.md).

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
    """Read a library, its skeleton and all footage (see mpmlc/library/load.py), from
    the cache on disk when nothing changed (mpmlc/library/cache.py)."""
    from mpmlc.library.cache import lookup, store

    found = lookup(path)
    if found.library is not None:
        return found.library
    from mpmlc.library.load import load_library as _load

    before = len(sink.diagnostics)
    library = _load(path, sink)
    if library is not None and len(sink.diagnostics) == before:
        store(found, library)
    return library
