"""The front end's fast paths held to the forms they stand for: the start attribute's
reference (`ActionBuilder.start_ref`) to its span through `Locator.attribute`, a tag's
attributes from findall's pieces (`Tag._tiled`) to the scan, `parse_sync` on a line to
its `span_of` form, the resource memo to a fresh lookup; and the lone-CR line ends that
the one-line path did not see."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

from mpmlc.diagnostics import Sink, Span
from mpmlc.front import load_document, resolve
from mpmlc.front.build_actions import ActionBuilder
from mpmlc.front.calls import parse_sync
from mpmlc.front.model import Document
from mpmlc.front.source import Source, Tag

ROOT = Path(__file__).resolve().parents[2]
CORPUS = sorted([*(ROOT / "samples" / "presentations").glob("*.mpml"),
                 *(ROOT / "docs" / "tutorial").glob("*.mpml"),
                 *(ROOT / "tests" / "data").rglob("*.mpml")])

_HEAD = ('<MPML3D version="1.0"><Head><Scene>\n<Entity type="human" name="yuki" '
         'resourcePath="girl"/>\n</Scene></Head><Body startImmediately="t"><Task name="t">\n')
TASK = [
    '<Action id="s0">yuki.speak("one two three")</Action>',
    '<Action id="s1" start="s0:end+0.5">yuki.wait(1)</Action>',
    '<Action start="s1:start">yuki.wait(1)</Action>',
    '<Action start="s0:w2 - 0.25" id="s2">yuki.wait(1)</Action>',  # id after start
    "<Action id='s3' start='s2:end'>yuki.wait(1)</Action>",  # single quotes
    '<Action id="s4"  start = "s3:end">yuki.wait(1)</Action>',  # other white space
    '<Action id="s5" start="s4&#58;end">yuki.wait(1)</Action>',  # a reference
    '<Action id="s6" start="s5:end" align="stroke">yuki.gesture("beat")</Action>',
    '<Action id="s7"\n  start="s6:end">yuki.wait(1)</Action>',  # the tag on two lines
    '<Action id="s8" start="s0:w9">yuki.wait(1)</Action>',  # no word 9
    '<Action id="s9" start="s0:w0">yuki.wait(1)</Action>',  # words count from 1
    '<Action id="t0" start="nope:end">yuki.wait(1)</Action>',  # an unknown id
    '<Action id="t1" start="s0 end">yuki.wait(1)</Action>',  # no colon
    '<Action id="t2" start="s0:middle">yuki.wait(1)</Action>',
    '<Action id="t3" start="">yuki.wait(1)</Action>',  # empty
    '<Action id="t4" start="t4:start">yuki.wait(1)</Action>',  # itself
    '<Action id="t5" start="s0:w00000001234567">yuki.wait(1)</Action>',
    '<Action id="t6" start="  s0 : end + .5 ">yuki.wait(1)</Action>',
    '<Action id="t7" start="s0:end">yuki.wait(1)\n</Action>',  # text over two lines
    '<Action id="t8" start="s0:start">yuki.speak("caf&#233;")</Action>',  # text reference
]


def _document(tmp_path: Path, ends: str) -> Path:
    text = (_HEAD + "\n".join(TASK) + "\n</Task></Body></MPML3D>\n").replace("\n", ends)
    path = tmp_path / f"doc{len(ends)}{ends == chr(13)}.mpml"
    path.write_bytes(text.encode("utf-8"))
    return path


def _facts(path: Path) -> tuple[Any, ...]:
    sink = Sink()
    document = load_document(path, sink)
    return (_model(document), [(d.code, d.message, d.span, d.hint) for d in sink.diagnostics])


def _model(document: Document | None) -> Any:
    if document is None:
        return None
    return [(a.text, a.span, a.start, a.call, a.node, a.align)
            for t in document.tasks for a in t.actions]


@pytest.fixture
def generic(monkeypatch: pytest.MonkeyPatch) -> Any:
    """start_ref without the one-line path: every start span through Locator.attribute,
    and every tag's attributes scanned."""
    def load(path: Path) -> tuple[Any, ...]:
        with monkeypatch.context() as m:
            original = ActionBuilder.start_ref
            m.setattr(ActionBuilder, "start_ref",
                      lambda self, e, v, i, t, c, on: original(self, e, v, i, t, c, None))
            m.setattr(Tag, "_tiled", lambda self: None)
            return _facts(path)
    return load


@pytest.mark.parametrize("ends", ["\n", "\r\n", "\r"])
def test_start_references_are_the_generic_forms(tmp_path: Path, ends: str,
                                                generic: Any) -> None:
    path = _document(tmp_path, ends)
    fast = _facts(path)
    assert fast == generic(path)
    model, diagnostics = fast
    assert sum(start is not None for _, _, start, *_ in model) >= 8
    assert len(diagnostics) >= 8  # the bad references are reported


@pytest.mark.parametrize("path", CORPUS, ids=lambda p: p.name)
def test_every_document_is_the_generic_form(path: Path, generic: Any) -> None:
    assert _facts(path) == generic(path)


def test_the_fast_start_path_is_taken_and_seen(tmp_path: Path, generic: Any,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    path = _document(tmp_path, "\n")
    want = generic(path)
    # a column off by one on the fast path is seen
    monkeypatch.setattr(Tag, "offset", lambda self, index: self._base + index + 1)
    assert _facts(path) != want


def test_attributes_tiled_are_the_scan() -> None:
    tags = [t for path in CORPUS
            for t in Source(str(path), path.read_bytes().decode("utf-8", "replace")).tags()]
    tags += Source("f", '<a  x = "1"\n\ty=\'a"b\' z="" w=\'\'><b/><c q=">"/>').tags()
    tiled = [t for t in tags if t._tiled() is not None]
    assert len(tiled) > 500  # (a tag without attributes is left to the scan)
    for tag in tags:
        assert tag._tiled() in (None, tag._scanned())
        assert tag.attributes == tag._scanned()
    odd = Source("f", '<a x="1" y="2">').tags()[0]
    odd._text = odd._text + " junk"  # not tiled: the scan decides
    assert odd._tiled() is None and odd.attributes == odd._scanned()


VALUES = ["s1:start", "s1:end", "s1:w4+0.3", " s1 : w12 - 2.5 ", "s1:end+.5", "s1:start-0",
          "s1", "s1:middle", "s1:w0", "s1:w0000000", "s1:w12345678", ":end", "s1:end+", "",
          "a:b:end", "s1:w007", "s1:end-10.25  "]


@pytest.mark.parametrize("value", VALUES)
def test_parse_sync_on_a_line_is_its_span_of_form(value: str) -> None:
    def span_of(a: int, b: int) -> Span:
        return Span("f", 3, 10 + a, 3, 10 + max(b, a + 1))
    ours, theirs = Sink(), Sink()
    assert parse_sync(value, None, ours, ("f", 3, 10)) == parse_sync(value, span_of, theirs)
    assert ours.diagnostics == theirs.diagnostics


def test_the_resource_memo_looks_up_once(monkeypatch: pytest.MonkeyPatch) -> None:
    roots = (ROOT / "samples" / "presentations", ROOT / "mpmlc" / "resources")
    fresh = [resolve.resolve(v, roots, k) for v, k in (("girl", "model"), ("Girl", "model"),
                                                       ("nope", "motions"))]
    calls = []
    original = resolve._resolve
    monkeypatch.setattr(resolve, "_resolve", lambda *a: calls.append(a) or original(*a))
    memo: dict[tuple[str, str], resolve.Resolution] = {}
    for _ in range(3):
        again = [resolve.resolve(v, roots, k, memo)
                 for v, k in (("girl", "model"), ("Girl", "model"), ("nope", "motions"))]
        assert again == fresh
    assert len(calls) == 3 and fresh[0].path is not None and fresh[2].path is None


def test_a_lone_cr_tag_on_two_lines_keeps_the_action_span(tmp_path: Path) -> None:
    """The one-line path looked for LF only: with lone CR line ends an Action whose tag
    spans lines got the content's line and column -6 (as LF did before)."""
    model, _ = _facts(_document(tmp_path, "\r"))
    lf, _ = _facts(_document(tmp_path, "\n"))
    def where(facts: Any) -> list[tuple[int, int, int, int]]:
        return [(s.line, s.column, s.end_line, s.end_column) for _, s, *_ in facts]
    assert where(model) == where(lf)
    s7 = next(a for a in model if a[2] is not None and a[2].action_id == "s6")
    assert (s7[1].line, s7[1].column) == (12, 2)


def test_textual_secrets_imports_html_only_for_a_secret() -> None:
    code = ("import sys; from mpmlc.front.build import textual_secrets as t; "
            "t('<Property name=\"voice\">x</Property>'); a = 'html' in sys.modules; "
            "s = t('<Property name=\"pwd\">a&amp;b</Property>'); "
            "print(a, 'html' in sys.modules, sorted(s))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split(maxsplit=2)
    assert out[:2] == ["False", "True"] and out[2].strip() == "['a&amp;b', 'a&b']"
