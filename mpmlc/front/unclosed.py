"""Where a missing end tag belongs (X103), so that one round of fixing is enough.

libxml2 notices a missing `</Task>` only at the next end tag that does not match, often
far below (`</Body>`), and "write </Task> first" there leads to a second error ("<Task>
is not allowed here") at the place the end tag belonged. The first child the unclosed
element cannot hold (by the schema's nesting) is that place: the end tag goes before it.
"""

from __future__ import annotations

import re
from dataclasses import replace

from mpmlc.diagnostics import Diagnostic
from mpmlc.front.source import Source

_MARKUP = re.compile(r"<!--.*?-->|<!\[CDATA\[.*?\]\]>|<\?.*?\?>|<!.*?>"
                     r"|<(/?)([A-Za-z_][\w.:-]*)(?:\s[^<>]*?)?(/?)>", re.DOTALL)
_MISMATCH = re.compile(r"</(\S+)> closes <(\S+)>, which was opened on line (\d+)")


def _start_of(source: Source, name: str, line: int, before: int) -> int | None:
    """The offset just after the last start tag <name> on `line` before `before`."""
    found = None
    for m in _MARKUP.finditer(source.text, 0, before):
        if m.group(2) == name and not m.group(1) and not m.group(3) \
                and source.position(m.start())[0] == line:
            found = m.end()
    return found


def misplaced_child(text: str, start: int, end: int, allowed: frozenset[str]) -> int | None:
    """The offset of the first direct child between start and end whose name is not in
    `allowed`, or None.

    >>> misplaced_child("<A/><B><A/></B><C/>", 0, 19, frozenset({"A", "B"}))
    15
    """
    depth = 0
    for m in _MARKUP.finditer(text, start, end):
        closing, name, empty = m.group(1), m.group(2), m.group(3)
        if name is None:
            continue
        if closing:
            depth -= 1
            if depth < 0:
                return None
        elif depth == 0 and name not in allowed:
            return m.start()
        elif not empty:
            depth += 1
    return None


def relocate(d: Diagnostic, text: str, children: dict[str, frozenset[str]]) -> Diagnostic:
    """An X103 'tag mismatch' moved to where the end tag belongs, when that is earlier."""
    m = _MISMATCH.search(d.message)
    if not m or m.group(2) not in children or d.span is None or not d.span.line:
        return d
    source = Source(d.span.file, text)
    lines = text.splitlines(keepends=True)
    offset = sum(len(t) for t in lines[:d.span.line - 1]) + d.span.column - 1
    closer, name, line = m.group(1), m.group(2), int(m.group(3))
    opened = _start_of(source, name, line, offset)
    if opened is None:
        return d
    place = misplaced_child(source.text, opened, offset, children[name])
    if place is None:
        return d
    child = _MARKUP.match(source.text, place)
    child_name = child.group(2) if child else "?"
    at_line = source.position(place)[0]
    return replace(d, message=f"the XML is not well-formed: <{name}>, opened on line {line}, "
                   f"is not closed before <{child_name}> on line {at_line}, which it cannot "
                   f"hold (the parser noticed at </{closer}>)",
                   span=source.span(place, place + 1 + len(child_name)),
                   hint=f"write </{name}> here, before <{child_name}>")
