"""How diagnostics are shown: the choices of the common options, and which diagnostics
they let through. cli.py builds a `Report` once and renders what `visible` keeps."""

from __future__ import annotations

import os
from collections.abc import Sequence

from mpmlc.diagnostics import codes
from mpmlc.diagnostics.core import Diagnostic, Severity
from mpmlc.records import dataclass


@dataclass(frozen=True)
class Report:
    """How diagnostics are shown: built once from the common options."""

    format: str = "text"
    strict: bool = False
    max_errors: int = 0  # 0 = no limit
    quiet: bool = False
    verbose: bool = False
    color: bool = True
    debug: bool = False


def make_report(fmt: str, strict: bool, max_errors: int, quiet: bool, verbose: bool,
                no_color: bool, debug: bool) -> Report:
    """The Report of the common options (NO_COLOR in the environment is --no-color)."""
    color = not no_color and "NO_COLOR" not in os.environ
    return Report(fmt, strict, max_errors, quiet, verbose, color, debug)


def visible(report: Report, diagnostics: Sequence[Diagnostic]) -> list[Diagnostic]:
    """Errors always; warnings unless --quiet; notes with --verbose (and the ones in
    codes.ALWAYS_SHOWN) unless --quiet; at most --max-errors errors."""
    shown = [d for d in diagnostics
             if d.severity is Severity.ERROR
             or (d.severity is Severity.WARNING and not report.quiet)
             or (d.severity is Severity.NOTE and (report.verbose or d.code in codes.ALWAYS_SHOWN)
                 and not report.quiet)]
    if report.max_errors:
        limited, errors = [], 0
        for d in shown:
            if d.severity is Severity.ERROR:
                errors += 1
                if errors > report.max_errors:
                    break
            limited.append(d)
        shown = limited
    return shown
