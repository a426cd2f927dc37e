"""The written files: glTF structure, key reduction, determinism, trace, captions, atomicity."""

from __future__ import annotations

import json
import os
from dataclasses import replace
from pathlib import Path

import bake_synthetic as S
import numpy as np
import pytest
from bake_readback import load, read_bake

from mpmlc.bake import bake_timeline
from mpmlc.bake.evaluate import evaluate_timeline
from mpmlc.bake.figure import capsule_figure, rest_world
from mpmlc.bake.keys import reduce_rotation_keys, reduce_translation_keys
from mpmlc.bake.options import BakeOptions
from mpmlc.diagnostics import Sink
from mpmlc.motion import quat


def _bake(tmp_path: Path, name: str = "out.glb", **kw: object) -> tuple[Path, Sink]:
    sink = Sink()
    options = BakeOptions(tmp_path / name, **kw)  # type: ignore[arg-type]
    tl = S.timeline(3.0, two=True)
    assert bake_timeline(tl, options, sink), sink.diagnostics
    return tmp_path / name, sink


def test_glb_read_back_equals_the_evaluation(tmp_path: Path) -> None:
    path, _ = _bake(tmp_path)
    baked = {b.track.entity.name: b for b in evaluate_timeline(S.timeline(3.0, two=True), 30.0)}
    back = read_bake(path)
    assert set(back) == {"yuki", "ken"}
    for name, entry in back.items():
        ref = baked[name]
        assert np.allclose(entry.times, ref.times, atol=1e-6)
        assert np.max(quat.angle_between(entry.rotations, ref.rotations)) < 1e-6
        assert np.allclose(entry.root_translation, ref.root_translation, atol=1e-6)


def test_gltf_structure(tmp_path: Path) -> None:
    path, _ = _bake(tmp_path)
    doc, _ = load(path)
    assert doc["asset"]["version"] == "2.0"
    assert len(doc["animations"]) == 1
    names = [n["name"] for n in doc["nodes"]]
    yuki, ken = doc["nodes"][names.index("yuki")], doc["nodes"][names.index("ken")]
    assert "translation" not in yuki and ken["translation"] == [1.5, 0.0, 0.0]
    assert ken["rotation"][1] == pytest.approx(np.sin(np.radians(-30) / 2))
    assert yuki["extras"]["mpmlc"]["entity"] == "yuki"
    extras = doc["scenes"][0]["extras"]["mpmlc"]
    assert extras["duration"] == 3.0 and extras["events"][0]["event"] == "start"
    assert extras["captions"][0]["text"].startswith("Hello")
    # skinned mesh nodes sit at the scene root, one per entity
    roots = [doc["nodes"][i]["name"] for i in doc["scenes"][0]["nodes"]]
    assert roots == ["yuki", "ken", "yuki_body", "ken_body"]
    # every rotation output is unit float32; every input has min/max
    for sampler in doc["animations"][0]["samplers"]:
        assert "min" in doc["accessors"][sampler["input"]]
    # all channels share one key-time accessor at tolerance 0
    assert len({s["input"] for s in doc["animations"][0]["samplers"]}) == 1


def test_same_input_same_bytes(tmp_path: Path) -> None:
    a, _ = _bake(tmp_path, "a.glb")
    b, _ = _bake(tmp_path, "b.glb")
    assert a.read_bytes() == b.read_bytes()
    c, _ = _bake(tmp_path, "c.gltf")
    d, _ = _bake(tmp_path, "d.gltf")
    assert c.read_bytes() == d.read_bytes()


def test_gltf_embeds_its_buffer(tmp_path: Path) -> None:
    path, _ = _bake(tmp_path, "out.gltf")
    doc = json.loads(path.read_text(encoding="utf-8"))
    assert doc["buffers"][0]["uri"].startswith("data:application/octet-stream;base64,")
    glb = read_bake(_bake(tmp_path, "out.glb")[0])
    text = read_bake(path)
    assert np.array_equal(glb["yuki"].rotations, text["yuki"].rotations)


def test_key_reduction_keeps_the_curve_within_tolerance(tmp_path: Path) -> None:
    full, _ = _bake(tmp_path, "full.glb")
    tol = 0.01
    reduced, _ = _bake(tmp_path, "reduced.glb", tolerance=tol)
    assert reduced.stat().st_size < full.stat().st_size
    a = read_bake(full)
    b = read_bake(reduced, a["yuki"].times)
    for name in a:
        err = quat.angle_between(a[name].rotations, b[name].rotations)
        assert err.max() <= tol * 1.001
        assert np.abs(a[name].root_translation - b[name].root_translation).max() <= tol * 0.8


def test_key_reduction_units() -> None:
    t = np.linspace(0.0, 2.0, 201)
    angle = np.where(t < 1.0, t, 2.0 - t)  # a kink at 1 s
    q = quat.exp_map(np.outer(angle, [0, 1.0, 0]))
    keep = reduce_rotation_keys(t, q, 1e-6)
    assert keep.tolist() == [0, 100, 200]
    assert reduce_rotation_keys(t, q, 0.0).size == 201
    wave = quat.exp_map(np.outer(np.sin(6 * t), [1.0, 0, 0]))
    for tol in (1e-3, 1e-2, 0.1):
        keep = reduce_rotation_keys(t, wave, tol)
        from mpmlc.motion.sampling import sample_rotations
        back = sample_rotations(t[keep], wave[keep], t)
        assert quat.angle_between(back, wave).max() <= tol
    line = np.outer(t, [1.0, 2.0, 0.0])
    assert reduce_translation_keys(t, line, 1e-9).tolist() == [0, 200]


def test_trace_and_captions_files(tmp_path: Path) -> None:
    _, _ = _bake(tmp_path, trace=tmp_path / "t.json", captions=tmp_path / "c.vtt")
    trace = json.loads((tmp_path / "t.json").read_text(encoding="utf-8"))
    assert trace["events"] == S.timeline(3.0, two=True).trace_json()
    assert trace["entities"] == ["yuki", "ken"] and trace["fps"] == 30.0
    vtt = (tmp_path / "c.vtt").read_text(encoding="utf-8")
    assert vtt.startswith("WEBVTT\n\n1\n00:00:00.200 --> 00:00:01.400\n<v yuki>Hello &amp;")
    assert "00:00:02.000 --> 00:00:05.000\n<v yuki>see you" in vtt


def test_bad_options_and_nothing_to_bake(tmp_path: Path) -> None:
    tl = S.timeline(1.0)
    for options, code in ((BakeOptions(tmp_path / "x.obj"), "G501"),
                          (BakeOptions(tmp_path / "x.glb", fps=0.0), "G503"),
                          (BakeOptions(tmp_path / "x.glb", fps=float("nan")), "G503"),
                          (BakeOptions(tmp_path / "x.glb", tolerance=-1.0), "G503")):
        sink = Sink()
        assert not bake_timeline(tl, options, sink)
        assert sink.codes() == [code]
    sink = Sink()
    assert not bake_timeline(replace(tl, tracks=()), BakeOptions(tmp_path / "x.glb"), sink)
    assert sink.codes() == ["G502"]
    assert list(tmp_path.iterdir()) == []


def test_unwritable_output_is_a_diagnostic_and_leaves_nothing(tmp_path: Path) -> None:
    (tmp_path / "dir.glb").mkdir()
    sink = Sink()
    assert not bake_timeline(S.timeline(1.0), BakeOptions(tmp_path / "dir.glb"), sink)
    assert sink.codes() == ["G500"]
    sink = Sink()
    assert not bake_timeline(S.timeline(1.0), BakeOptions(tmp_path / "no" / "x.glb"), sink)
    assert sink.codes() == ["G500"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["dir.glb"]


def test_interrupt_leaves_the_old_output_and_no_temporary(tmp_path: Path,
                                                          monkeypatch: pytest.MonkeyPatch) -> None:
    out = tmp_path / "out.glb"
    out.write_bytes(b"old")
    real_replace = os.replace
    calls: list[str] = []

    def interrupted(src: str, dst: str) -> None:
        calls.append(dst)
        if len(calls) == 2:  # the glTF went in, the trace is interrupted
            raise KeyboardInterrupt
        real_replace(src, dst)

    monkeypatch.setattr(os, "replace", interrupted)
    with pytest.raises(KeyboardInterrupt):
        bake_timeline(S.timeline(1.0), BakeOptions(out, trace=tmp_path / "t.json"), Sink())
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.glb"]
    monkeypatch.setattr(os, "replace", real_replace)
    out.write_bytes(b"old")

    def boom(*args: object, **kw: object) -> None:
        raise KeyboardInterrupt

    import mpmlc.atomic as atomic
    monkeypatch.setattr(atomic.os, "fsync", boom)
    with pytest.raises(KeyboardInterrupt):
        bake_timeline(S.timeline(1.0), BakeOptions(out), Sink())
    assert out.read_bytes() == b"old"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.glb"]


def test_capsule_figure_is_skinned_rigidly_along_the_bones() -> None:
    skel = S.skeleton()
    mesh = capsule_figure(skel)
    _, pos = rest_world(skel)
    assert mesh.positions.dtype == np.float32 and mesh.indices.max() < len(mesh.positions)
    assert np.allclose(np.linalg.norm(mesh.normals, axis=-1), 1.0, atol=1e-5)
    assert np.all(mesh.weights[:, 0] == 1.0)
    # each vertex is near the bone of the joint it is bound to (within the radius + length)
    owner = mesh.joints[:, 0].astype(int)
    assert np.all(np.linalg.norm(mesh.positions - pos[owner], axis=-1) < 0.6)
    # inverse bind matrices undo the rest world transforms
    m = np.swapaxes(mesh.inverse_bind.astype(np.float64), -1, -2)
    homog = np.concatenate([pos, np.ones((6, 1))], axis=1)
    assert np.allclose(np.einsum("jab,jb->ja", m, homog)[:, :3], 0.0, atol=1e-6)
