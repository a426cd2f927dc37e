"""Line numbering, stated once for every reader and renderer: CR LF, LF and a lone CR
each end one line, as XML 1.0 normalises them (section 2.11), and nothing else does.

`str.splitlines()` also splits at VT, FF, FS, GS, RS, NEL, U+2028 and U+2029, and
libxml2 counts LF only; either way a diagnostic's line would name one line and show
another. Every line number and every source line shown comes from here.
"""

from __future__ import annotations

import re

LINE_END = re.compile(r"\r\n?|\n")
_LINE_END_BYTES = re.compile(rb"\r\n?|\n")


def split_lines(text: str) -> list[str]:
    """The lines of `text`, without their ends (a final line end adds no empty line).

    >>> split_lines("a\\r\\nb\\rc\\u2028d\\n")
    ['a', 'b', 'c\\u2028d']
    """
    lines = LINE_END.split(text)
    if lines and lines[-1] == "":
        lines.pop()
    return lines


def line_starts(text: str) -> list[int]:
    """The offset where each line begins (the first is 0).

    >>> line_starts("ab\\r\\ncd\\re")
    [0, 4, 7]
    """
    return [0, *(m.end() for m in LINE_END.finditer(text))]


def normalise_ends(data: bytes) -> bytes:
    """Every line end as LF, as an XML parser sees the text (libxml2 counts LF only).

    >>> normalise_ends(b"a\\r\\nb\\rc")
    b'a\\nb\\nc'
    """
    if b"\r" not in data:
        return data
    return _LINE_END_BYTES.sub(b"\n", data)


def line_column(data: bytes, offset: int) -> tuple[int, int]:
    """1-based line and column (in characters, undecodable bytes count one each) of a
    byte offset.

    >>> line_column(b"ab\\rc\\xffd", 5)
    (2, 3)
    """
    head = data[:offset]
    ends = list(_LINE_END_BYTES.finditer(head))
    start = ends[-1].end() if ends else 0
    return len(ends) + 1, len(head[start:].decode("utf-8", errors="replace")) + 1
