"""A VRM avatar as an entity's model (issue 13, part a): the bake keeps the avatar's file
(meshes, materials with their extensions, textures, the VRM extension) and adds the
animation; its poses are the girl's (world bone directions, by FK from the files); its
mouth moves through its aa ih ou ee oh expressions and blinks through blink."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from tests.vrm.gltf_fk import World, load, vrm_bones
from tests.vrm.vrm_fixtures import MORPHS, edited, read_glb, vrm0, vrm10

DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="s">
      <Entity type="human" name="ava" resourcePath="{model}">{place}</Entity>{other}
    </Scene>
  </Head>
  <Body startImmediately="t">
    <Task name="t" priority="0">
      <Action>ava.gesture("hello")</Action>
      <Action>ava.speak("Hello there, how are you?")</Action>
      <Action>ava.gesture("point")</Action>
    </Task>
  </Body>
</MPML3D>
"""
# pairs of humanoid bones whose world direction (from the first to the second) is compared
PAIRS = (("hips", "spine"), ("spine", "neck"), ("neck", "head"),
         ("leftUpperArm", "leftLowerArm"), ("leftLowerArm", "leftHand"),
         ("leftHand", "leftMiddleProximal"), ("rightUpperArm", "rightLowerArm"),
         ("rightLowerArm", "rightHand"), ("rightHand", "rightIndexProximal"),
         ("leftUpperLeg", "leftLowerLeg"), ("rightLowerLeg", "rightFoot"))


@pytest.fixture(scope="module")
def folder(tmp_path_factory: pytest.TempPathFactory) -> Path:
    here = tmp_path_factory.mktemp("vrm")
    vrm10(here / "girl10.vrm")
    vrm0(here / "girl0.vrm")
    return here


def bake(folder: Path, model: str, out: str, place: str = "", other: str = "",
         entity: str | None = None) -> tuple[int, str, Path]:
    doc = folder / f"{Path(out).stem}.mpml"
    doc.write_text(DOCUMENT.format(model=model, place=place, other=other), encoding="utf-8")
    target = folder / out
    choose = ["--entity", entity] if entity else []
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(target), "--tolerance", "0",
                                       "-v", "--format", "json", *choose])
    return result.exit_code, result.stdout, target


@pytest.fixture(scope="module")
def girl_bake(folder: Path) -> Path:
    code, out, path = bake(folder, "girl", "girl.glb")
    assert code == 0, out
    return path


def _times(path: Path) -> np.ndarray:
    doc, blob = load(path)
    from tests.vrm.gltf_fk import accessor

    keys = accessor(doc, blob, doc["animations"][0]["samplers"][0]["input"])[:, 0]
    return keys[np.linspace(0, keys.size - 1, 24).round().astype(int)]


def _directions(world: World, bones: dict[str, int]) -> np.ndarray:
    d = np.stack([world.pos[:, bones[b]] - world.pos[:, bones[a]] for a, b in PAIRS], axis=1)
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def _angles(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def _kept(source: dict[str, Any], baked: dict[str, Any]) -> None:
    """Everything of the avatar's file is in the output, as it was."""
    for key in ("meshes", "materials", "textures", "images", "samplers", "skins", "nodes"):
        assert baked.get(key, [])[:len(source.get(key, []))] == source.get(key, []), key
    assert baked["extensions"] == source["extensions"]
    assert set(source["extensionsUsed"]) <= set(baked["extensionsUsed"])


_PRESETS_0X = {"a": "aa", "i": "ih", "u": "ou", "e": "ee", "o": "oh", "blink": "blink"}


def mouth_binds(doc: dict[str, Any]) -> dict[str, tuple[int, int]]:
    """(node, morph target) of each of aa ih ou ee oh blink, as the file's VRM says."""
    ext = doc["extensions"]
    if "VRMC_vrm" in ext:
        preset = ext["VRMC_vrm"]["expressions"]["preset"]
        return {n: (preset[n]["morphTargetBinds"][0]["node"],
                    preset[n]["morphTargetBinds"][0]["index"]) for n in _PRESETS_0X.values()}
    out = {}
    for group in ext["VRM"]["blendShapeMaster"]["blendShapeGroups"]:
        if group["presetName"] in _PRESETS_0X:
            bind = group["binds"][0]
            node = next(i for i, n in enumerate(doc["nodes"]) if n.get("mesh") == bind["mesh"])
            out[_PRESETS_0X[group["presetName"]]] = (node, bind["index"])
    return out


BUNDLED = Path(__file__).resolve().parents[2] / "mpmlc" / "resources" / "girl" / "girl.vrm"
# (model, output, largest angle in degrees from the girl's bake): the test avatars are the
# girl's own rest, so their poses are hers to float rounding; the bundled girl.vrm rests
# in VRM's T-pose, re-posed vertex for vertex (its middle finger's root sits a few mm
# thumbwards, so the hand's direction differs a little)
CASES = [("girl10.vrm", "out10.vrm", 0.05), ("girl10.vrm", "out10.glb", 0.05),
         ("girl0.vrm", "out0.vrm", 0.05), ("girl0.vrm", "out0.glb", 0.05),
         ("girl/girl.vrm", "bundled.vrm", 2.0)]


@pytest.mark.parametrize(("model", "out", "largest"), CASES, ids=[c[1] for c in CASES])
def test_the_bake_keeps_the_avatar_and_plays_the_girls_gestures(
        folder: Path, girl_bake: Path, model: str, out: str, largest: float) -> None:
    source_path = BUNDLED if model.startswith("girl/") else folder / model
    if not source_path.is_file():
        pytest.skip(f"{source_path} is not there (it comes with issue 13c)")
    code, report, path = bake(folder, model, out)
    assert code == 0, report
    source, _ = read_glb(source_path)
    baked, blob = load(path)
    _kept(source, baked)
    if model == "girl10.vrm":  # the texture and the material extensions, kept
        assert baked["materials"][0]["pbrMetallicRoughness"]["baseColorTexture"] == {"index": 0}
        assert baked["materials"][1]["extensions"]["VRMC_materials_mtoon"]["specVersion"] == "1.0"
        view = baked["bufferViews"][baked["images"][0]["bufferView"]]
        png = blob[view["byteOffset"]:view["byteOffset"] + view["byteLength"]]
        assert png.startswith(b"\x89PNG")
    times = _times(girl_bake)
    girl = World(girl_bake, times)
    avatar = World(path, times)
    expected = _directions(girl, girl.by_name())
    got = _directions(avatar, vrm_bones(baked))
    if out == "out0.vrm":  # a VRM 0.x file faces -Z: the girl turned half a turn about Y
        expected = expected * np.array([-1.0, 1.0, -1.0])
    assert np.max(_angles(got, expected)) < largest
    # the mouth: the expressions' binds carry the girl's own viseme and blink weights
    (girl_weights,) = girl.weights.values()
    for name, (node, index) in mouth_binds(baked).items():
        np.testing.assert_allclose(avatar.weights[node][:, index],
                                   girl_weights[:, MORPHS.index(name)], atol=1e-6)
    assert np.max(girl_weights[:, MORPHS.index("aa")]) > 0.5
    assert np.max(girl_weights[:, MORPHS.index("blink")]) > 0.5
    if model != "girl/girl.vrm":
        (weights,) = avatar.weights.values()
        assert np.all(weights[:, MORPHS.index("closed")] == 0)  # no expression binds it


def test_a_glb_scene_places_the_avatar_and_keeps_the_other_agents(folder: Path) -> None:
    other = ('\n      <Entity type="human" name="yuki" resourcePath="girl">'
             '<Property name="position">1, 0, 0</Property></Entity>')
    code, report, path = bake(folder, "girl0.vrm", "pair.glb",
                              '<Property name="position">-1, 0, 0</Property>', other)
    assert code == 0, report
    doc, _ = load(path)
    source, _ = read_glb(folder / "girl0.vrm")
    _kept(source, doc)
    ava = next(n for n in doc["nodes"] if n.get("name") == "ava")
    assert ava["translation"] == [-1.0, 0.0, 0.0]
    np.testing.assert_allclose(ava["rotation"], [0, 1, 0, 0], atol=1e-12)  # 0.x turned
    assert any(n.get("name") == "yuki" for n in doc["nodes"])
    assert len(doc["skins"]) == 2  # the avatar's and the girl's


def test_a_vrm_output_needs_one_vrm_avatar(folder: Path) -> None:
    code, report, path = bake(folder, "girl", "girl.vrm")
    assert code == 1 and not path.exists()
    (d,) = [d for d in json.loads(report) if d["code"] == "S267"]
    assert "agent is ava (girl.glb: not a VRM)" in d["message"]
    other = '\n      <Entity type="human" name="yuki" resourcePath="girl"/>'
    code, report, path = bake(folder, "girl10.vrm", "two.vrm", other=other)
    assert code == 1 and not path.exists()
    assert "S270" in report  # a .vrm holds one agent: --entity chooses it
    code, report, path = bake(folder, "girl10.vrm", "two.vrm", other=other, entity="yuki")
    assert code == 1 and not path.exists() and "S267" in report
    code, report, path = bake(folder, "girl10.vrm", "two.vrm", other=other, entity="ava")
    assert code == 0, report
    doc, _ = load(path)
    _kept(read_glb(folder / "girl10.vrm")[0], doc)
    assert not any(n.get("name", "").startswith("yuki") for n in doc["nodes"])


def test_a_second_vrm_avatar_is_a_plain_body_with_a_note(folder: Path) -> None:
    other = ('\n      <Entity type="human" name="two" resourcePath="girl0.vrm">'
             '<Property name="position">1, 0, 0</Property></Entity>')
    code, report, path = bake(folder, "girl10.vrm", "twovrm.glb", other=other)
    assert code == 0, report
    assert "S268" in report
    doc, _ = load(path)
    source, _ = read_glb(folder / "girl10.vrm")
    _kept(source, doc)
    assert any(n.get("name") == "two_body" for n in doc["nodes"])


def _rotated_nodes(path: Path) -> set[str]:
    doc, _ = load(path)
    return {doc["nodes"][c["target"]["node"]].get("name", "") for c in
            doc["animations"][0]["channels"] if c["target"]["path"] == "rotation"}


def test_a_sidecar_bone_map_wins_over_the_file(folder: Path) -> None:
    """The file maps leftHand to J_Bip_LeftHand; a bone map beside it names the middle
    finger's root the hand instead: the hand joint keeps its rest (no channel), and a
    mistake in the map is LP004 as for any model."""
    side = folder / "side"
    side.mkdir()
    vrm10(side / "girl10.vrm")
    code, report, plain = bake(side, "girl10.vrm", "plain.glb")
    assert code == 0, report
    assert "J_Bip_LeftHand" in _rotated_nodes(plain)
    (side / "girl10.bones.xml").write_text(
        '<BoneMap version="1.0"><Bone humanoid="leftHand" joint="J_Bip_LeftMiddleProximal"/>'
        '</BoneMap>', encoding="utf-8")
    code, report, mapped = bake(side, "girl10.vrm", "mapped.glb")
    assert code == 0, report
    rotated = _rotated_nodes(mapped)
    assert "J_Bip_LeftHand" not in rotated and "J_Bip_LeftMiddleProximal" in rotated
    (side / "girl10.bones.xml").write_text(
        '<BoneMap version="1.0"><Bone humanoid="neck" joint="J_Bip_Neck"/>'
        '<Bone humanoid="jaw" joint="J_Bip_Neck"/></BoneMap>', encoding="utf-8")
    code, report, out = bake(side, "girl10.vrm", "side.glb")
    assert code == 1 and "LP004" in report and "named twice" in report and not out.exists()
    checked = CliRunner().invoke(main, ["validate", str(side / "side.mpml")])
    assert checked.exit_code == 1 and "LP004" in checked.output, checked.output
    assert "joint 'J_Bip_Neck' is named twice" in checked.output


KEN = BUNDLED.parents[1] / "ken" / "ken.vrm"


def test_ken_as_a_vrm_moves_as_ken_as_a_glb(folder: Path) -> None:
    """ken.vrm is ken.glb with the VRM extension, and a Root node above the hips: the
    bake onto the VRM (the humanoid from the file, the skeleton from the hips down, the
    Root's transform taken off the hips' channels) poses him as the bake onto the GLB
    (its joints guessed by name, the Root in the skeleton)."""
    if not KEN.is_file():
        pytest.skip(f"{KEN} is not there (it comes with issue 13c)")
    code, report, glb = bake(folder, "ken", "ken.glb")
    assert code == 0, report
    code, report, vrm = bake(folder, "ken/ken.vrm", "ken.vrm")
    assert code == 0, report
    times = _times(glb)
    plain, avatar = World(glb, times), World(vrm, times)
    bones = vrm_bones(avatar.doc)
    names = plain.by_name()
    by_name = {b: names[avatar.doc["nodes"][n]["name"]] for b, n in bones.items()}
    assert np.max(_angles(_directions(avatar, bones), _directions(plain, by_name))) < 1e-3
    np.testing.assert_allclose(avatar.pos[:, bones["hips"]], plain.pos[:, by_name["hips"]],
                               atol=1e-6)
    _kept(read_glb(KEN)[0], avatar.doc)


def test_a_vrm_avatar_speaks_through_its_expressions_not_also_its_jaw(folder: Path) -> None:
    """An avatar whose mouth expressions bind morph targets of its own names (VRoid's
    Fcl_MTH_A, ...) and whose humanoid has a jaw: the mouth moves by the expressions
    only, in the .vrm and in the .vrma alike. The .vrma used to decide by the mesh's
    target names and opened the jaw on top of the aa expression."""
    vroid = {"aa": "Fcl_MTH_A", "ih": "Fcl_MTH_I", "ou": "Fcl_MTH_U", "ee": "Fcl_MTH_E",
             "oh": "Fcl_MTH_O", "closed": "Fcl_MTH_Close", "blink": "Fcl_EYE_Close"}

    def jawed(doc: dict[str, Any]) -> None:
        mesh = doc["meshes"][0]
        mesh["extras"]["targetNames"] = [vroid[n] for n in mesh["extras"]["targetNames"]]
        head = next(i for i, n in enumerate(doc["nodes"]) if n.get("name") == "J_Bip_Head")
        doc["nodes"].append({"name": "J_Bip_Jaw", "translation": [0.0, 0.02, 0.03]})
        doc["nodes"][head].setdefault("children", []).append(len(doc["nodes"]) - 1)
        doc["extensions"]["VRMC_vrm"]["humanoid"]["humanBones"]["jaw"] = {
            "node": len(doc["nodes"]) - 1}

    edited(folder / "girl10.vrm", folder / "jawed.vrm", jawed)
    for out in ("jawed_out.vrm", "jawed_out.vrma"):
        code, stdout, target = bake(folder, str(folder / "jawed.vrm"), out)
        assert code == 0, stdout
        doc, _ = read_glb(target)
        jaw = next(i for i, n in enumerate(doc["nodes"]) if n.get("name") in ("J_Bip_Jaw", "jaw"))
        moved = [c for a in doc["animations"] for c in a["channels"]
                 if c["target"].get("node") == jaw]
        assert moved == [], out
