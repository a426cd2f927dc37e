"""Voices: published names map to distinct eSpeak NG voices, eSpeak NG's own names are
taken, an unknown name is T312 and the default, agents without a voice get distinct
defaults, speech_rate sets the rate; the trace says which; synthesis is cached."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from mpmlc.diagnostics import Sink
from mpmlc.front.model import Document
from mpmlc.speech.synth import Speech
from mpmlc.speech.voices import FEMALE_DEFAULTS, MALE_DEFAULTS, PUBLISHED
from tests.speech import espeak_direct

pytestmark = [pytest.mark.skipif(not espeak_direct.available(), reason="eSpeak NG missing"),
              pytest.mark.slow]  # real processes (the eSpeak NG worker), whole bakes


def doc(*entities: tuple[str, str]) -> str:
    """A document in which each (name, properties) entity says one line."""
    ents = "".join(f'<Entity type="human" name="{n}" resourcePath="girl">{p}</Entity>'
                   for n, p in entities)
    acts = "".join(f'<Action>{n}.speak("Hello, I am {n}.")</Action>' for n, _ in entities)
    return (f'<MPML3D version="1.0"><Head><Scene name="v">{ents}</Scene></Head>'
            f'<Body startImmediately="t"><Task name="t">{acts}</Task></Body></MPML3D>')


def simulate(tmp_path: Path, text: str) -> tuple[dict[str, dict[str, Any]], str]:
    path = tmp_path / "v.mpml"
    path.write_text(text, encoding="utf-8")
    result = CliRunner().invoke(main, ["simulate", str(path), "--format", "json"])
    assert result.exit_code == 0, result.output
    out = result.stdout
    trace = json.loads(out[out.index("{"):])
    return {e["entity"]: e for e in trace["events"] if e["event"] == "voice"}, result.output


def test_published_and_espeak_names_and_rate(tmp_path: Path) -> None:
    voices, _ = simulate(tmp_path, doc(
        ("a", '<Property name="voice">Susan</Property>'),
        ("b", ('<Property name="voice">mike</Property><Property name="speech_rate">'
              '190</Property>')),
        ("c", '<Property name="voice">de</Property>'),
        ("d", '<Property name="voice">en-gb+f3</Property>')))
    assert voices["a"]["voice"] == "en-us+f3" and voices["a"]["origin"] == "published"
    assert voices["b"]["voice"] == "en-us+m3" and voices["b"]["wpm"] == 190
    assert voices["c"]["voice"] == "de" and voices["c"]["origin"] == "espeak"
    # eSpeak NG 1.51 has no voice file en-gb: the language's voice, as the library takes it
    assert voices["d"]["voice"].endswith("+f3") and voices["d"]["voice"] != "en-gb+f3"
    assert all(v["synthesiser"].startswith("eSpeak NG 1.") for v in voices.values())


def test_published_names_are_distinct_voices() -> None:
    assert len({v for v, _ in PUBLISHED.values()}) == len(PUBLISHED)


def test_unknown_voice_is_T312_and_defaults_are_distinct(tmp_path: Path) -> None:
    voices, output = simulate(tmp_path, doc(
        ("a", '<Property name="voice">Zelda</Property>'), ("b", ""), ("c", "")))
    assert "warning[T312]" in output and "v.mpml:1:" in output and "Zelda" in output
    assert voices["a"]["origin"] == "unknown"
    names = [(voices[n]["voice"], voices[n]["pitch"]) for n in "abc"]
    assert len(set(names)) == 3
    # the girl model is female: female defaults (eSpeak NG's female variants, +fN)
    assert all("+f" in voices[n]["voice"] for n in "abc")
    assert all("+f" in v for v, _ in FEMALE_DEFAULTS) and all("+m" in v for v, _ in MALE_DEFAULTS)


def test_synthesis_is_cached_per_voice_rate_and_text(tmp_path: Path) -> None:
    from mpmlc.front import load_document

    path = tmp_path / "v.mpml"
    path.write_text(doc(("a", ""), ("b", "")), encoding="utf-8")
    sink = Sink()
    document = load_document(path, sink)
    assert isinstance(document, Document)
    speech = Speech.for_document(document, sink)
    try:
        first = speech.say("a", "Hello there.", None)
        again = speech.say("a", "Hello there.", None)
        other = speech.say("b", "Hello there.", None)
    finally:
        speech.close()
    assert first.audio is again.audio  # the same object: synthesised once
    assert other.audio is not None and first.audio is not None
    assert len(speech._cache) == 2


def test_a_huge_voice_name_is_T312_not_a_crash(tmp_path: Path) -> None:
    """eSpeak NG 1.51 overflows a buffer on a voice name of a few thousand characters
    (the worker died before names were checked): it is an unknown voice."""
    huge = "x" * 5000
    voices, output = simulate(tmp_path, doc(("a", f'<Property name="voice">{huge}</Property>')))
    assert "warning[T312]" in output and voices["a"]["origin"] == "unknown"
    assert voices["a"]["synthesiser"].startswith("eSpeak NG")


def test_a_worker_that_dies_leaves_estimates_and_says_so(tmp_path: Path) -> None:
    from mpmlc.front import load_document

    path = tmp_path / "v.mpml"
    path.write_text(doc(("a", "")), encoding="utf-8")
    sink = Sink()
    document = load_document(path, sink)
    assert isinstance(document, Document)
    speech = Speech.for_document(document, sink)
    assert speech.engine is not None
    speech.engine._process.kill()
    speech.engine._process.wait()
    try:
        said = speech.say("a", "Hello there.", None)
    finally:
        speech.close()
    assert said.audio is None and speech.failures == 1
    assert said.timing.duration == pytest.approx(2 * 60 / 150 + 0.5)  # the estimate
