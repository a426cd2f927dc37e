"""`mpmlc lint-phases`: every LP rule of docs/library.md, run on a read library.

LP001 (schema), LP002 (footage unreadable), LP003 (joints) and LP041 (values) come from
the readers while the library is read; the rules below judge what was read. The order
of the rules is stated once, in RULES (as sqlglot's optimizer states its own).
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from mpmlc.diagnostics import Sink
from mpmlc.library.load import LoadedLibrary, read_footage
from mpmlc.library.rules_motion import (check_hold_still, check_joint_sets, check_loop_seam,
                                        check_rest_ends, check_sign_flips)
from mpmlc.library.rules_structure import (check_boundaries, check_expression_holes,
                                           check_phase_count, check_positions,
                                           check_same_positions, check_vital_entry_exit)

Rule = Callable[[LoadedLibrary, Sink], None]

# (codes a rule may emit, rule); the structural ones first, as load_library runs them too
RULES: tuple[tuple[tuple[str, ...], Rule], ...] = (
    (("LP010", "LP011", "LP012"), check_boundaries),
    (("LP013",), check_phase_count),
    (("LP020",), check_positions),
    (("LP021",), check_same_positions),
    (("LP022",), check_expression_holes),
    (("LP031",), check_vital_entry_exit),
    (("LP030",), check_hold_still),
    (("LP032",), check_joint_sets),
    (("LP033",), check_rest_ends),
    (("LP040",), check_loop_seam),
    (("LP050",), check_sign_flips),
)


def run_rules(loaded: LoadedLibrary, sink: Sink, only: tuple[str, ...] | None = None) -> None:
    """Run the rules (those that may emit a code in `only`, when given)."""
    for codes, rule in RULES:
        if only is None or set(codes) & set(only):
            local = Sink()
            rule(loaded, local)
            sink.extend([d for d in local.diagnostics if only is None or d.code in only])


def lint_library(path: Path, sink: Sink) -> None:
    """Check one motion library file: every LP rule, findings into `sink`."""
    loaded = read_footage(path, sink)
    if loaded is not None:
        run_rules(loaded, sink)
