"""An entity's model resource on a BVH library (whose skeleton has no mesh): loaded by
the library stage, with a warning (S254) when it cannot be used, never silently."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pygltflib
from click.testing import CliRunner

from mpmlc.cli import main

DATA = Path(__file__).resolve().parents[1] / "data" / "libraries"
GIRL = Path(__file__).resolve().parents[2] / "mpmlc" / "resources" / "girl" / "girl.glb"

DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="model">
      <Entity type="human" name="yuki">
        <Resource type="motions">lib/library.xml</Resource>
        <Resource type="model">{model}</Resource>
      </Entity>
    </Scene>
  </Head>
  <Body startImmediately="t">
    <Task name="t"><Action>yuki.gesture("nod")</Action></Task>
  </Body>
</MPML3D>
"""


def _bake(tmp_path: Path, model: str) -> tuple[int, str, pygltflib.GLTF2 | None]:
    shutil.copytree(DATA / "footage", tmp_path / "lib" / "footage")
    shutil.copyfile(DATA / "clean.xml", tmp_path / "lib" / "library.xml")
    shutil.copyfile(GIRL, tmp_path / "girl.glb")
    doc = tmp_path / "model.mpml"
    doc.write_text(DOCUMENT.format(model=model), encoding="utf-8")
    out = tmp_path / "out.glb"
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(out), "--format", "json"])
    return result.exit_code, result.stdout, (pygltflib.GLTF2.load(str(out))
                                             if out.exists() else None)


def _vertex_count(gltf: pygltflib.GLTF2) -> int:
    mesh = gltf.meshes[0]
    return sum(gltf.accessors[p.attributes.POSITION].count for p in mesh.primitives)


def _model_vertices(path: Path) -> int:
    return _vertex_count(pygltflib.GLTF2.load(str(path)))


def test_a_model_that_fits_the_skeleton_is_baked_as_the_body(tmp_path: Path) -> None:
    code, out, gltf = _bake(tmp_path, "lib/footage/skel.glb")
    assert code == 0, out
    assert json.loads(out) == []
    assert gltf is not None
    assert _vertex_count(gltf) == _model_vertices(DATA / "footage" / "skel.glb")


def test_a_model_with_other_joints_is_a_warning_and_capsules(tmp_path: Path) -> None:
    code, out, gltf = _bake(tmp_path, "girl.glb")
    found = json.loads(out)
    assert code == 0 and gltf is not None
    assert [(d["code"], d["severity"]) for d in found] == [("S254", "warning")]
    assert "girl.glb" in found[0]["message"] and "capsules" in found[0]["message"]
    assert found[0]["span"]["line"] == 7  # the model Resource
    assert _vertex_count(gltf) != _model_vertices(GIRL)  # the capsule figure
