"""An entity's model resource on a BVH library (whose skeleton has no mesh): loaded by
the library stage and baked as the body (issue 12: the model is the body): by joint name
when it rigs the library's skeleton, retargeted when it is another humanoid, and an
error (S254) when it cannot play the library, never silently replaced."""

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
    mesh = gltf.meshes[0]  # primitives may share one vertex array (one per material)
    return sum(gltf.accessors[a].count for a in {p.attributes.POSITION for p in mesh.primitives})


def _model_vertices(path: Path) -> int:
    return _vertex_count(pygltflib.GLTF2.load(str(path)))


def test_a_model_that_fits_the_skeleton_is_baked_as_the_body(tmp_path: Path) -> None:
    code, out, gltf = _bake(tmp_path, "lib/footage/skel.glb")
    assert code == 0, out
    assert json.loads(out) == []
    assert gltf is not None
    assert _vertex_count(gltf) == _model_vertices(DATA / "footage" / "skel.glb")


def test_another_humanoid_model_plays_the_library_retargeted(tmp_path: Path) -> None:
    """The girl's model (VRM joint names) on the BVH library (plain names): was a warning
    and capsules; now the library is retargeted onto her and she is the body."""
    code, out, gltf = _bake(tmp_path, "girl.glb")
    assert code == 0, out
    assert [d["code"] for d in json.loads(out) if d["severity"] != "note"] == []
    assert gltf is not None
    assert _vertex_count(gltf) == _model_vertices(GIRL)
    joints = [gltf.nodes[j].name for j in gltf.skins[0].joints]
    assert joints[:3] == ["hips", "spine", "chest"]


def test_a_library_that_is_not_humanoid_cannot_play_on_a_named_model(tmp_path: Path) -> None:
    from tests.library.footage_gen import JOINTS, bvh_text, nod

    renamed = tuple((f"J{k}", parent, offset, end)
                    for k, (_, parent, offset, end) in enumerate(JOINTS))
    _bake(tmp_path, "girl.glb")  # the files; the bake itself is redone below
    lib = tmp_path / "lib"
    (lib / "footage" / "skel.bvh").write_text(bvh_text(lambda t: {}, 0.0, joints=renamed))
    (lib / "footage" / "nod.bvh").write_text(bvh_text(
        lambda t: {"J4": nod(t)["Head"]}, 1.5, joints=renamed))
    (lib / "library.xml").write_text(
        '<MotionLibrary version="1.0" skeleton="footage/skel.bvh">'
        '<Motion name="nod" kind="gesture"><Phase name="down"/><Phase name="up"/>'
        '<Phase name="back"/><Sample name="nod" footage="footage/nod.bvh" position="">'
        '<Boundary time="0"/><Boundary time="0.4"/><Boundary time="0.8"/>'
        '<Boundary time="1.2"/></Sample></Motion></MotionLibrary>', encoding="utf-8")
    out_file = tmp_path / "out.glb"
    out_file.unlink()
    result = CliRunner().invoke(main, ["bake", str(tmp_path / "model.mpml"), "-o",
                                       str(out_file), "--format", "json"])
    assert result.exit_code == 1
    found = json.loads(result.stdout)
    assert [(d["code"], d["severity"]) for d in found] == [("S254", "error")]
    assert "has no humanoid bone map" in found[0]["message"]
    assert found[0]["span"]["line"] == 7  # the model Resource
    assert not out_file.exists()
