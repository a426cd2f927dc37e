"""The shipped XSD stays right: xmlschema's XSD 1.1 (with the assertion) agrees with the
run-time check (libxml2 on a 1.0 copy plus X112) on the samples and the corpus."""

from __future__ import annotations

from pathlib import Path

import pytest

from front.corpus import documents
from mpmlc.diagnostics import Sink
from mpmlc.front import load_document
from mpmlc.paths import schema_path

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = sorted((ROOT / "samples").rglob("*.mpml"))
SCHEMA_CODES = {"X110", "X112"}


@pytest.fixture(scope="module")
def xsd11():  # type: ignore[no-untyped-def]
    xmlschema = pytest.importorskip("xmlschema")
    return xmlschema.XMLSchema11(str(schema_path("mpml3d")))


@pytest.mark.parametrize("path", SAMPLES, ids=lambda p: p.stem)
def test_samples_are_valid_xsd11(xsd11, path: Path) -> None:  # type: ignore[no-untyped-def]
    assert xsd11.is_valid(str(path)), list(xsd11.iter_errors(str(path)))[:3]


@pytest.mark.parametrize("path", SAMPLES, ids=lambda p: p.stem)
def test_samples_validate_clean(path: Path) -> None:
    sink = Sink()
    assert load_document(path, sink) is not None
    assert [d for d in sink.diagnostics if d.severity.value != "note"] == []


@pytest.mark.parametrize("path", documents(), ids=lambda p: p.stem)
def test_corpus_schema_verdicts_agree(xsd11, path: Path) -> None:  # type: ignore[no-untyped-def]
    """A corpus document that parses is schema-invalid for xmlschema 1.1 exactly when
    mpmlc reports X110 or X112 for it."""
    sink = Sink()
    load_document(path, sink)
    codes = set(sink.codes())
    if codes & {"X101", "X102", "X103", "X104", "X105", "X106"}:
        return  # not well-formed or refused: nothing for a schema to judge
    assert xsd11.is_valid(str(path)) == (not codes & SCHEMA_CODES), codes


def test_published_and_seed_forms(xsd11, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    seed = tmp_path / "seed.mpml"
    seed.write_text("""<MPML3D version="1.0"
    xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
    xsi:noNamespaceSchemaLocation="mpml3d.xsd">
  <Head><Scene name="SingleAgentSetting">
    <Entity type="human" name="yuki">
      <Resource type="model">Girl</Resource>
      <Property name="voice">Susan</Property>
      <Property name="position">
        70.0, 4.5, -20.0
      </Property>
      <StateParameter name="extraversion" type="float" min="0.0" max="1.0" default="0.5">
        <BindParameter type="gesture" name="beat" slot="volume" mapping="5, 4"/>
      </StateParameter>
      <StateParameter name="arousal" type="float" min="0.0" max="1.0" default="0.3"/>
    </Entity>
  </Scene></Head>
  <Body startImmediately="intro">
    <Perception name="user_waves"/>
    <Task name="intro" priority="0">
      <Action id="s1">yuki.speak("This box is really big")</Action>
      <Action start="s1:w4" align="stroke">yuki.gesture("show_size", 0.9)</Action>
      <Action start="s1:start">yuki.setStateParameter("arousal", 0.8, 1.0)</Action>
    </Task>
    <Task name="greet" priority="5" startOn="user_waves">
      <Action>
        yuki.gesture("show_size", 0.55)
      </Action>
    </Task>
  </Body>
</MPML3D>
""", encoding="utf-8")
    assert xsd11.is_valid(str(seed))
    sink = Sink()
    document = load_document(seed, sink)
    assert document is not None and not sink.has_errors, sink.diagnostics
    assert sink.warnings == []
    yuki = document.entities[0]
    assert yuki.position == (70.0, 4.5, -20.0) and yuki.voice == "Susan"
    assert yuki.state_parameter("extraversion").bindings[0].mapping == (5.0, 4.0)  # type: ignore[union-attr]
    assert yuki.model_path is not None and yuki.model_path.name == "girl.glb"
    assert document.tasks[1].start_on == ("user_waves",)
    call = document.tasks[1].actions[0].call
    assert call is not None and call.span.line == 26 and call.span.column == 9
    start = document.tasks[0].actions[1].start
    assert start is not None and (start.action_id, start.point, start.word) == ("s1", "word", 4)


def test_assertion_is_in_the_xsd(xsd11, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    bad = tmp_path / "bad.mpml"
    bad.write_text('<MPML3D version="1.0"><Head><Scene><Entity type="human" name="y">'
                   '<StateParameter name="a" type="float" min="1" max="0" default="0.5"/>'
                   '</Entity></Scene></Head><Body/></MPML3D>', encoding="utf-8")
    assert not xsd11.is_valid(str(bad))
    sink = Sink()
    load_document(bad, sink)
    assert sink.codes() == ["X112"]
