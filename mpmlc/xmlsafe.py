"""Read XML files safely: no entities, no DTD, no network, bounded size and depth.

Shared by the front end (documents) and the library reader. Failures become
diagnostics with the caller's code; nothing from a referenced file is ever read, and
no parser message is shown raw (they are rephrased with a line and column).
"""

from __future__ import annotations

import re
import stat
from pathlib import Path

from lxml import etree

from mpmlc.diagnostics import Code, Sink, Span, codes
from mpmlc.diagnostics.lines import line_column, normalise_ends, split_lines

MAX_BYTES = 32 * 1024 * 1024  # far above any real presentation or library
MAX_DEPTH = 64  # the dialects nest 6 deep; deeper is hostile or broken

_DTD_MARKUP = re.compile(rb"<!\s*(DOCTYPE|ENTITY|ELEMENT|ATTLIST|NOTATION)", re.IGNORECASE)
_DECLARED_ENCODING = re.compile(rb"^<\?xml[^>]*encoding\s*=\s*[\"']([A-Za-z0-9._-]+)[\"']")


_UTF8_NAMES = (b"utf-8", b"utf8", b"us-ascii", b"ascii")
_ASCII_COMPATIBLE = (b"iso-8859-1", b"latin-1", b"latin1", b"iso-8859-15", b"windows-1252",
                     b"cp1252")


def _pick(code: Code, specific: Code) -> Code:
    """The code to file a failure under: the caller's (a library reader files everything
    under LP001), or, for a document (the default X103), the failure's own X1xx code."""
    return specific if code == codes.NOT_WELL_FORMED else code


def _parser() -> etree.XMLParser:
    return etree.XMLParser(resolve_entities=False, load_dtd=False, no_network=True,
                           dtd_validation=False, huge_tree=False, remove_comments=False,
                           remove_pis=False, collect_ids=False)


def read_bytes(path: Path, sink: Sink, code: Code) -> bytes | None:
    """The file's bytes, or None with a diagnostic (missing, directory, empty, huge)."""
    file = str(path)
    try:
        if path.is_dir():
            sink.error(_pick(code, codes.UNREADABLE_FILE), "this is a directory, not a file",
                       Span(file), hint="give the path of a file")
            return None
        info = path.stat()
        if not stat.S_ISREG(info.st_mode):  # a FIFO or device would block or never end
            sink.error(_pick(code, codes.UNREADABLE_FILE),
                       "this is not a regular file (a pipe, socket or device)", Span(file),
                       hint="give the path of a file")
            return None
        size = info.st_size
        if size > MAX_BYTES:
            sink.error(_pick(code, codes.TOO_LARGE),
                       f"the file is {size / 1e6:.1f} MB, above the limit of "
                       f"{MAX_BYTES // (1024 * 1024)} MB", Span(file))
            return None
        with path.open("rb") as handle:
            data = handle.read(MAX_BYTES + 1)
    except OSError as exc:
        sink.error(_pick(code, codes.UNREADABLE_FILE),
                   f"cannot read the file: {exc.strerror or exc.__class__.__name__}", Span(file))
        return None
    if not data.strip():
        sink.error(_pick(code, codes.EMPTY_FILE), "the file is empty", Span(file),
                   hint="an MPML3D document starts with <MPML3D version=\"1.0\">")
        return None
    return data


def check_encoding(data: bytes, file: str, sink: Sink, code: Code) -> str | None:
    """Decode as UTF-8 (the only encoding accepted); None with a diagnostic otherwise."""
    if data.startswith((b"\xff\xfe", b"\xfe\xff")) or data[:2] in (b"<\x00", b"\x00<"):
        sink.error(_pick(code, codes.BAD_ENCODING),
                   "the file is UTF-16; mpmlc reads UTF-8 only", Span.at(file, 1, 1),
                   hint="save the file as UTF-8")
        return None
    declared = _DECLARED_ENCODING.match(data.lstrip(b"\xef\xbb\xbf"))
    name = declared.group(1).lower().replace(b"_", b"-") if declared else b"utf-8"
    # Published documents of the 2000s may declare Latin-1: when the bytes are plain ASCII
    # they read the same in UTF-8, so only a non-ASCII byte makes the declaration matter.
    if (declared is not None and name not in _UTF8_NAMES
            and not (name in _ASCII_COMPATIBLE and data.isascii())):
        sink.error(_pick(code, codes.BAD_ENCODING),
                   f"the declared encoding '{declared.group(1).decode('ascii')}' is not "
                   "supported; mpmlc reads UTF-8 only", Span.at(file, 1, 1),
                   hint="save the file as UTF-8 and declare encoding=\"UTF-8\"")
        return None
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        line, column = line_column(data, exc.start)
        sink.error(_pick(code, codes.BAD_ENCODING),
                   f"invalid UTF-8 (byte 0x{data[exc.start]:02x})", Span.at(file, line, column),
                   hint="save the file as UTF-8")
        return None


def parse(data: bytes, file: str, sink: Sink, code: Code) -> etree._Element | None:
    """Parse already-checked bytes; DTDs and entity declarations are refused up front."""
    dtd = _DTD_MARKUP.search(data)
    if dtd:
        line, column = line_column(data, dtd.start())
        sink.error(_pick(code, codes.DTD_FORBIDDEN),
                   "DOCTYPE and entity declarations are not allowed (they are refused for "
                   "safety, and MPML3D needs none)", Span.at(file, line, column,
                                                             len(dtd.group(0))),
                   hint="remove the <!DOCTYPE ...> declaration")
        return None
    data = normalise_ends(data)  # libxml2 counts LF only; XML ends lines at CR too
    try:
        root = etree.fromstring(data, _parser())
    except etree.XMLSyntaxError as exc:
        line, column = exc.position if exc.position else (exc.lineno or 0, 1)
        line, column = _inside(data, line or 1, max(column, 1))
        sink.error(code, f"the XML is not well-formed: {reword(str(exc.msg or ''))}",
                   Span.at(file, line, column))
        return None
    if _too_deep(root):
        depth = _depth(root)
        sink.error(_pick(code, codes.TOO_LARGE),
                   f"elements nest {depth} deep, above the limit of {MAX_DEPTH}",
                   Span.at(file, root.sourceline or 1))
        return None
    return root


_PARSER_WORDS: tuple[tuple[str, str], ...] = (
    (r"Opening and ending tag mismatch: (\S+) line (\d+) and (\S+)",
     r"</\3> closes <\1>, which was opened on line \2; write </\1> first"),
    (r"Premature end of data in tag (\S+) line (\d+)",
     r"the file ends inside <\1>, opened on line \2"),
    (r"EndTag: '</' not found", "the file ends before the last element is closed"),
    (r"Extra content at the end of the document",
     "there is content after the root element ends"),
    (r"StartTag: invalid element name",
     "'<' must start an element name (write &lt; for a literal <)"),
    (r"AttValue: \" or ' expected", "an attribute value must be in quotes"),
    (r"Couldn't find end of Start Tag (\S+).*", r"the start tag <\1> is not closed with >"),
    (r"xmlParseEntityRef: no name", "a lone '&': write &amp;"),
    (r"EntityRef: expecting ';'", "a lone '&': write &amp;"),
    (r"Specification mandates value for attribute (\S+)",
     r"the attribute '\1' needs a value, as in \1=\"...\""),
    (r"attributes construct error", "an attribute is malformed (name=\"value\" expected)"),
    (r"Attribute (\S+) redefined", r"the attribute '\1' is given twice"),
    (r"Start tag expected, '<' not found", "the file does not start with an element"),
    (r"Comment not terminated", "a comment is not closed with -->"),
    (r"Double hyphen within comment", "'--' inside a comment ends it early; write '- -'"),
)


def reword(message: str) -> str:
    """libxml2's message in plain words, on one line and without the file's content
    (libxml2 appends some of it after a newline), or a short generic phrase.

    >>> reword("Attribute x redefined, line 2, column 15")
    "the attribute 'x' is given twice"
    >>> reword("CData section not finished\\n]]secret, line 1, column 15")
    'CData section not finished'
    """
    detail = message.split(", line ")[0].split("\n")[0].strip()
    detail = "".join(c for c in detail if c.isprintable())[:160]
    for pattern, words in _PARSER_WORDS:
        m = re.search(pattern, detail)
        if m:
            return m.expand(words)
    return detail or "not well-formed XML"


def _inside(data: bytes, line: int, column: int) -> tuple[int, int]:
    """A parser position clamped into the file: at the end of the file libxml2 points
    one line past the last (after its final line end)."""
    lines = split_lines(data.decode("utf-8", errors="replace"))
    if lines and line > len(lines):
        return len(lines), len(lines[-1]) + 1
    return line, column


# an element MAX_DEPTH + 1 deep (the root is 1 deep): one XPath in libxml2 instead of a
# Python loop over every element (60 ms for a 6 MB document, now 14)
_TOO_DEEP = etree.XPath("boolean(" + "*/" * (MAX_DEPTH - 1) + "*)")


def _too_deep(root: etree._Element) -> bool:
    """Whether elements nest deeper than MAX_DEPTH (comments and PIs do not count).

    >>> _too_deep(etree.fromstring("<a>" * 64 + "</a>" * 64))
    False
    >>> _too_deep(etree.fromstring("<a>" * 65 + "</a>" * 65))
    True
    """
    return bool(_TOO_DEEP(root))


def _depth(root: etree._Element) -> int:
    depth = deepest = 0
    for event, _ in etree.iterwalk(root, events=("start", "end")):
        depth += 1 if event == "start" else -1
        deepest = max(deepest, depth)
        if deepest > MAX_DEPTH:
            break
    return deepest

