"""The document's text and where things are in it: offsets to lines and columns.

lxml gives an element's line only, so the front end finds every start tag in the raw
text itself (in document order, skipping comments, CDATA and processing instructions)
and pairs them with lxml's elements. From that come exact columns for element names,
attribute values and the characters of an Action's call text.
"""

from __future__ import annotations

import re
from bisect import bisect_right
from itertools import accumulate

from mpmlc.diagnostics import Span
from mpmlc.diagnostics.lines import line_starts

# a start tag with its attributes; comments, CDATA and PIs are matched so they are skipped
_MARKUP = re.compile(
    r"<!--.*?-->|<!\[CDATA\[.*?\]\]>|<\?.*?\?>"
    r"|<([A-Za-z_][\w.:-]*)((?:\s+[^\s=/>]+\s*=\s*(?:\"[^\"]*\"|'[^']*'))*)\s*(/?)>",
    re.S)
_ATTRIBUTE = re.compile(r"([^\s=/>]+)\s*=\s*(\"([^\"]*)\"|'([^']*)')")
_ATTRIBUTE_RUN = re.compile(r"(\s+)([^\s=/>]+)(\s*=\s*)(?:\"([^\"]*)\"|'([^']*)')")
_ENTITY = re.compile(r"&(#x[0-9A-Fa-f]+|#[0-9]+|lt|gt|amp|quot|apos);")
_PREDEFINED = {"lt": "<", "gt": ">", "amp": "&", "quot": '"', "apos": "'"}


_new = object.__new__


def fast_span(file: str, line: int, column: int, end_line: int, end_column: int) -> Span:
    """`Span(file, line, column, end_line, end_column)` without the frozen dataclass's
    `__init__`, which costs three times as much; a 6 MB document makes half a million
    spans and must validate in under 2 s. The result equals the ordinary one.

    >>> fast_span("f", 1, 2, 1, 3) == Span("f", 1, 2, 1, 3)
    True
    """
    span = _new(Span)
    d = span.__dict__
    d["file"], d["line"], d["column"], d["end_line"], d["end_column"] = (
        file, line, column, end_line, end_column)
    return span


class Tag:
    """A start tag found in the raw text: where it begins and where its content starts.

    Its attributes are scanned only when asked for (most tags are never asked).
    """

    __slots__ = ("_attributes", "_base", "_text", "empty", "end", "name", "start")

    def __init__(self, name: str, start: int, end: int, empty: bool, text: str,
                 base: int) -> None:
        self.name, self.start, self.end, self.empty = name, start, end, empty
        self._text, self._base = text, base
        self._attributes: dict[str, tuple[int, int]] | None = None

    @property
    def attributes(self) -> dict[str, tuple[int, int]]:
        """Attribute name -> (value start, value end) offsets in the document text."""
        if self._attributes is None:
            self._attributes = self._tiled() or self._scanned()
        return self._attributes

    def _scanned(self) -> dict[str, tuple[int, int]]:
        found = {}
        for a in _ATTRIBUTE.finditer(self._text):
            group = 3 if a.group(3) is not None else 4
            found[a.group(1)] = (self._base + a.start(group), self._base + a.end(group))
        return found

    def _tiled(self) -> dict[str, tuple[int, int]] | None:
        """`_scanned` from the lengths of findall's pieces (no match object per
        attribute), when the attributes tile the text as _MARKUP matched them (white
        space, name, =, quoted value; every tag's are); else None."""
        found = {}
        at = self._base
        for space, name, equals, double, single in _ATTRIBUTE_RUN.findall(self._text):
            value = double or single
            at += len(space) + len(name) + len(equals) + 1
            found[name] = (at, at + len(value))
            at += len(value) + 1
        if at - self._base != len(self._text) or not found:
            return None
        return found

    def written(self, attributes: str) -> bool:
        """Whether the tag's attributes are exactly `attributes` as written (from the
        first white space after the name to the last quote): then each value's offset
        is where `attributes` has it, without a scan.

        >>> tag = Source("f", '<A id="a" start="b">').tags()[0]
        >>> tag.written(' id="a" start="b"'), tag.written(' id="a"')
        (True, False)
        """
        return self._text == attributes

    def offset(self, index: int) -> int:
        """The document offset of character `index` of the attributes' text."""
        return self._base + index

    def name_start(self, attribute: str) -> int | None:
        """The offset of an attribute's name (for 'no such attribute' messages)."""
        m = re.search(r"(?<![\w.:-])" + re.escape(attribute) + r"\s*=", self._text)
        return self._base + m.start() if m else None


class Source:
    """A decoded document: its text, its file name, and offset <-> line/column."""

    def __init__(self, file: str, text: str) -> None:
        self.file = file
        self.text = text
        self._has_cr = "\r" in text  # CR LF or CR: both end a line (diagnostics.lines)
        if self._has_cr:
            self._starts = line_starts(text)
        else:  # the same starts from the line lengths, in a third of the time (6 MB: 50 ms)
            self._starts = [0, *accumulate(len(line) + 1 for line in text.split("\n"))]
            self._starts.pop()  # the "start" one past the end

    def position(self, offset: int) -> tuple[int, int]:
        """1-based line and column (in characters) of an offset.

        >>> Source("f", "ab\\ncd").position(4)
        (2, 2)
        """
        line = bisect_right(self._starts, offset)
        return line, offset - self._starts[line - 1] + 1

    def on_one_line(self, start: int, end: int) -> bool:
        """Whether text[start:end] holds no line end (LF, CR LF or a lone CR).

        >>> [Source("f", t).on_one_line(0, 3) for t in ("a b", "a\\nb", "a\\rb")]
        [True, False, False]
        """
        text = self.text
        return text.find("\n", start, end) < 0 and not (
            self._has_cr and text.find("\r", start, end) >= 0)

    def span(self, start: int, end: int | None = None) -> Span:
        """The span of text[start:end] (one character when end is None)."""
        starts = self._starts
        line = bisect_right(starts, start)
        column = start - starts[line - 1] + 1
        if end is None or end <= start:
            return fast_span(self.file, line, column, line, column + 1)
        if line >= len(starts) or end < starts[line]:  # the same line: no second search
            return fast_span(self.file, line, column, line, column + end - start)
        end_line, end_column = self.position(end)
        return Span(self.file, line, column, end_line, end_column)

    def line_text(self, line: int) -> str:
        if not 1 <= line <= len(self._starts):
            return ""
        start = self._starts[line - 1]
        end = self._starts[line] if line < len(self._starts) else len(self.text)
        return self.text[start:end].rstrip("\r\n")

    def tags(self) -> list[Tag]:
        """Every start tag in document order (the order of lxml's element iteration)."""
        found = []
        for m in _MARKUP.finditer(self.text):
            name, attributes, empty = m.groups()
            if name is not None:
                found.append(Tag(name, m.start(), m.end(), bool(empty), attributes,
                                 m.start(2)))
        return found


class TextMap:
    """An element's character content, decoded, with the raw offset of each character.

    Entity and character references, CDATA sections, comments and CR LF line ends make
    the decoded text differ from the raw one; then `offsets` maps each decoded
    character to its raw offset, else the text is the raw slice starting at `base`.
    """

    def __init__(self, text: str, base: int, offsets: list[int] | None = None) -> None:
        self.text = text
        self.base = base
        self.offsets = offsets

    def raw(self, index: int) -> int:
        """The raw offset of decoded character `index` (one past the end is allowed)."""
        if self.offsets is None:
            return self.base + index
        if index < len(self.offsets):
            return self.offsets[index]
        return self.offsets[-1] + 1 if self.offsets else self.base

    @staticmethod
    def content(text: str, start: int) -> TextMap:
        """Decode the character content that begins at raw offset `start`.

        >>> m = TextMap.content("<a>x &amp; y</a>", 3)
        >>> m.text, m.raw(2), m.raw(4)
        ('x & y', 5, 11)
        """
        end = text.find("<", start)
        end = len(text) if end < 0 else end
        chunk = text[start:end]
        if "&" not in chunk and "\r" not in chunk and not text.startswith("<!", end):
            return TextMap(chunk, start)
        chars: list[str] = []
        offsets: list[int] = []
        i = start
        n = len(text)
        while i < n:
            c = text[i]
            if c == "<":
                if text.startswith("<!--", i):
                    close = text.find("-->", i + 4)
                    i = n if close < 0 else close + 3
                    continue
                if text.startswith("<![CDATA[", i):
                    close = text.find("]]>", i + 9)
                    close = n if close < 0 else close
                    for j in range(i + 9, close):
                        chars.append(text[j])
                        offsets.append(j)
                    i = close + 3
                    continue
                break
            if c == "&":
                m = _ENTITY.match(text, i)
                if m:
                    ref = m.group(1)
                    if ref.startswith("#x"):
                        value = chr(int(ref[2:], 16))
                    elif ref.startswith("#"):
                        value = chr(int(ref[1:]))
                    else:
                        value = _PREDEFINED[ref]
                    chars.append(value)
                    offsets.append(i)
                    i = m.end()
                    continue
            if c == "\r":
                chars.append("\n")
                offsets.append(i)
                i += 2 if text.startswith("\r\n", i) else 1
                continue
            chars.append(c)
            offsets.append(i)
            i += 1
        return TextMap("".join(chars), start, offsets)
