"""Unit tests of the front end: calls, sync references, typography, resources, spans."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from mpmlc.diagnostics import Sink, Span
from mpmlc.front import load_document
from mpmlc.front.calls import parse_call, parse_sync
from mpmlc.front.resolve import resolve
from mpmlc.front.typography import markup_spots
from mpmlc.paths import bundled_resources

GIRL = bundled_resources() / "girl" / "library.xml"  # committed: tests that need it fail without it

PUBLISHED = """<MPML3D version="1.0">
<Head>
<Entities>
<!-- INITIALIZATION OF AGENT -->
<Entity type="human" name="avatar1" resourcePath="girl">
<Property name="agent_name">Firstname Lastname</Property>
{password}<Property name="landmark_pos">bc0294f5-2a93-9ad9-b26d-d6c68fc9e6c7</Property>
<Property name="speechbase">CubesDemo.mpml.yuki</Property>
</Entity>
</Entities>
</Head>
<Body startImmediately="task1">
<Task name="task1" priority="0">
<!-- PERFORMS A GESTURE -->
<Action>avatar1.gesture("hello")</Action>
<Action>avatar1.speak("This is M P M L 3D!")</Action>
<Action>avatar1.write("Hello world!")</Action>
</Task>
</Body>
</MPML3D>
"""


def _span(a: int, b: int) -> Span:
    return Span("f", 1, a + 1, 1, b + 1)


@pytest.mark.parametrize("text, column, code", [
    ('yuki.speak("hi"', 16, "S210"),
    ('yuki speak("hi")', 6, "S210"),
    ('yuki.speak("hi) ', 12, "S210"),
    ('yuki.speak("a\\q")', 14, "S210"),
    ('yuki.wait(1e999)', 11, "S216"),
    ('yuki.wait(inf)', 11, "S216"),
    ('yuki.speak("hi"); x', 17, "S210"),
    ('yuki.gesture(1abc)', 14, "S210"),
    ('', 1, "S210"),
])
def test_call_errors_point_at_the_column(text: str, column: int, code: str) -> None:
    sink = Sink()
    assert parse_call(text, _span, sink).call is None
    assert [(d.code, d.span.column) for d in sink.diagnostics] == [(code, column)]  # type: ignore[union-attr]


def test_call_values_and_escapes() -> None:
    sink = Sink()
    call = parse_call("a.v('it\\'s', \"q\\\"\\n\", -2.5e1, true, k=false)", _span, sink).call
    assert call is not None and not sink.diagnostics
    assert [a.value for a in call.args] == ["it's", 'q"\n', -25.0, True, False]
    assert call.args[-1].name == "k"


def test_typographic_call_quotes_warn_and_are_read() -> None:
    sink = Sink()
    parsed = parse_call("a.write(”Hello world!”)", _span, sink)
    assert parsed.call is not None and parsed.call.args[0].value == "Hello world!"
    assert sink.codes() == ["S215"] and len(parsed.fixes) == 2


@pytest.mark.parametrize("value, ok", [("s1:start", True), ("s1:end-0.2", True),
                                       ("s1 : w12 + 0.3", True), ("s1", False),
                                       ("s1:w0", False), ("s1:middle", False)])
def test_sync_references(value: str, ok: bool) -> None:
    sink = Sink()
    assert (parse_sync(value, _span, sink) is not None) == ok
    assert sink.has_errors != ok


def test_markup_spots_of_published_text() -> None:
    spots = [s for s in markup_spots('<T name=”task1″ priority=”0″><!– x –>') if not s.silent]
    assert [s.char for s in spots] == ["”", "″", "”", "″", "–", "–"]


def test_minimal_published_document_is_clean(tmp_path: Path) -> None:
    path = tmp_path / "hello.mpml"
    path.write_text(PUBLISHED.format(password=""), encoding="utf-8")
    sink = Sink()
    document = load_document(path, sink)
    assert document is not None and [d for d in sink.diagnostics
                                     if d.severity.value != "note"] == []
    avatar = document.entities[0]
    assert avatar.model_path == (bundled_resources() / "girl" / "girl.glb").resolve()
    assert avatar.library_path is not None and avatar.library_path.name == "library.xml"
    assert [a.call.verb for a in document.tasks[0].actions] == ["gesture", "speak", "write"]  # type: ignore[union-attr]


def test_password_is_a_warning_and_a_secret(tmp_path: Path) -> None:
    path = tmp_path / "hello.mpml"
    path.write_text(PUBLISHED.format(
        password='<Property name="agent_pwd">s3cr3t-pw</Property>\n'), encoding="utf-8")
    sink = Sink()
    document = load_document(path, sink)
    assert document is not None and sink.codes() == ["S241"]
    assert document.secrets == frozenset({"s3cr3t-pw"})
    assert "agent_pwd" not in document.entities[0].public_properties()


def test_fix_typography_rewrites_atomically(tmp_path: Path) -> None:
    path = tmp_path / "typo.mpml"
    broken = (PUBLISHED.format(password="")
              .replace('startImmediately="task1"', "startImmediately=”task1″")
              .replace("<!-- PERFORMS A GESTURE -->", "<!– PERFORMS A GESTURE –>")
              .replace('write("Hello world!")', "write(”Hello world!”)"))
    path.write_text(broken, encoding="utf-8")
    sink = Sink()
    assert load_document(path, sink) is None
    assert sink.codes() == ["X104"] * 4
    sink = Sink()
    assert load_document(path, sink, (), True) is not None
    assert [d.code for d in sink.diagnostics] == ["X107"]
    assert path.read_text(encoding="utf-8") == PUBLISHED.format(password="")
    assert [p.name for p in tmp_path.iterdir()] == ["typo.mpml"]  # no temp file left
    sink = Sink()
    assert load_document(path, sink) is not None and not sink.errors and not sink.warnings


def test_resolution_rules(tmp_path: Path) -> None:
    doc, extra = tmp_path / "doc", tmp_path / "extra"
    (doc / "Boy").mkdir(parents=True)
    (doc / "Boy" / "boy.glb").write_bytes(b"glTF")
    (extra / "props").mkdir(parents=True)
    (extra / "props" / "box.gltf").write_text("{}")
    (extra / "lib").mkdir()
    (extra / "lib" / "library.xml").write_text("<x/>")
    roots = (doc, extra)
    assert resolve("boy", roots, "model").path == (doc / "Boy" / "boy.glb").resolve()
    box = (extra / "props" / "box.gltf").resolve()
    assert resolve("props/box.gltf", roots, "model").path == box
    assert resolve("LIB", roots, "motions").path == (extra / "lib" / "library.xml").resolve()
    assert resolve("nothing", roots, "model").path is None
    outside = tmp_path / "secret.glb"
    outside.write_bytes(b"x")
    assert resolve("../secret.glb", roots, "model").escaped
    assert resolve(str(outside), roots, "model").escaped
    os.symlink(outside, doc / "link.glb")
    found = resolve("link.glb", roots, "model")
    assert found.path is None and found.escaped


def test_spans_inside_multiline_actions_and_references(tmp_path: Path) -> None:
    path = tmp_path / "m.mpml"
    path.write_text('<MPML3D version="1.0"><Head><Scene><Entity type="prop" name="box"/>'
                    '</Scene></Head>\n<Body><Task name="t">\n<Action>\r\n'
                    '   box.speak(&quot;a&amp;b&quot;, 3, x=1)</Action></Task></Body></MPML3D>',
                    encoding="utf-8")
    sink = Sink()
    load_document(path, sink)
    [d] = [d for d in sink.diagnostics if d.code == "S214"]
    assert d.span is not None and (d.span.line, d.span.column) == (4, 38)


def test_validate_loads_no_numpy(tmp_path: Path) -> None:
    # nor rich (nothing to colour) nor the worker pool (one file): the fixed cost of a run
    path = tmp_path / "hello.mpml"
    path.write_text(PUBLISHED.format(password=""), encoding="utf-8")
    code = (f"import sys\nfrom mpmlc.cli import main\nsys.argv=['mpmlc','validate',{str(path)!r}]\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "bad=[m for m in sys.modules if m.split('.')[0] in ('numpy','pygltflib','xmlschema',"
            "'rich','multiprocessing','concurrent')]\n"
            "print(bad)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "[]"


def test_directory_and_missing_file(tmp_path: Path) -> None:
    sink = Sink()
    assert load_document(tmp_path, sink) is None and sink.codes() == ["X100"]
    sink = Sink()
    assert load_document(tmp_path / "none.mpml", sink) is None and sink.codes() == ["X100"]
    empty = tmp_path / "empty.mpml"
    empty.write_text("  \n")
    sink = Sink()
    assert load_document(empty, sink) is None and sink.codes() == ["X101"]


def test_fast_model_constructors_fill_every_field_in_order() -> None:
    """new_argument/new_call/new_sync/new_action skip the frozen dataclasses' __init__: they must
    name exactly the dataclasses' fields, and their results must equal the ordinary ones."""
    import dataclasses
    import inspect

    from mpmlc.front.model import (
        Action,
        Argument,
        Call,
        SyncRef,
        new_action,
        new_argument,
        new_call,
        new_sync,
    )

    span = Span("f", 1, 2, 1, 5)
    argument = Argument(1.0, span, "volume")
    call = Call("yuki", "gesture", (argument,), span, span, span)
    ref = SyncRef("a0", "word", 3, -0.5, span)
    action = Action("t", call, span, "a1", ref, "stroke")
    for cls, make, ordinary in ((Argument, new_argument, argument), (Call, new_call, call),
                                (SyncRef, new_sync, ref), (Action, new_action, action)):
        names = [f.name for f in dataclasses.fields(cls)]
        assert list(inspect.signature(make).parameters) == names
        fast = make(*(getattr(ordinary, n) for n in names))
        assert fast == ordinary and type(fast) is cls and fast.__dict__ == ordinary.__dict__
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(fast, names[0], None)


def test_an_action_whose_start_tag_spans_lines_keeps_its_span(tmp_path: Path) -> None:
    """The Action's span is its tag name where the tag opens, also when the tag's
    attributes continue on the next line (was the content's line, column -6)."""
    path = tmp_path / "split.mpml"
    path.write_text('<MPML3D version="1.0"><Head><Scene>\n'
                    '<Entity type="human" name="yuki" resourcePath="girl"/>\n'
                    '</Scene></Head><Body startImmediately="t"><Task name="t">\n'
                    '      <Action\n'
                    '         id="s0">yuki.speak("x")</Action>\n'
                    '</Task></Body></MPML3D>\n', encoding="utf-8")
    sink = Sink()
    doc = load_document(path, sink)
    assert doc is not None and not sink.has_errors, sink.diagnostics
    action = doc.tasks[0].actions[0]
    assert (action.span.line, action.span.column, action.span.end_column) == (4, 8, 14)
    assert action.call is not None
    assert (action.call.span.line, action.call.span.column) == (5, 18)
