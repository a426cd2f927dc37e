"""What an animated entity without a model looks like (docs/language.md, "Resources"):
the bundled girl when its library's skeleton is the girl's; a figure of capsules when its
library is BVH, whose skeleton the girl's mesh is not bound to. Read back from the GLB
with pygltflib and compared with girl.glb and the BVH hierarchy read here."""

from __future__ import annotations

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
  </Scene></Head>
  <Body startImmediately="t"><Task name="t" priority="0">
    <Action>plain.gesture("hello")</Action>
    <Action>mocap.gesture("wave")</Action>
  </Task></Body>
</MPML3D>
"""


def _vertices(gltf: pygltflib.GLTF2, mesh: int) -> int:
    return sum(gltf.accessors[p.attributes.POSITION].count for p in gltf.meshes[mesh].primitives)


def test_an_entity_without_a_model(tmp_path: Path) -> None:
    doc = tmp_path / "no_model.mpml"
    doc.write_text(DOCUMENT, encoding="utf-8")
    out = tmp_path / "out.glb"
    done = subprocess.run([str(Path(sys.executable).parent / "mpmlc"), "bake", str(doc), "-o",
                           str(out), "--resources", str(LIBRARIES), "--no-color"], check=False,
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    gltf = pygltflib.GLTF2().load(str(out))
    girl = pygltflib.GLTF2().load(str(ROOT / "mpmlc" / "resources" / "girl" / "girl.glb"))
    girl_vertices = sum(_vertices(girl, m) for m in range(len(girl.meshes)))
    bvh_joints = [line.split()[1] for line in
                  (LIBRARIES / "footage" / "skel.bvh").read_text().splitlines()
                  if line.split()[:1] in (["ROOT"], ["JOINT"])]
    by_entity = {}
    for node in gltf.nodes:
        if node.mesh is not None and node.skin is not None:
            joints = [gltf.nodes[j].name for j in gltf.skins[node.skin].joints]
            by_entity[node.name] = (_vertices(gltf, node.mesh), joints)
    assert len(by_entity) == 2
    plain = next(v for k, v in by_entity.items() if "plain" in str(k))
    mocap = next(v for k, v in by_entity.items() if "mocap" in str(k))
    assert plain[0] == girl_vertices  # the girl, mesh and all
    assert sorted(mocap[1]) == sorted(bvh_joints)  # the BVH skeleton ...
    assert mocap[0] != girl_vertices  # ... drawn as capsules, not as the girl
