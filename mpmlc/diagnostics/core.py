"""Diagnostics as values: a span in a file, a diagnostic, and the sink stages write to.

Stages never print or raise for bad input; they add diagnostics to a `Sink` and go on
where they can. Only the CLI renders them (mypy's Errors -> ErrorInfo -> formatter).
"""

from __future__ import annotations

from collections.abc import Iterable
from dataclasses import field
from enum import Enum
from typing import Any

from mpmlc.diagnostics.codes import CODES, Code
from mpmlc.records import dataclass


class Severity(str, Enum):
    ERROR = "error"
    WARNING = "warning"
    NOTE = "note"


@dataclass(frozen=True, order=True)
class Span:
    """A region of a source file. Lines and columns are 1-based; the end is exclusive.

    A span with line 0 covers the whole file (used when no position is known).
    """

    file: str
    line: int = 0
    column: int = 0
    end_line: int = 0
    end_column: int = 0

    @staticmethod
    def at(file: str, line: int, column: int = 1, length: int = 1) -> Span:
        """A span of `length` characters on one line.

        >>> Span.at("a.mpml", 3, 5, 2)
        Span(file='a.mpml', line=3, column=5, end_line=3, end_column=7)
        """
        return Span(file, line, column, line, column + max(length, 1))

    def shifted(self, line: int, column: int, length: int) -> Span:
        """A span inside the text that starts at this span (same file)."""
        return Span.at(self.file, line, column, length)


@dataclass(frozen=True)
class Diagnostic:
    """One finding: a stable code, a severity, a message, where, and how to fix it."""

    code: str
    severity: Severity
    message: str
    span: Span | None = None
    hint: str | None = None

    @property
    def slug(self) -> str:
        return CODES[self.code].slug

    def sort_key(self) -> tuple[str, int, int, str]:
        s = self.span
        return (s.file if s else "", s.line if s else 0, s.column if s else 0, self.code)


@dataclass
class Sink:
    """Collects diagnostics from every stage, in the order they were found.

    `redact` holds secret strings (password-like properties) that must never reach any
    output: messages and hints that contain one get it replaced by '***'.
    """

    diagnostics: list[Diagnostic] = field(default_factory=list)
    redact: set[str] = field(default_factory=set)

    def add(
        self,
        code: Code,
        message: str,
        span: Span | None = None,
        hint: str | None = None,
        severity: Severity | None = None,
    ) -> Diagnostic:
        """Record a diagnostic; the severity defaults to the code's registered one."""
        if CODES.get(code) is not code:
            raise KeyError(f"unregistered diagnostic code {code!r}")  # a bug, not bad input
        for secret in self.redact:
            if secret:
                message = message.replace(secret, "***")
                hint = hint.replace(secret, "***") if hint else hint
        diag = Diagnostic(code, severity or Severity(code.severity), message, span, hint)
        self.diagnostics.append(diag)
        return diag

    def error(self, code: Code, message: str, span: Span | None = None,
              hint: str | None = None) -> Diagnostic:
        return self.add(code, message, span, hint, Severity.ERROR)

    def warning(self, code: Code, message: str, span: Span | None = None,
                hint: str | None = None) -> Diagnostic:
        return self.add(code, message, span, hint, Severity.WARNING)

    def note(self, code: Code, message: str, span: Span | None = None,
             hint: str | None = None) -> Diagnostic:
        return self.add(code, message, span, hint, Severity.NOTE)

    def extend(self, diagnostics: list[Diagnostic]) -> None:
        self.diagnostics.extend(diagnostics)

    @property
    def errors(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity is Severity.ERROR]

    @property
    def warnings(self) -> list[Diagnostic]:
        return [d for d in self.diagnostics if d.severity is Severity.WARNING]

    @property
    def has_errors(self) -> bool:
        return any(d.severity is Severity.ERROR for d in self.diagnostics)

    def codes(self) -> list[str]:
        return [d.code for d in self.diagnostics]


# --- secrets in outputs -------------------------------------------------------------
# A password-like Property's value (front/build.py, ``is_secret``) is masked wherever it
# appears in what mpmlc writes or prints, even inside a speak or write text
# (docs/security.md): as many ``*`` as it has characters, so layouts do not shift.


def ordered(secrets: Iterable[str]) -> tuple[str, ...]:
    """Non-empty secrets, longest first (so one inside another is masked whole)."""
    return tuple(sorted({s for s in secrets if s}, key=len, reverse=True))


def mask(text: str, secrets: Iterable[str]) -> str:
    """``text`` with every secret replaced by asterisks.

    >>> mask('speak("my pin is 4711")', ["4711"])
    'speak("my pin is ****")'
    """
    for secret in ordered(secrets):
        text = text.replace(secret, "*" * len(secret))
    return text


def mask_all(value: Any, secrets: Iterable[str]) -> Any:
    """A JSON-like value (dicts, lists, strings, numbers) with every string masked.

    >>> mask_all({"text": "pw 4711", "n": [1, "4711"]}, ["4711"])
    {'text': 'pw ****', 'n': [1, '****']}
    """
    found = ordered(secrets)
    if not found:
        return value

    def walk(v: Any) -> Any:
        if isinstance(v, str):
            return mask(v, found)
        if isinstance(v, dict):
            return {walk(k): walk(x) for k, x in v.items()}
        if isinstance(v, (list, tuple)):
            return type(v)(walk(x) for x in v)
        return v
    return walk(value)
