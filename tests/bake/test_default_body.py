"""What an animated entity without a model looks like (docs/language.md, "Resources"):
the bundled girl (her library, or a humanoid BVH library retargeted onto her); a figure
of capsules along the bones when its BVH library is not humanoid. Read back from the GLB
with pygltflib and compared with girl.glb and the BVH hierarchy read here."""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pygltflib
import pytest

pytestmark = pytest.mark.slow  # a real process bakes two bodies

ROOT = Path(__file__).resolve().parents[2]
LIBRARIES = ROOT / "tests" / "data" / "libraries"

DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head><Scene name="s">
    <Entity type="human" name="plain"><Property name="position">-1, 0, 0</Property></Entity>
    <Entity type="human" name="mocap"><Resource type="motions">clean</Resource>
      <Property name="position">1, 0, 0</Property></Entity>
    <Entity type="human" name="thing"><Resource type="motions">bones/library.xml</Resource>
      <Property name="position">3, 0, 0</Property></Entity>
  </Scene></Head>
  <Body startImmediately="t"><Task name="t" priority="0">
    <Action>plain.gesture("hello")</Action>
    <Action>mocap.gesture("wave")</Action>
    <Action>thing.gesture("nod")</Action>
  </Task></Body>
</MPML3D>
"""


def _vertices(gltf: pygltflib.GLTF2, mesh: int) -> int:
    """Vertices of a mesh (primitives may share one POSITION accessor)."""
    used = {p.attributes.POSITION for p in gltf.meshes[mesh].primitives}
    return sum(gltf.accessors[a].count for a in used)


def _bones_library(folder: Path) -> list[str]:
    """clean.xml's nod on its BVH skeleton with every joint renamed bone_<i> (no humanoid
    name left), in folder/bones/; the joint names, in file order."""
    bones = folder / "bones"
    bones.mkdir()
    skeleton = (LIBRARIES / "footage" / "skel.bvh").read_text()
    names = [line.split()[1] for line in skeleton.splitlines()
             if line.split()[:1] in (["ROOT"], ["JOINT"])]

    def rename(text: str) -> str:
        for i, name in sorted(enumerate(names), key=lambda n: -len(n[1])):
            text = re.sub(rf"\b(ROOT|JOINT) {name}\b", rf"\1 bone_{i}", text)
        return text
    (bones / "skel.bvh").write_text(rename(skeleton))
    (bones / "nod.bvh").write_text(rename((LIBRARIES / "footage" / "nod.bvh").read_text()))
    (bones / "library.xml").write_text(
        '<MotionLibrary version="1.0" skeleton="skel.bvh" transitionRate="0.5">'
        '<Motion name="nod" kind="gesture"><Phase name="down"/><Phase name="up"/>'
        '<Phase name="back"/><Sample name="nod" footage="nod.bvh" position="">'
        '<Boundary time="0"/><Boundary time="0.4"/><Boundary time="0.8"/>'
        '<Boundary time="1.5"/></Sample></Motion></MotionLibrary>')
    return [f"bone_{i}" for i in range(len(names))]


def test_an_entity_without_a_model(tmp_path: Path) -> None:
    doc = tmp_path / "no_model.mpml"
    doc.write_text(DOCUMENT, encoding="utf-8")
    bones = _bones_library(tmp_path)
    out = tmp_path / "out.glb"
    done = subprocess.run([str(Path(sys.executable).parent / "mpmlc"), "bake", str(doc), "-o",
                           str(out), "--resources", str(LIBRARIES), "--no-color"], check=False,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    gltf = pygltflib.GLTF2().load(str(out))
    girl = pygltflib.GLTF2().load(str(ROOT / "mpmlc" / "resources" / "girl" / "girl.glb"))
    girl_vertices = sum(_vertices(girl, m) for m in range(len(girl.meshes)))
    girl_joints = sorted(girl.nodes[j].name for j in girl.skins[0].joints)
    by_entity = {}
    for node in gltf.nodes:
        if node.mesh is not None and node.skin is not None:
            joints = [gltf.nodes[j].name for j in gltf.skins[node.skin].joints]
            by_entity[str(node.name)] = (_vertices(gltf, node.mesh), sorted(joints))
    assert len(by_entity) == 3

    def body(entity: str) -> tuple[int, list[str]]:
        return next(v for k, v in by_entity.items() if entity in k)
    assert body("plain") == (girl_vertices, girl_joints)  # the girl, mesh and all
    assert body("mocap") == (girl_vertices, girl_joints)  # humanoid BVH: retargeted onto her
    thing = body("thing")
    assert thing[1] == sorted(bones)  # the library's own skeleton ...
    assert thing[0] != girl_vertices  # ... drawn as capsules, not as the girl
