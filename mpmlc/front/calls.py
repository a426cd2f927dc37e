"""The action-call language (language.md, section 2) and sync references (section 3).

A small hand-written scanner, never `eval`. Positions are indices into the Action's
decoded text; `span_of(start, end)` turns them into file spans, so every error points at
the exact column. Typographic double quotes around a string are accepted with a warning
(S215) and remembered as fixes for `--fix-typography`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from dataclasses import field

from mpmlc.diagnostics import Code, Sink, Span, codes
from mpmlc.front.model import (
    Argument,
    Call,
    SyncRef,
    Value,
    new_argument,
    new_call,
    new_sync,
)
from mpmlc.front.source import fast_span
from mpmlc.front.typography import DOUBLE_QUOTES, SINGLE_QUOTES, describe
from mpmlc.records import dataclass

SpanOf = Callable[[int, int], Span]

_IDENT = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_SPACE = re.compile(r"\s*")
_ESCAPES = {'"': '"', "'": "'", "\\": "\\", "n": "\n"}
_EXAMPLE = 'write a call such as yuki.speak("Hello")'


class CallError(Exception):
    """Raised inside the parser only; turned into one S2xx diagnostic at (start, end)."""

    def __init__(self, code: Code, message: str, start: int, end: int,
                 hint: str | None = None) -> None:
        super().__init__(message)
        self.code, self.message, self.start, self.end, self.hint = (
            code, message, start, end, hint)


@dataclass
class ParsedText:
    """What parsing one Action text gave: the call (or None) and typographic fixes."""

    call: Call | None
    fixes: list[tuple[int, int, str]] = field(default_factory=list)  # text index, end, ASCII
    plain: bool = False  # read by the one-regex path: same text, same call (spans aside)


class _Parser:
    def __init__(self, text: str, span_of: SpanOf, sink: Sink) -> None:
        self.text = text
        self.i = 0
        self.span_of = span_of
        self.sink = sink
        self.fixes: list[tuple[int, int, str]] = []

    def skip(self) -> None:
        m = _SPACE.match(self.text, self.i)
        self.i = m.end() if m else self.i

    def at_end(self) -> bool:
        return self.i >= len(self.text)

    def found(self) -> str:
        if self.at_end():
            return "the end of the text"
        c = self.text[self.i]
        return f"'{c}'" if c.isprintable() and not c.isspace() else repr(c)

    def ident(self, what: str) -> tuple[str, int]:
        self.skip()
        m = _IDENT.match(self.text, self.i)
        if not m:
            raise CallError(codes.CALL_SYNTAX, f"expected {what}, found {self.found()}", self.i,
                            self.i + 1, _EXAMPLE)
        self.i = m.end()
        return m.group(0), m.start()

    def expect(self, char: str, after: str) -> int:
        self.skip()
        if self.at_end() or self.text[self.i] != char:
            raise CallError(codes.CALL_SYNTAX, f"expected '{char}' {after}, found {self.found()}",
                            self.i, self.i + 1, _EXAMPLE)
        self.i += 1
        return self.i - 1

    def string(self) -> tuple[str, int, int]:
        text = self.text
        start = self.i
        opener = text[start]
        typographic = opener not in "\"'"
        if opener in DOUBLE_QUOTES or opener == '"':
            closers = '"' + DOUBLE_QUOTES if typographic else '"'
            family = '"' + DOUBLE_QUOTES
        else:
            closers = "'" + SINGLE_QUOTES if typographic else "'"
            family = "'" + SINGLE_QUOTES
        chars: list[str] = []
        first_typo: int | None = None
        j = start + 1
        while j < len(text):
            c = text[j]
            if c == "\\":
                if j + 1 < len(text) and text[j + 1] in _ESCAPES:
                    chars.append(_ESCAPES[text[j + 1]])
                    j += 2
                    continue
                raise CallError(codes.CALL_SYNTAX, "unknown escape in a string: "
                                f"'\\{text[j + 1] if j + 1 < len(text) else ''}'", j, j + 2,
                                'the escapes are \\" \\\' \\\\ and \\n')
            if c in closers:
                break
            if first_typo is None and c in family and c not in "\"'":
                first_typo = j
            chars.append(c)
            j += 1
        else:
            if first_typo is None:
                raise CallError(codes.CALL_SYNTAX, "this string is not closed", start, start + 1,
                                f"end it with {opener if not typographic else chr(34)}")
            # an ASCII-opened string closed by a typographic quote
            j = first_typo
            chars = chars[:first_typo - start - 1]
        end = j + 1
        ascii_q = '"' if family.startswith('"') else "'"
        bad = [k for k in (start, j) if text[k] not in "\"'"]
        if bad:
            what = " and ".join(describe(text[k]) for k in bad)
            self.sink.warning(codes.TYPOGRAPHIC_QUOTES,
                              f"typographic quote {what} around a string; read as "
                              f"{ascii_q}...{ascii_q}",
                              self.span_of(bad[0], end if bad[0] == start else bad[0] + 1),
                              hint=f"write {ascii_q} (mpmlc validate --fix-typography "
                                   "rewrites them)")
            self.fixes.extend((k, k + 1, ascii_q) for k in bad)
        self.i = end
        return "".join(chars), start, end

    def value(self) -> tuple[Value, int, int]:
        self.skip()
        text = self.text
        if self.at_end():
            raise CallError(codes.CALL_SYNTAX,
                            "expected a value (a string, number, true or false), "
                            "found the end of the text", self.i, self.i + 1, _EXAMPLE)
        c = text[self.i]
        if c in "\"'" + DOUBLE_QUOTES + SINGLE_QUOTES:
            return self.string()
        m = _NUMBER.match(text, self.i)
        if m:
            after = _IDENT.match(text, m.end())
            if after:
                raise CallError(codes.CALL_SYNTAX,
                                f"'{m.group(0)}{after.group(0)}' is not a number",
                                m.start(), after.end())
            number = float(m.group(0))
            if not math.isfinite(number):
                raise CallError(codes.BAD_NUMBER, f"{m.group(0)} is too large to be a number",
                                m.start(), m.end())
            self.i = m.end()
            return number, m.start(), m.end()
        m = _IDENT.match(text, self.i)
        if m:
            word = m.group(0)
            self.i = m.end()
            if word in ("true", "false"):
                return word == "true", m.start(), m.end()
            if word.lower() in ("nan", "inf", "infinity"):
                raise CallError(codes.BAD_NUMBER, f"'{word}' is not a finite number", m.start(),
                                m.end(), "write a number such as 1.5")
            raise CallError(codes.CALL_SYNTAX, f"'{word}' is not a value; strings need quotes",
                            m.start(), m.end(), f'write "{word}"')
        raise CallError(codes.CALL_SYNTAX, f"expected a value (a string, number, true or false), "
                        f"found {self.found()}", self.i, self.i + 1)

    def call(self) -> Call:
        self.skip()
        if self.at_end():
            raise CallError(codes.CALL_SYNTAX, "the Action is empty", 0, max(len(self.text), 1),
                            _EXAMPLE)
        receiver, r_start = self.ident("the name of an entity")
        self.expect(".", f"after '{receiver}'")
        verb, v_start = self.ident(f"a verb after '{receiver}.'")
        self.expect("(", f"after '{receiver}.{verb}'")
        args: list[Argument] = []
        self.skip()
        if not self.at_end() and self.text[self.i] == ")":
            self.i += 1
        else:
            seen_keyword = False
            while True:
                self.skip()
                name = None
                m = _IDENT.match(self.text, self.i)
                if m and m.group(0) not in ("true", "false"):
                    probe = _SPACE.match(self.text, m.end())
                    after = probe.end() if probe else m.end()
                    if after < len(self.text) and self.text[after] == "=":
                        name = m.group(0)
                        self.i = after + 1
                if name is None and seen_keyword:
                    raise CallError(codes.CALL_SYNTAX,
                                    "a positional argument after a keyword argument",
                                    self.i, self.i + 1, "put positional arguments first")
                seen_keyword = seen_keyword or name is not None
                value, a_start, a_end = self.value()
                start = m.start() if name is not None and m else a_start
                args.append(Argument(value, self.span_of(start, a_end), name))
                self.skip()
                if self.at_end():
                    raise CallError(codes.CALL_SYNTAX,
                                    "expected ',' or ')', found the end of the text",
                                    self.i, self.i + 1, "close the call with ')'")
                c = self.text[self.i]
                self.i += 1
                if c == ")":
                    break
                if c != ",":
                    raise CallError(codes.CALL_SYNTAX, f"expected ',' or ')', found '{c}'",
                                    self.i - 1, self.i)
        end = self.i
        self.skip()
        if not self.at_end():
            raise CallError(codes.CALL_SYNTAX,
                            "unexpected text after the call (an Action holds one "
                            "call)", self.i, len(self.text.rstrip()),
                            "put each call in its own Action")
        return Call(receiver, verb, tuple(args), self.span_of(r_start, end),
                    self.span_of(r_start, r_start + len(receiver)),
                    self.span_of(v_start, v_start + len(verb)))


_FAST_CALL = re.compile(r"\s*([A-Za-z_][A-Za-z0-9_]*)\s*\.\s*([A-Za-z_][A-Za-z0-9_]*)\s*\("
                        r"(.*)\)\s*\Z", re.S)
_FAST_ARG = re.compile(
    r"\s*(?:([A-Za-z_][A-Za-z0-9_]*)\s*=\s*)?"
    r"(?:\"([^\"\\\n" + DOUBLE_QUOTES + r"]*)\"|'([^'\\\n" + SINGLE_QUOTES + r"]*)'"
    r"|([+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)|(true|false))\s*(,|\Z)")


# the shape of a call, relative to its text: receiver, its end, verb, its start and end,
# the call's end, and per argument (value, keyword or None, first, last)
Shape = tuple[str, int, int, str, int, int, int, tuple[tuple[Value, str | None, int, int], ...]]


def _fast_shape(text: str) -> Shape | None:
    """The common shape (plain strings, numbers, booleans) with one regex; None sends
    anything else, errors included, to the full scanner."""
    m = _FAST_CALL.match(text)
    if m is None:
        return None
    inner, base = m.group(3), m.start(3)
    args: list[tuple[Value, str | None, int, int]] = []
    if inner and not inner.isspace():
        pos = 0
        size = len(inner)
        keyword = False
        match = _FAST_ARG.match
        while True:
            a = match(inner, pos)
            if a is None:
                return None
            name, double, single, number, boolean, sep = a.groups()
            if name is None:
                if keyword:
                    return None
            else:
                keyword = True
            value: Value
            if double is not None:
                value, k = double, 2
            elif single is not None:
                value, k = single, 3
            elif number is not None:
                value, k = float(number), 4
                if not math.isfinite(value):
                    return None
            else:
                value, k = boolean == "true", 5
            first, last = a.span(k)
            if k < 4:
                first, last = first - 1, last + 1
            if name is not None:
                first = a.start(1)
            args.append((value, name, base + first, base + last))
            pos = a.end()
            if not sep:
                if pos != size:
                    return None
                break
            if pos >= size:
                return None  # a trailing comma
    return (m.group(1), m.start(1), m.end(1), m.group(2), m.start(2), m.end(2), m.end(3) + 1,
            tuple(args))


def _from_shape(shape: Shape, span_of: SpanOf) -> Call:
    receiver, r0, r1, verb, v0, v1, end, args = shape
    return Call(receiver, verb,
                tuple([Argument(value, span_of(first, last), name)
                       for value, name, first, last in args]),
                span_of(r0, end), span_of(r0, r1), span_of(v0, v1))


def call_on_line(shape: Shape, file: str, line: int, column: int) -> Call:
    """`_from_shape` for a text that lies on one line of the file from `column`: every
    span is that column plus an index, made directly rather than through `span_of` (the
    hot path of a large document; a shape's pieces are never empty, so `span_of`'s
    one-character minimum never applies)."""
    receiver, r0, r1, verb, v0, v1, end, args = shape
    arguments: tuple[Argument, ...] = ()
    for value, name, first, last in args:  # (one or two: no list comprehension's frame)
        arguments += (new_argument(value, fast_span(file, line, column + first, line,
                                                    column + last), name),)
    return new_call(receiver, verb, arguments,
                    fast_span(file, line, column + r0, line, column + end),
                    fast_span(file, line, column + r0, line, column + r1),
                    fast_span(file, line, column + v0, line, column + v1))


def _fast(text: str, span_of: SpanOf) -> Call | None:
    shape = _fast_shape(text)
    return _from_shape(shape, span_of) if shape is not None else None


def parse_call(text: str, span_of: SpanOf, sink: Sink,
               shapes: dict[str, Shape | None] | None = None,
               on_line: tuple[str, int, int] | None = None) -> ParsedText:
    """Parse one Action's text; errors go to `sink` and give `call=None`.

    `on_line` = (file, line, column) says that the text lies on that line from that
    column, index for index (no references, no line breaks): then `span_of(a, b)` is
    that column plus a to plus b, and the common shape's spans are made directly.

    >>> from mpmlc.diagnostics import Sink, Span
    >>> sink = Sink()
    >>> call = parse_call('yuki.gesture("beat", volume=3)', lambda a, b: Span("f"), sink).call
    >>> call.receiver, call.verb, [(a.name, a.value) for a in call.args]
    ('yuki', 'gesture', [(None, 'beat'), ('volume', 3.0)])
    """
    if shapes is None:
        shape = _fast_shape(text)
    else:  # documents repeat their calls: the shape is computed once per text
        shape = shapes[text] if text in shapes else shapes.setdefault(text, _fast_shape(text))
    if shape is not None:
        if on_line is not None:
            return ParsedText(call_on_line(shape, *on_line), [], True)
        return ParsedText(_from_shape(shape, span_of), [], True)
    parser = _Parser(text, span_of, sink)
    try:
        return ParsedText(parser.call(), parser.fixes)
    except CallError as error:
        sink.add(error.code, error.message, span_of(error.start, max(error.end,
                                                                     error.start + 1)),
                 error.hint)
        return ParsedText(None, parser.fixes)


_SYNC = re.compile(r"\s*([^\s:+-]+)\s*:\s*(start|end|w([0-9]+))\s*"
                   r"(?:([+-])\s*([0-9]+(?:\.[0-9]*)?|\.[0-9]+))?\s*$")


def parse_sync(value: str, span_of: SpanOf | None, sink: Sink,
               on_line: tuple[str, int, int] | None = None) -> SyncRef | None:
    """`ID:start`, `ID:end`, `ID:wN`, each with an optional `+0.3` / `-0.2` offset.

    `on_line` = (file, line, column): the value lies on that line from that column,
    character for character; then `span_of` is not needed (the spans are that column
    plus the indices, at least one character).

    >>> from mpmlc.diagnostics import Sink, Span
    >>> ref = parse_sync("s1:w4+0.3", lambda a, b: Span("f"), Sink())
    >>> ref.action_id, ref.point, ref.word, ref.offset
    ('s1', 'word', 4, 0.3)
    """
    m = _SYNC.match(value)
    if m is not None and on_line is not None and not m.group(3):
        # the common case, start or end: no diagnostic, one span
        file, line, column = on_line
        action_id, point, _, sign, number = m.groups()
        a, b = m.span(1)
        return new_sync(action_id, point, None,
                        float(number) * (-1 if sign == "-" else 1) if number else 0.0,
                        fast_span(file, line, column + a, line, column + b))
    if on_line is not None:
        file, line, column = on_line

        def span_of(a: int, b: int) -> Span:
            return fast_span(file, line, column + a, line, column + max(b, a + 1))
    assert span_of is not None
    hint = "write ID:start, ID:end or ID:wN (word N of a speak), optionally +0.3 or -0.2"
    if not m:
        colon = value.find(":")
        if colon < 0:
            sink.error(codes.BAD_SYNC_REFERENCE, f"'{value}' is not a sync reference (no ':')",
                       span_of(0, max(len(value), 1)), hint)
        else:
            rest = value[colon + 1:].lstrip()
            at = len(value) - len(value[colon + 1:]) + (len(value[colon + 1:]) - len(rest))
            sink.error(codes.BAD_SYNC_REFERENCE,
                       f"'{value}' is not a sync reference: after ':' comes start, "
                       "end or wN, then an optional offset", span_of(at, max(len(value), at + 1)),
                       hint)
        return None
    action_id, point, word_digits, sign, number = m.groups()
    word = None
    if word_digits:
        point = "word"
        digits = word_digits.lstrip("0")
        if len(digits) > 6:  # no speak has a million words (and int() refuses 4300+ digits)
            sink.error(codes.BAD_SYNC_REFERENCE,
                       f"word {digits[:12]}{'...' * (len(digits) > 12)} is beyond any "
                       "speak", span_of(m.start(2), m.end(2)), hint)
            return None
        word = int(word_digits)
        if word == 0:
            sink.error(codes.BAD_SYNC_REFERENCE,
                       "words are counted from 1", span_of(m.start(2), m.end(2)), hint)
            return None
    offset = float(number) * (-1 if sign == "-" else 1) if number else 0.0
    return new_sync(action_id, point, word, offset, span_of(m.start(1), m.end(1)))
