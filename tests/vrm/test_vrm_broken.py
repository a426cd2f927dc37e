"""Broken VRM input (issue 13a): each mistake is its S26x error naming the file, exit 1,
from `validate` and from `bake`, and the bake writes nothing."""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from tests.vrm.vrm_fixtures import edited, vrm0, vrm10

DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="s">
      <Entity type="human" name="ava" resourcePath="broken.vrm"/>
    </Scene>
  </Head>
  <Body startImmediately="t">
    <Task name="t"><Action>ava.gesture("hello")</Action></Task>
  </Body>
</MPML3D>
"""
Change = Callable[[dict[str, Any]], None]


def _ten(doc: dict[str, Any]) -> dict[str, Any]:
    ext: dict[str, Any] = doc["extensions"]["VRMC_vrm"]
    return ext


def _old(doc: dict[str, Any]) -> dict[str, Any]:
    ext: dict[str, Any] = doc["extensions"]["VRM"]
    return ext


def _no_humanoid(doc: dict[str, Any]) -> None:
    del _ten(doc)["humanoid"]


def _no_extension(doc: dict[str, Any]) -> None:
    del doc["extensions"]


def _missing_bone(doc: dict[str, Any]) -> None:
    del _ten(doc)["humanoid"]["humanBones"]["leftLowerArm"]


def _missing_chest_0x(doc: dict[str, Any]) -> None:  # 0.x requires chest and neck
    bones = _old(doc)["humanoid"]["humanBones"]
    bones[:] = [b for b in bones if b["bone"] != "chest"]


def _out_of_range(doc: dict[str, Any]) -> None:
    _ten(doc)["humanoid"]["humanBones"]["rightHand"]["node"] = 999


def _out_of_range_0x(doc: dict[str, Any]) -> None:
    _old(doc)["humanoid"]["humanBones"][3]["node"] = -1


def _both_extensions(doc: dict[str, Any]) -> None:
    doc["extensions"]["VRM"] = {"specVersion": "0.0", "humanoid": {"humanBones": []}}


def _list_in_10(doc: dict[str, Any]) -> None:
    bones = _ten(doc)["humanoid"]["humanBones"]
    _ten(doc)["humanoid"]["humanBones"] = [{"bone": k, "node": v["node"]} for k, v in bones.items()]


def _thumb_0x_in_10(doc: dict[str, Any]) -> None:
    bones = _ten(doc)["humanoid"]["humanBones"]
    bones["leftThumbIntermediate"] = bones.pop("leftThumbProximal")


def _version_00_in_10(doc: dict[str, Any]) -> None:
    _ten(doc)["specVersion"] = "0.0"


def _dict_in_0x(doc: dict[str, Any]) -> None:
    bones = _old(doc)["humanoid"]["humanBones"]
    _old(doc)["humanoid"]["humanBones"] = {b["bone"]: {"node": b["node"]} for b in bones}


def _same_node_twice(doc: dict[str, Any]) -> None:
    bones = _ten(doc)["humanoid"]["humanBones"]
    bones["jaw"] = {"node": bones["head"]["node"]}


def _bone_twice_0x(doc: dict[str, Any]) -> None:
    bones = _old(doc)["humanoid"]["humanBones"]
    bones.append(dict(bones[0]))


def _not_below_hips(doc: dict[str, Any]) -> None:
    body = next(i for i, n in enumerate(doc["nodes"]) if "mesh" in n)
    _ten(doc)["humanoid"]["humanBones"]["jaw"] = {"node": body}


def _bind_missing_node(doc: dict[str, Any]) -> None:
    _ten(doc)["expressions"]["preset"]["aa"]["morphTargetBinds"][0]["node"] = 3  # no mesh


def _bind_missing_target(doc: dict[str, Any]) -> None:
    _ten(doc)["expressions"]["preset"]["blink"]["morphTargetBinds"][0]["index"] = 40


def _bind_missing_mesh_0x(doc: dict[str, Any]) -> None:
    _old(doc)["blendShapeMaster"]["blendShapeGroups"][0]["binds"][0]["mesh"] = 7


CASES: list[tuple[str, str, Change, str, str]] = [
    ("10", "no humanoid", _no_humanoid, "S262", "has no humanoid"),
    ("10", "no VRM extension", _no_extension, "S262", "neither VRMC_vrm nor VRM"),
    ("10", "a required bone missing", _missing_bone, "S263", "leftLowerArm"),
    ("0x", "0.x requires chest", _missing_chest_0x, "S263", "chest"),
    ("10", "a bone index out of range", _out_of_range, "S264", "node 999"),
    ("0x", "a 0.x bone index out of range", _out_of_range_0x, "S264", "node -1"),
    ("10", "both extensions", _both_extensions, "S265", "both the VRM 1.0"),
    ("10", "a 0.x bone list in VRMC_vrm", _list_in_10, "S265", "a list of {bone, node}"),
    ("10", "a 0.x thumb name in 1.0", _thumb_0x_in_10, "S265", "leftThumbIntermediate"),
    ("10", "specVersion 0.0 in VRMC_vrm", _version_00_in_10, "S265", "'0.0'"),
    ("0x", "a 1.0 bone object in VRM", _dict_in_0x, "S265", "an object of bone name"),
    ("10", "one node two bones", _same_node_twice, "S264", "both the humanoid bone"),
    ("0x", "a bone twice", _bone_twice_0x, "S264", "given twice"),
    ("10", "a bone outside the hips", _not_below_hips, "S264", "not below its hips"),
    ("10", "a bind to a node without mesh", _bind_missing_node, "S266", "node 3"),
    ("10", "a bind to a missing morph target", _bind_missing_target, "S266", "target 40"),
    ("0x", "a 0.x bind to a missing mesh", _bind_missing_mesh_0x, "S266", "mesh 7"),
]


@pytest.fixture(scope="module")
def sources(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Path]:
    here = tmp_path_factory.mktemp("sources")
    return {"10": vrm10(here / "a10.vrm"), "0x": vrm0(here / "a0.vrm")}


def _run(folder: Path) -> None:
    (folder / "show.mpml").write_text(DOCUMENT, encoding="utf-8")


def _check(folder: Path, code: str, words: str) -> None:
    runner = CliRunner()
    for command in (["validate"], ["bake", "-o", str(folder / "out.vrm")],
                    ["bake", "-o", str(folder / "out.glb")]):
        result = runner.invoke(main, [command[0], str(folder / "show.mpml"), *command[1:],
                                      "--format", "json"])
        assert result.exit_code == 1, (command, result.stdout)
        found = [d for d in json.loads(result.stdout) if d["code"] == code]
        assert len(found) == 1, (command, result.stdout)
        assert "broken.vrm" in found[0]["message"] and words in found[0]["message"]
        assert found[0]["hint"]
        assert found[0]["span"]["line"] == 5  # the entity
    assert not (folder / "out.vrm").exists() and not (folder / "out.glb").exists()


@pytest.mark.parametrize(("source", "what", "change", "code", "words"), CASES,
                         ids=[c[1] for c in CASES])
def test_a_broken_vrm_is_its_error(tmp_path: Path, sources: dict[str, Path], source: str,
                                   what: str, change: Change, code: str, words: str) -> None:
    edited(sources[source], tmp_path / "broken.vrm", change)
    _run(tmp_path)
    _check(tmp_path, code, words)


def test_a_vrm_that_is_not_a_glb(tmp_path: Path) -> None:
    (tmp_path / "broken.vrm").write_text('{"asset": {"version": "2.0"}}', encoding="utf-8")
    _run(tmp_path)
    _check(tmp_path, "S261", "not a binary glTF")
