"""The mouth in the baked GLB: viseme weights read back from the `weights` channel agree
with the phonemes eSpeak NG reported (in [0, 1], open vowels peak inside themselves,
shut in long pauses), blinks come and go, and a character with a jaw but no targets
gets jaw rotation."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pygltflib
import pytest

from mpmlc.bake.mouth import jaw_rotations, phonemes
from mpmlc.bake.options import BakeOptions
from mpmlc.diagnostics import Sink
from mpmlc.front.options import FrontOptions
from mpmlc.pipeline import bake
from mpmlc.speech.visemes import VISEMES, viseme_of
from mpmlc.timeline.types import Timeline
from tests.speech import espeak_direct

SAMPLES = Path(__file__).resolve().parents[2] / "samples" / "presentations"
pytestmark = [pytest.mark.skipif(not espeak_direct.available(), reason="eSpeak NG missing"),
              pytest.mark.slow]  # real processes (the eSpeak NG worker), whole bakes


def read_weights(glb: Path, entity: str = "yuki") -> tuple[np.ndarray, list[str], np.ndarray]:
    """(times (F,), target names, weights (F, T)) of the entity's mesh weights channel."""
    gltf = pygltflib.GLTF2().load(str(glb))
    blob = gltf.binary_blob()

    def values(index: int) -> np.ndarray:
        acc = gltf.accessors[index]
        view = gltf.bufferViews[acc.bufferView]
        start = (view.byteOffset or 0) + (acc.byteOffset or 0)
        width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc.type]
        return np.frombuffer(blob, "<f4", acc.count * width, start).reshape(acc.count, -1)

    anim = gltf.animations[0]
    channel = next(c for c in anim.channels if c.target.path == "weights"
                   and gltf.nodes[c.target.node].name == f"{entity}_body")
    node = gltf.nodes[channel.target.node]
    names = gltf.meshes[node.mesh].extras["targetNames"]
    sampler = anim.samplers[channel.sampler]
    times = values(sampler.input)[:, 0].astype(float)
    weights = values(sampler.output).reshape(len(times), len(names)).astype(float)
    return times, names, weights


def baked(name: str, tmp_path: Path, fps: float = 60.0) -> tuple[Timeline, Path]:
    out = tmp_path / f"{name}.glb"
    sink = Sink()
    timeline = bake(SAMPLES / f"{name}.mpml", FrontOptions(), BakeOptions(out, fps=fps), sink)
    assert timeline is not None, sink.diagnostics
    return timeline, out


@pytest.mark.parametrize("name", ["showroom", "dialogue"])
def test_mouth_weights_follow_the_phonemes(name: str, tmp_path: Path) -> None:
    timeline, out = baked(name, tmp_path)
    for entity in sorted({u.entity for u in timeline.utterances}):
        times, names, weights = read_weights(out, entity)
        assert set(VISEMES) <= set(names) and "blink" in names
        assert weights.min() >= 0.0 and weights.max() <= 1.0
        mouth = weights[:, [names.index(v) for v in VISEMES]]
        assert mouth.max() > 0.8  # the mouth does open
        said = phonemes(timeline, entity)
        # each open vowel long enough to be held: its weight peaks inside it
        for ph, start, end in said:
            if viseme_of(ph) == ("aa", 1.0) and end - start > 0.1:
                near = (times >= start - 0.1) & (times <= end + 0.1)
                col = weights[near, names.index("aa")]
                peak = times[near][np.argmax(col)]
                assert start <= peak <= end, (ph, start, end, peak)
        # pauses longer than 0.3 s (no phoneme but pauses): the mouth is shut
        sounding = sorted((s, e) for ph, s, e in said if viseme_of(ph) is not None)
        after = [*sounding, (timeline.duration, 0.0)]
        for (_s0, e0), (s1, _) in zip([(0.0, 0.0), *sounding], after):
            if s1 - e0 > 0.3:
                inside = (times > e0 + 0.1) & (times < s1 - 0.05)
                assert np.all(mouth[inside] < 0.02), (entity, e0, s1)


def test_blinks_are_irregular_and_deterministic(tmp_path: Path) -> None:
    _, out = baked("showroom", tmp_path, fps=30.0)
    times, names, weights = read_weights(out)
    blink = weights[:, names.index("blink")]
    shut = np.flatnonzero((blink[1:] >= 0.9) & (blink[:-1] < 0.9))
    gaps = np.diff(times[shut])
    assert len(shut) >= 2 and np.all(gaps > 1.5) and np.all(gaps < 6.5)
    assert np.ptp(gaps) > 0.3 if len(gaps) > 1 else True  # irregular
    _, again = baked("showroom", tmp_path / "again" if (tmp_path / "again").mkdir() is None
                     else tmp_path, fps=30.0)
    assert again.read_bytes() == out.read_bytes()


def test_a_jaw_opens_when_there_are_no_mouth_targets(tmp_path: Path) -> None:
    timeline, _ = baked("fold_arms", tmp_path, fps=30.0)
    track = timeline.tracks[0]
    skeleton = track.library.skeleton
    jaw = 5
    renamed = type(skeleton)(**{**skeleton.__dict__,
                                "names": tuple("jaw" if i == jaw else n
                                               for i, n in enumerate(skeleton.names))})
    times = np.linspace(0.0, timeline.duration, 300)
    rest = np.tile(np.array([0.0, 0.0, 0.0, 1.0]), (300, len(skeleton.names), 1))
    opened = jaw_rotations(timeline, track.entity.name, renamed, times, rest)
    angle = 2 * np.arccos(np.clip(opened[:, jaw, 3], -1, 1))
    said = phonemes(timeline, track.entity.name)
    speaking = (times >= said[0][1] - 0.05) & (times <= said[-1][2] + 0.1)  # with ramps
    assert angle[speaking].max() > 0.15 and angle[~speaking].max() < 1e-9
    others = np.delete(np.arange(len(skeleton.names)), jaw)
    assert np.array_equal(opened[:, others], rest[:, others])
    # a skeleton without a jaw is left as it is
    assert jaw_rotations(timeline, track.entity.name, skeleton, times, rest) is rest


def _own_skeleton_library(folder: Path, jaw: bool) -> None:
    """A library on a skeleton of no naming convention (so it plays on its own skeleton,
    drawn as capsules, not retargeted onto the girl: docs/characters.md), with a `Jaw`
    joint or without, and one motion `nod`."""
    from tests.library.footage_gen import bvh_text, nod

    joints: tuple[tuple[str, int, tuple[float, float, float],
                        tuple[float, float, float] | None], ...] = (
        ("Base", -1, (0, 0, 0), None), ("Trunk", 0, (0, 30, 0), None),
        ("Head", 1, (0, 30, 0), (0, 15, 0)))
    if jaw:
        joints = (*joints, ("Jaw", 2, (0, 2, 3), (0, -1, 4)))
    (folder / "skel.bvh").write_text(bvh_text(lambda t: {}, 0.0, joints=joints), "utf-8")
    (folder / "nod.bvh").write_text(bvh_text(nod, 1.5, joints=joints), "utf-8")
    (folder / "own.xml").write_text(
        '<MotionLibrary version="1.0" skeleton="skel.bvh" transitionRate="0.5">'
        '<Motion name="nod" kind="gesture"><Phase name="down"/><Phase name="up"/>'
        '<Phase name="back"/><Sample name="nod" footage="nod.bvh" position="">'
        '<Boundary time="0"/><Boundary time="0.4"/><Boundary time="0.8"/>'
        '<Boundary time="1.5"/></Sample></Motion></MotionLibrary>', "utf-8")
    (folder / "own.mpml").write_text(
        '<MPML3D version="1.0"><Head><Scene name="j"><Entity type="human" name="bo">'
        '<Resource type="motions">own.xml</Resource></Entity></Scene></Head>'
        '<Body startImmediately="t"><Task name="t"><Action>bo.gesture("nod")'
        '</Action><Action>bo.speak("Hello, how are you?")</Action></Task></Body>'
        '</MPML3D>', encoding="utf-8")


def test_no_mouth_and_no_jaw_is_a_note(tmp_path: Path) -> None:
    from click.testing import CliRunner

    from mpmlc.cli import main

    _own_skeleton_library(tmp_path, jaw=False)
    result = CliRunner().invoke(main, ["bake", str(tmp_path / "own.mpml"), "-o",
                                       str(tmp_path / "b.glb"), "-v"])
    assert result.exit_code == 0, result.output
    assert "note[G506]" in result.output and "bo speaks" in result.output
    assert (tmp_path / "b.wav").exists()  # the audio is still written


def test_a_bvh_character_with_a_jaw_moves_it_in_the_bake(tmp_path: Path) -> None:
    """Through the whole bake: a skeleton with a `Jaw` joint (and no mesh) gets a jaw
    rotation channel that opens while it speaks and is shut before."""
    from click.testing import CliRunner

    from mpmlc.cli import main

    _own_skeleton_library(tmp_path, jaw=True)
    out = tmp_path / "jaw.glb"
    result = CliRunner().invoke(main, ["bake", str(tmp_path / "own.mpml"), "-o", str(out),
                                       "--trace", str(tmp_path / "jaw.json"), "-v"])
    assert result.exit_code == 0, result.output
    assert "G506" not in result.output
    gltf = pygltflib.GLTF2().load(str(out))
    blob = gltf.binary_blob()
    jaw = next(i for i, n in enumerate(gltf.nodes) if n.name == "Jaw")
    anim = gltf.animations[0]
    channel = next(c for c in anim.channels if c.target.node == jaw and
                   c.target.path == "rotation")
    sampler = anim.samplers[channel.sampler]

    def values(index: int, width: int) -> np.ndarray:
        acc = gltf.accessors[index]
        view = gltf.bufferViews[acc.bufferView]
        start = (view.byteOffset or 0) + (acc.byteOffset or 0)
        return np.frombuffer(blob, "<f4", acc.count * width, start).reshape(acc.count, width)

    times = values(sampler.input, 1)[:, 0]
    q = values(sampler.output, 4).astype(float)
    rest = np.array(gltf.nodes[jaw].rotation or [0.0, 0.0, 0.0, 1.0])
    angle = 2 * np.arccos(np.clip(np.abs(q @ rest), 0.0, 1.0))
    import json

    trace = json.loads((tmp_path / "jaw.json").read_text("utf-8"))
    speak = next(e for e in trace["events"] if e["event"] == "speak")
    assert angle[times < speak["time"] - 0.1].max() < 1e-6
    assert angle[(times >= speak["time"]) & (times <= speak["time"] + speak["duration"])].max() \
        > 0.15
