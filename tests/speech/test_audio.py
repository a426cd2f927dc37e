"""The bake speaks: for every sample that talks, the WAV, the trace's word times and the
audio agree with each other and with eSpeak NG asked directly (tests/speech/espeak_direct.py)."""

from __future__ import annotations

import json
import re
import wave
from pathlib import Path
from typing import Any

import numpy as np
import pygltflib
import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from tests.speech import espeak_direct

SAMPLES = Path(__file__).resolve().parents[2] / "samples" / "presentations"
SPEAKING = sorted(p for p in SAMPLES.glob("*.mpml") if ".speak(" in p.read_text("utf-8"))
pytestmark = [pytest.mark.skipif(not espeak_direct.available(), reason="eSpeak NG missing"),
              pytest.mark.slow]  # real processes (the eSpeak NG worker), whole bakes


def bake(doc: Path, out: Path, *extra: str) -> dict[str, Any]:
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(out), "--trace",
                                       str(out.with_suffix(".json")), *extra])
    assert result.exit_code == 0, result.output
    trace: dict[str, Any] = json.loads(out.with_suffix(".json").read_text("utf-8"))
    return trace


def read_wav(path: Path) -> tuple[np.ndarray, int]:
    with wave.open(str(path), "rb") as w:
        assert w.getsampwidth() == 2 and w.getnchannels() == 1
        return np.frombuffer(w.readframes(w.getnframes()), dtype="<i2").astype(float), \
            w.getframerate()


def animation_length(glb: Path) -> float:
    gltf = pygltflib.GLTF2().load(str(glb))
    inputs = {s.input for a in gltf.animations for s in a.samplers}
    return max(float(gltf.accessors[i].max[0]) for i in inputs)


def speeches(trace: dict[str, Any]) -> list[dict[str, Any]]:
    """Each speak: its start, end, text, voice and its word events."""
    events = trace["events"]
    voices = {e["entity"]: e for e in events if e["event"] == "voice"}
    out = []
    for e in events:
        if e["event"] == "speak":
            key = (e["entity"], e["task"], e["action"])
            end = next(x["time"] for x in events if x["event"] == "end" and x["time"] >= e["time"]
                       and (x["entity"], x["task"], x["action"]) == key)
            words = [x for x in events if x["event"] == "word" and x["time"] >= e["time"]
                     and (x["entity"], x["task"], x["action"]) == key and x["time"] <= end]
            out.append({**e, "end": end, "voice": voices[e["entity"]], "words": words})
    return out


def token_onsets(text: str, events: list[tuple[int, int]]) -> dict[int, float]:
    """Word N (1-based, whitespace tokens) -> seconds of the first word event inside it.
    eSpeak NG 1.51 also reports a word event at a clause's end whose position is the
    space after the clause (between tokens): it starts no word."""
    tokens = [(m.start(), m.end()) for m in re.finditer(r"\S+", text)]
    starts: dict[int, float] = {}
    for position, millis in events:
        inside = [i for i, (a, b) in enumerate(tokens) if a <= position - 1 < b]
        if inside:
            starts.setdefault(inside[0] + 1, millis / 1000.0)
    # a token without a word event of its own (1.51 reads "am a" as one word, reported at
    # "a") begins where the next one does (docs/speech.md)
    following = None
    for n in range(len(tokens), 0, -1):
        if n in starts:
            following = starts[n]
        elif following is not None:
            starts[n] = following
    return starts


def rms(samples: np.ndarray) -> float:
    return float(np.sqrt(np.mean(samples ** 2))) if len(samples) else 0.0


@pytest.mark.parametrize("doc", SPEAKING, ids=[p.stem for p in SPEAKING])
def test_sample_audio_and_word_times(doc: Path, tmp_path: Path) -> None:
    out = tmp_path / f"{doc.stem}.glb"
    trace = bake(doc, out)
    audio, rate = read_wav(out.with_suffix(".wav"))  # written by default, beside the GLB
    assert rate >= 22050
    # as long as the animation, within one frame (30 fps)
    assert abs(len(audio) / rate - animation_length(out)) <= 1 / 30
    assert trace["synthesiser"].startswith("eSpeak NG ")
    said = speeches(trace)
    assert said
    for speech in said:
        voice = speech["voice"]
        direct = espeak_direct.word_events(speech["text"], voice["voice"], voice["wpm"],
                                           voice["pitch"])
        # each token's onset: the first word event that begins inside it
        starts = token_onsets(speech["text"], direct)
        for word in speech["words"]:
            onset = word["time"] - speech["time"]
            assert abs(onset - starts[word["index"]]) <= 0.001, (speech["text"], word)
            # speech right after each onset, far above the pauses (silence: 0)
            a = round(word["time"] * rate)
            assert rms(audio[a:a + int(0.06 * rate)]) > 100, (speech["text"], word)
    # the pauses: where nobody speaks, the track is silent
    spans = sorted((s["time"], s["end"]) for s in said)
    quiet = np.ones(len(audio), dtype=bool)
    for start, end in spans:
        quiet[int(start * rate):int(np.ceil(end * rate)) + 1] = False
    assert rms(audio[quiet]) < 1.0


def test_interrupted_speech_fades_out_and_stays_silent(tmp_path: Path) -> None:
    out = tmp_path / "interruption.glb"
    trace = bake(SAMPLES / "interruption.mpml", out)
    audio, rate = read_wav(out.with_suffix(".wav"))
    said = speeches(trace)
    cut = next(s for s in said if s["action"] == "s1")
    following = min(s["time"] for s in said if s["time"] > cut["end"])
    assert cut["end"] < cut["time"] + cut["duration"] - 1.0  # it was cut short
    a, b = round((cut["end"] + 0.02) * rate), round(following * rate)
    assert b - a > rate and not np.any(audio[a:b])
    # no click: no step near the cut is larger than the steps of the speech itself
    speech = audio[int(cut["time"] * rate):int((cut["end"] - 0.05) * rate)]
    near = audio[int((cut["end"] - 0.05) * rate):a]
    assert np.max(np.abs(np.diff(near))) <= np.max(np.abs(np.diff(speech)))
    # its later words never happen
    assert all(w["time"] < cut["end"] for w in cut["words"]) and len(cut["words"]) < 15


ALIGNED = """<MPML3D version="1.0"><Head><Scene name="w3">
  <Entity type="human" name="yuki" resourcePath="girl"/></Scene></Head>
  <Body startImmediately="t"><Task name="t">
    <Action>yuki.wait(1)</Action>
    <Action id="s">yuki.speak("Look at this wonderful new box, it is really big.")</Action>
    <Action start="s:w3" align="stroke">yuki.gesture("show_size", 0.8)</Action>
  </Task></Body></MPML3D>"""


def test_a_gesture_aligned_to_w3_strikes_on_word_3(tmp_path: Path) -> None:
    doc = tmp_path / "w3.mpml"
    doc.write_text(ALIGNED, encoding="utf-8")
    trace = bake(doc, tmp_path / "w3.glb")
    speech = speeches(trace)[0]
    voice = speech["voice"]
    direct = espeak_direct.word_events(speech["text"], voice["voice"], voice["wpm"],
                                       voice["pitch"])
    word3 = speech["time"] + token_onsets(speech["text"], direct)[3]
    stroke = next(e["time"] for e in trace["events"]
                  if e["event"] == "phase" and e.get("phase") == "stroke")
    assert abs(stroke - word3) <= 1 / 30
    audio, rate = read_wav(tmp_path / "w3.wav")
    assert rms(audio[int(word3 * rate):int((word3 + 0.06) * rate)]) > 100


def test_same_document_same_bytes(tmp_path: Path) -> None:
    first, second = tmp_path / "a" / "d.glb", tmp_path / "b" / "d.glb"
    for out in (first, second):
        out.parent.mkdir()
        bake(SAMPLES / "dialogue.mpml", out)
    assert first.read_bytes() == second.read_bytes()
    assert first.with_suffix(".wav").read_bytes() == second.with_suffix(".wav").read_bytes()


def test_audio_option_no_audio_and_bad_name(tmp_path: Path) -> None:
    doc = SAMPLES / "fold_arms.mpml"
    runner = CliRunner()
    result = runner.invoke(main, ["bake", str(doc), "-o", str(tmp_path / "a.glb"), "--audio",
                                  str(tmp_path / "talk.wav"), "-v"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "talk.wav").exists() and not (tmp_path / "a.wav").exists()
    assert "G507" in result.output and "talk.wav" in result.output
    result = runner.invoke(main, ["bake", str(doc), "-o", str(tmp_path / "b.glb"), "--no-audio"])
    assert result.exit_code == 0 and not (tmp_path / "b.wav").exists()
    result = runner.invoke(main, ["bake", str(doc), "-o", str(tmp_path / "c.glb"), "--audio",
                                  str(tmp_path / "c.mp3")])
    assert result.exit_code == 2 and ".wav" in result.output
    assert not (tmp_path / "c.glb").exists()


def test_captions_use_the_word_times(tmp_path: Path) -> None:
    out = tmp_path / "i.glb"
    result = CliRunner().invoke(main, ["bake", str(SAMPLES / "interruption.mpml"), "-o",
                                       str(out), "--captions", str(tmp_path / "i.vtt"),
                                       "--trace", str(tmp_path / "i.json")])
    assert result.exit_code == 0, result.output
    trace = json.loads((tmp_path / "i.json").read_text("utf-8"))
    vtt = (tmp_path / "i.vtt").read_text("utf-8")
    for speech in speeches(trace):
        start = speech["time"]
        stamp = f"{int(start // 60):02d}:{start % 60:06.3f}"
        assert stamp in vtt
        assert " ".join(w["word"] for w in speech["words"]) in vtt


def test_without_the_library_one_warning_and_estimates(tmp_path: Path,
                                                        monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MPMLC_ESPEAK", str(tmp_path / "no-such-libespeak.so"))
    out = tmp_path / "d.glb"
    result = CliRunner().invoke(main, ["bake", str(SAMPLES / "dialogue.mpml"), "-o", str(out),
                                       "--trace", str(tmp_path / "d.json")])
    assert result.exit_code == 0, result.output
    assert result.output.count("T311") == 1 and "apt-get install" in result.output
    assert not out.with_suffix(".wav").exists()
    trace = json.loads((tmp_path / "d.json").read_text("utf-8"))
    assert trace["synthesiser"] == "estimate"
    # the estimate: "Ken, have you seen the new model?" at 150 wpm, 7 words in 2.8 s
    speak = next(e for e in trace["events"] if e["event"] == "speak")
    assert speak["duration"] == pytest.approx(7 * 60 / 150 + 0.25 + 0.5)


# the published scene (the paper's Figure 1 entity: model Girl, voice Susan), speaking
PUBLISHED = """<MPML3D version="1.0">
  <Head>
    <Scene name="SingleAgentSetting">
      <Entity type="human" name="yuki">
        <Resource type="model">Girl</Resource>
        <Property name="voice">Susan</Property>
        <Property name="position">
          70.0, 4.5, -20.0
        </Property>
      </Entity>
    </Scene>
  </Head>
  <Body startImmediately="intro">
    <Task name="intro" priority="0">
      <Action>yuki.gesture("hello")</Action>
      <Action id="s1">yuki.speak("This box is really big")</Action>
      <Action start="s1:w4" align="stroke">yuki.gesture("show_size", 0.9)</Action>
    </Task>
  </Body>
</MPML3D>
"""


def test_a_published_susan_document_validates_and_bakes_with_sound(tmp_path: Path) -> None:
    doc = tmp_path / "published.mpml"
    doc.write_text(PUBLISHED, encoding="utf-8")
    checked = CliRunner().invoke(main, ["validate", "--strict", str(doc)])
    assert checked.exit_code == 0 and checked.output == "", checked.output
    trace = bake(doc, tmp_path / "published.glb", "--strict")
    voice = next(e for e in trace["events"] if e["event"] == "voice")
    assert voice["voice"] == "en-us+f3" and voice["origin"] == "published"
    audio, rate = read_wav(tmp_path / "published.wav")
    speech = speeches(trace)[0]
    said = audio[int(speech["time"] * rate):int(speech["end"] * rate)]
    assert rms(said) > 500 and len(speech["words"]) == 5


def test_an_unwritable_audio_path_leaves_no_output(tmp_path: Path) -> None:
    out = tmp_path / "a.glb"
    result = CliRunner().invoke(main, ["bake", str(SAMPLES / "fold_arms.mpml"), "-o", str(out),
                                       "--audio", str(tmp_path / "no" / "such" / "a.wav")])
    assert result.exit_code == 1 and "G500" in result.output
    assert list(tmp_path.iterdir()) == []  # the GLB is not written either


def test_the_pipeline_gives_the_same_audio_as_the_bake(tmp_path: Path) -> None:
    from mpmlc.diagnostics import Sink
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import audio, simulate
    from mpmlc.timeline.options import TimelineOptions

    out = tmp_path / "d.glb"
    bake(SAMPLES / "dialogue.mpml", out)
    sink = Sink()
    timeline = simulate(SAMPLES / "dialogue.mpml", FrontOptions(), TimelineOptions(), sink)
    assert timeline is not None
    assert audio(timeline) == out.with_suffix(".wav").read_bytes()
