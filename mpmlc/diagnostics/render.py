"""Render diagnostics once, at the end: text (with source line and caret), JSON, SARIF.

Renderers return strings, or styled segments for the text form, so that only cli.py
touches rich. Secrets (password-like properties) are masked in source lines too.
"""

from __future__ import annotations

import json
from collections.abc import Iterable, Sequence
from pathlib import Path

from mpmlc import __version__
from mpmlc.diagnostics.codes import CODES
from mpmlc.diagnostics.core import Diagnostic, Severity
from mpmlc.diagnostics.lines import split_lines

Styled = list[tuple[str, str]]  # (text, style name: "" plain, or error/warning/note/code/...)

_MAX_SOURCE_LINE = 200  # long lines are cut around the span
_CONTROLS = {c: "\ufffd" for c in (*range(0x20), 0x7f) if c != 0x09}


class SourceCache:
    """Reads source lines on demand for the caret display, tolerant of any bytes."""

    def __init__(self, secrets: Iterable[str] = ()) -> None:
        self._lines: dict[str, list[str] | None] = {}
        # a secret as written in XML may be escaped: mask those spellings too
        forms = set()
        for secret in (s for s in secrets if s):
            amp = secret.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")
            forms |= {secret, amp, amp.replace('"', "&quot;"),
                      amp.replace('"', "&quot;").replace("'", "&apos;")}
        self._secrets = sorted(forms, key=len, reverse=True)

    def line(self, file: str, number: int) -> str | None:
        if file not in self._lines:
            try:
                with open(file, "rb") as handle:
                    data = handle.read(8 * 1024 * 1024)
                self._lines[file] = split_lines(data.decode("utf-8", errors="replace"))
            except OSError:
                self._lines[file] = None
        lines = self._lines[file]
        if not lines or not 1 <= number <= len(lines):
            return None
        # control characters (a binary file given as a document) would upset the
        # terminal; each becomes one visible character, so the caret stays aligned
        text = lines[number - 1].expandtabs(1).translate(_CONTROLS)
        for secret in self._secrets:
            text = text.replace(secret, "*" * len(secret))
        return text


def _location(d: Diagnostic) -> str:
    s = d.span
    if s is None:
        return "mpmlc"
    if s.line <= 0:
        return s.file
    return f"{s.file}:{s.line}:{s.column}"


def render_text(diagnostics: Sequence[Diagnostic], sources: SourceCache) -> list[Styled]:
    """One styled block per diagnostic: header, source line, caret, hint."""
    blocks: list[Styled] = []
    for d in diagnostics:
        sev = d.severity.value
        block: Styled = [(f"{_location(d)}: ", "location"), (f"{sev}[{d.code}]", sev),
                         (f": {d.message}\n", "")]
        s = d.span
        text = sources.line(s.file, s.line) if s and s.line > 0 else None
        if s is not None and text is not None:
            start = max(s.column, 1) - 1
            width = (s.end_column - s.column) if s.end_line == s.line else len(text) - start
            width = max(1, min(width, max(len(text) - start, 1)))
            offset = 0
            if len(text) > _MAX_SOURCE_LINE:  # show a window around the span
                offset = max(0, start - 40)
                text = ("..." if offset else "") + text[offset:offset + _MAX_SOURCE_LINE]
                start = start - offset + (3 if offset else 0)
                width = min(width, _MAX_SOURCE_LINE)
            gutter = f"{s.line:>5} | "
            block.append((gutter, "gutter"))
            block.append((text + "\n", ""))
            block.append((" " * (len(gutter) - 2) + "| ", "gutter"))
            block.append((" " * start + "^" * width + "\n", sev))
        if d.hint:
            block.append(("  hint: ", "hint"))
            block.append((d.hint + "\n", ""))
        blocks.append(block)
    return blocks


def plain(blocks: Sequence[Styled]) -> str:
    return "".join(text for block in blocks for text, _ in block)


def summary(diagnostics: Sequence[Diagnostic]) -> str:
    errors = sum(d.severity is Severity.ERROR for d in diagnostics)
    warnings = sum(d.severity is Severity.WARNING for d in diagnostics)
    return f"{errors} error{'s' * (errors != 1)}, {warnings} warning{'s' * (warnings != 1)}"


def _span_json(d: Diagnostic) -> dict[str, object] | None:
    s = d.span
    if s is None:
        return None
    return {"file": s.file, "line": s.line, "column": s.column,
            "end_line": s.end_line, "end_column": s.end_column}


def render_json(diagnostics: Sequence[Diagnostic]) -> str:
    """One JSON array: code, slug, severity, message, span, hint per diagnostic."""
    rows = [{"code": d.code, "slug": d.slug, "severity": d.severity.value,
             "message": d.message, "span": _span_json(d), "hint": d.hint}
            for d in diagnostics]
    return json.dumps(rows, indent=2, ensure_ascii=False)


_SARIF_LEVEL = {Severity.ERROR: "error", Severity.WARNING: "warning", Severity.NOTE: "note"}


def render_sarif(diagnostics: Sequence[Diagnostic]) -> str:
    """SARIF 2.1.0: one run, the codes used as rules, one result per diagnostic."""
    used = sorted({d.code for d in diagnostics})
    rules = [{"id": c, "name": CODES[c].slug,
              "shortDescription": {"text": CODES[c].summary},
              "defaultConfiguration": {"level": CODES[c].severity}} for c in used]
    results = []
    for d in diagnostics:
        result: dict[str, object] = {
            "ruleId": d.code, "ruleIndex": used.index(d.code),
            "level": _SARIF_LEVEL[d.severity],
            "message": {"text": d.message + (f" (hint: {d.hint})" if d.hint else "")},
        }
        if d.span is not None:
            file = Path(d.span.file)
            uri = file.as_uri() if file.is_absolute() else file.as_posix()
            physical: dict[str, object] = {"artifactLocation": {"uri": uri}}
            if d.span.line > 0:
                physical["region"] = {
                    "startLine": d.span.line, "startColumn": max(d.span.column, 1),
                    "endLine": max(d.span.end_line, d.span.line),
                    "endColumn": max(d.span.end_column, d.span.column + 1)}
            result["locations"] = [{"physicalLocation": physical}]
        results.append(result)
    log = {
        "$schema": "https://json.schemastore.org/sarif-2.1.0.json",
        "version": "2.1.0",
        "runs": [{"tool": {"driver": {"name": "mpmlc", "version": __version__,
                                      "rules": rules}},
                  "results": results}],
    }
    return json.dumps(log, indent=2, ensure_ascii=False)
