"""Typographic quotes and dashes where XML markup needs ASCII ones (language.md, section 1).

MPML3D examples published on the web were typeset by a page that turned `"` into `”`,
`″` or `“` and `--` into `–`. In an attribute delimiter or a comment delimiter that makes
the file not well-formed; `markup_spots` finds each such character so that the front end
can report one X104 per spot (instead of the parser's first complaint) and
`--fix-typography` can rewrite them.
"""

from __future__ import annotations

import re

from mpmlc.records import dataclass

DOUBLE_QUOTES = "“”„‟″〃＂"
SINGLE_QUOTES = "‘’‚‛′"
DASHES = "–—‒―"
TYPOGRAPHIC = DOUBLE_QUOTES + SINGLE_QUOTES + DASHES

_NAMES = {"“": "left double quotation mark", "”": "right double quotation mark",
          "„": "low double quotation mark", "‟": "reversed double quotation mark",
          "″": "double prime", "〃": "ditto mark", "＂": "fullwidth quotation mark",
          "‘": "left single quotation mark", "’": "right single quotation mark",
          "‚": "low single quotation mark", "‛": "reversed single quotation mark",
          "′": "prime", "–": "en dash", "—": "em dash", "‒": "figure dash",
          "―": "horizontal bar"}

_OPENER = re.compile(r"<!([-" + DASHES + r"]+)")
_CLOSER = re.compile(r"[-" + DASHES + r"]*[" + DASHES + r"][-" + DASHES + r"]*>|-->")
_AFTER_VALUE = re.compile(r"\s*(/?>|\s[A-Za-z_:][\w.:-]*\s*=)")
_ANY_QUOTE = "\"'" + DOUBLE_QUOTES + SINGLE_QUOTES


def describe(char: str) -> str:
    """A person's name for a typographic character, with its code point.

    >>> describe("”")
    "'”' (right double quotation mark, U+201D)"
    """
    return f"'{char}' ({_NAMES.get(char, 'typographic character')}, U+{ord(char):04X})"


def ascii_quote(char: str) -> str:
    return "'" if char in SINGLE_QUOTES else '"'


@dataclass(frozen=True)
class Spot:
    """A typographic character in markup: replace text[start:end] by `replacement`."""

    start: int
    end: int
    char: str
    replacement: str
    where: str  # "attribute" | "comment"
    silent: bool = False  # an ASCII hyphen rewritten with its run: fixed, not reported


def _comment_spots(text: str, opener: re.Match[str], spots: list[Spot]) -> int:
    """Spots of a comment whose opener is `opener`; returns the offset after the comment."""
    run_start = opener.start(1)
    typographic = [i for i in range(run_start, opener.end(1)) if text[i] in DASHES]
    for k, i in enumerate(typographic):
        # the whole opener run becomes "<!--": the first spot takes the replacement
        spots.append(Spot(i, i + 1, text[i], "--" if k == 0 else "", "comment"))
    if typographic:
        for i in range(run_start, opener.end(1)):
            if text[i] == "-":
                spots.append(Spot(i, i + 1, "-", "", "comment", silent=True))
    close = _CLOSER.search(text, opener.end())
    if close is None:
        return len(text)
    if close.group(0) != "-->":
        run = close.group(0)[:-1]
        first = True
        for i in range(close.start(), close.end() - 1):
            if text[i] in DASHES:
                spots.append(Spot(i, i + 1, text[i], "--" if first else "", "comment"))
                first = False
            elif run:
                spots.append(Spot(i, i + 1, "-", "", "comment", silent=True))
    return close.end()


def _tag_spots(text: str, i: int, spots: list[Spot]) -> int:
    """Spots in the attributes of the start tag at text[i] == '<'; returns where it ends."""
    n = len(text)
    i += 1
    while i < n and text[i] not in " \t\r\n/>":
        i += 1
    while i < n:
        while i < n and text[i] in " \t\r\n":
            i += 1
        if i >= n or text[i] in "/>" or text[i] == "<":
            return i
        while i < n and text[i] not in " \t\r\n=/>" + _ANY_QUOTE:
            i += 1
        while i < n and text[i] in " \t\r\n":
            i += 1
        if i >= n or text[i] != "=":
            return i
        i += 1
        while i < n and text[i] in " \t\r\n":
            i += 1
        if i >= n:
            return i
        q = text[i]
        if q in "\"'":
            close = text.find(q, i + 1)
            close = n if close < 0 else close
            j = i + 1
            while j < close:
                if text[j] in DOUBLE_QUOTES + SINGLE_QUOTES and _AFTER_VALUE.match(text, j + 1):
                    spots.append(Spot(j, j + 1, text[j], q, "attribute"))
                    close = j
                    break
                j += 1
            i = close + 1
        elif q in DOUBLE_QUOTES + SINGLE_QUOTES:
            spots.append(Spot(i, i + 1, q, ascii_quote(q), "attribute"))
            j = i + 1
            while j < n and text[j] not in _ANY_QUOTE and text[j] not in "<>\n":
                j += 1
            if j < n and text[j] in DOUBLE_QUOTES + SINGLE_QUOTES:
                spots.append(Spot(j, j + 1, text[j], ascii_quote(q), "attribute"))
            i = j + 1
        else:
            return i
    return i


def markup_spots(text: str) -> list[Spot]:
    """Typographic characters that break markup: attribute delimiters, comment delimiters.

    >>> [(s.char, s.replacement) for s in markup_spots('<a b=”x″/><!– c –>')]
    [('”', '"'), ('″', '"'), ('–', '--'), ('–', '--')]
    """
    spots: list[Spot] = []
    i = 0
    n = len(text)
    while True:
        i = text.find("<", i)
        if i < 0 or i >= n:
            break
        if text.startswith("<!--", i):
            close = _CLOSER.search(text, i + 4)
            if close is None:
                break
            if close.group(0) != "-->":
                fake = _OPENER.match(text, i)
                assert fake is not None
                i = _comment_spots(text, fake, spots)
            else:
                i = close.end()
        elif text.startswith("<![CDATA[", i):
            end = text.find("]]>", i)
            i = n if end < 0 else end + 3
        elif text.startswith("<?", i):
            end = text.find("?>", i)
            i = n if end < 0 else end + 2
        elif (opener := _OPENER.match(text, i)) is not None:
            i = _comment_spots(text, opener, spots)
        elif text.startswith("</", i) or text.startswith("<!", i):
            i += 2
        else:
            i = max(_tag_spots(text, i, spots), i + 1)
    return spots


def apply(text: str, fixes: list[tuple[int, int, str]]) -> str:
    """Replace text[start:end] by each replacement (non-overlapping; any order given).

    >>> apply("a”b”", [(1, 2, '"'), (3, 4, '"')])
    'a"b"'
    """
    out = []
    last = 0
    for start, end, replacement in sorted(fixes):
        if start < last:
            continue
        out.append(text[last:start])
        out.append(replacement)
        last = end
    out.append(text[last:])
    return "".join(out)
