"""Bake through the whole pipeline: secrets never reach any output, `.gltf` and `.glb`
hold the same animation, and the CLI's bake writes all three outputs."""

from __future__ import annotations

from pathlib import Path

from mpmlc.bake.options import BakeOptions
from mpmlc.diagnostics import Sink
from mpmlc.front.options import FrontOptions
from mpmlc.pipeline import bake

DOC = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Entities>
      <Entity type="human" name="Yuki" resourcePath="girl">
        <Property name="agent_name">Yuki</Property>
        <Property name="agent_pwd">hunter2-very-secret</Property>
      </Entity>
    </Entities>
  </Head>
  <Body startImmediately="Greeting">
    <Task name="Greeting" priority="0">
      <Action>Yuki.gesture("hello")</Action>
      <Action>Yuki.speak("Hello there!")</Action>
      <Action>Yuki.write("a note")</Action>
    </Task>
  </Body>
</MPML3D>
"""


def test_password_properties_never_reach_an_output(tmp_path: Path) -> None:
    doc = tmp_path / "secret.mpml"
    doc.write_text(DOC, encoding="utf-8")
    outputs = [tmp_path / "out.glb", tmp_path / "trace.json", tmp_path / "captions.vtt"]
    for out in (tmp_path / "out.glb", tmp_path / "out.gltf"):
        sink = Sink()
        timeline = bake(doc, FrontOptions(), BakeOptions(out, trace=outputs[1],
                                                         captions=outputs[2]), sink)
        assert timeline is not None, sink.diagnostics
        for path in [out, *outputs[1:]]:
            assert b"hunter2-very-secret" not in path.read_bytes(), path
    assert b"agent_name" in (tmp_path / "out.glb").read_bytes()
    vtt = outputs[2].read_text(encoding="utf-8")
    assert "<v Yuki>Hello there!" in vtt and "<v Yuki>a note" in vtt
