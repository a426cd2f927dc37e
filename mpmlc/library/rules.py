"""The LP rules in their order, stated once (as sqlglot's optimizer states its RULES), and
the runner shared by `lint-phases` (every rule) and `load_library` (the structural ones).
"""

from __future__ import annotations

from collections.abc import Callable

from mpmlc.diagnostics import Sink, codes
from mpmlc.library.rules_contact import check_hand_inside
from mpmlc.library.rules_human import check_hinges, check_speed, check_still_body, check_twist
from mpmlc.library.rules_motion import (
    check_hold_still,
    check_joint_sets,
    check_loop_seam,
    check_rest_ends,
    check_sign_flips,
)
from mpmlc.library.rules_structure import (
    check_boundaries,
    check_expression_holes,
    check_phase_count,
    check_positions,
    check_same_positions,
    check_vital_entry_exit,
)
from mpmlc.library.types import LoadedLibrary

Rule = Callable[[LoadedLibrary, Sink], None]

# (codes a rule may emit, rule); the structural ones first, as load_library runs them too
RULES: tuple[tuple[tuple[str, ...], Rule], ...] = (
    ((codes.BOUNDARY_COUNT, codes.BOUNDARY_ORDER, codes.SHORT_PHASE), check_boundaries),
    ((codes.TOO_FEW_PHASES,), check_phase_count),
    ((codes.BAD_POSITION,), check_positions),
    ((codes.SAME_POSITION,), check_same_positions),
    ((codes.EXPRESSION_HOLE,), check_expression_holes),
    ((codes.VITAL_ENTRY_EXIT,), check_vital_entry_exit),
    ((codes.HOLD_NOT_STILL,), check_hold_still),
    ((codes.JOINT_SETS_DIFFER,), check_joint_sets),
    ((codes.NOT_FROM_REST,), check_rest_ends),
    ((codes.LOOP_SEAM,), check_loop_seam),
    ((codes.SIGN_FLIP,), check_sign_flips),
    ((codes.TOO_FAST,), check_speed),
    ((codes.TWIST_RANGE,), check_twist),
    ((codes.OFF_HINGE,), check_hinges),
    ((codes.STILL_BODY,), check_still_body),
    ((codes.HAND_INSIDE,), check_hand_inside),
)


def run_rules(loaded: LoadedLibrary, sink: Sink, only: tuple[str, ...] | None = None) -> None:
    """Run the rules (those that may emit a code in `only`, when given)."""
    for emitted, rule in RULES:
        if only is None or set(emitted) & set(only):
            local = Sink()
            rule(loaded, local)
            sink.extend([d for d in local.diagnostics if only is None or d.code in only])
