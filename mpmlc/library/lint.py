"""`mpmlc lint-phases`: every LP rule of spec/library.md, run on a read library.

LP001 (schema), LP002 (footage unreadable), LP003 (joints) and LP041 (values) come from
the readers while the library is read; the rules below judge what was read. The order
of the rules is stated once, in rules.py's RULES (as sqlglot's optimizer states its own).
"""

from __future__ import annotations

from pathlib import Path

from mpmlc.diagnostics import Sink
from mpmlc.library.load import read_footage
from mpmlc.library.rules import run_rules


def lint_library(path: Path, sink: Sink) -> None:
    """Check one motion library file: every LP rule, findings into `sink`."""
    loaded = read_footage(path, sink)
    if loaded is not None:
        run_rules(loaded, sink)
