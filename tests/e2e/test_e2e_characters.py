"""The bundled characters' files in a real client: the Khronos glTF validator on girl.vrm,
ken.glb and ken.vrm, and on a two-agent bake of the girl and ken."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from bake_readback import accessor, load
from click.testing import CliRunner
from e2e_support import HERE, REPO, node_client, run_json

from mpmlc.cli import main

RES = REPO / "mpmlc" / "resources"
# the validator does not know VRM's extensions: it says so (as an info), and nothing else
UNKNOWN_VRM = {"UNSUPPORTED_EXTENSION"}


def validate(path: Path) -> dict:  # type: ignore[type-arg]
    return run_json([node_client(), str(HERE / "validate.mjs"), str(path)])["issues"]  # type: ignore[no-any-return]


@pytest.mark.parametrize("name", ["girl/girl.vrm", "ken/ken.vrm", "ken/ken.glb",
                                  "girl/girl.glb"])
def test_bundled_character_files_validate(name: str) -> None:
    issues = validate(RES / name)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]
    codes = {m["code"] for m in issues["messages"]}
    if name.endswith(".vrm"):
        assert codes == UNKNOWN_VRM
        assert {m["message"].split("'")[1] for m in issues["messages"]} == {"VRMC_vrm"}
    else:
        assert codes == set()


def test_a_bake_of_the_girl_and_ken_validates(tmp_path: Path) -> None:
    doc = tmp_path / "two.mpml"
    doc.write_text("""<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head><Scene name="S">
    <Entity type="human" name="yuki" resourcePath="girl"/>
    <Entity type="human" name="ken" resourcePath="ken">
      <Property name="position">1 0 0</Property>
    </Entity>
  </Scene></Head>
  <Body startImmediately="a b">
    <Task name="a" priority="0"><Action>yuki.gesture("point")</Action></Task>
    <Task name="b" priority="0"><Action>ken.gesture("shrug")</Action>
      <Action>ken.speak("Hello")</Action></Task>
  </Body>
</MPML3D>
""", encoding="utf-8")
    out = tmp_path / "two.glb"
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(out), "--no-audio"])
    assert result.exit_code == 0, result.output
    issues = validate(out)
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]
    # he speaks with his own mouth: his body's morph weights open it, and he blinks
    gltf, blob = load(out)
    (mesh_node,) = [i for i, n in enumerate(gltf["nodes"]) if n.get("name") == "ken_body"]
    names = gltf["meshes"][gltf["nodes"][mesh_node]["mesh"]]["extras"]["targetNames"]
    anim = gltf["animations"][0]
    (channel,) = [c for c in anim["channels"]
                  if c["target"] == {"node": mesh_node, "path": "weights"}]
    weights = accessor(gltf, blob, anim["samplers"][channel["sampler"]]["output"])
    weights = np.asarray(weights, dtype=float).reshape(-1, len(names))
    vowels = [names.index(v) for v in ("aa", "ih", "ou", "ee", "oh")]
    assert weights[:, vowels].max() > 0.3 and weights[:, names.index("blink")].max() > 0.9
