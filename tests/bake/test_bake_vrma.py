"""`bake -o out.vrma` and `--entity`: what the file holds, read back with the spec's
arithmetic (no three-vrm: tests/e2e/test_e2e_vrma.py plays it in the real client), and
the usage errors."""

from __future__ import annotations

import json
from dataclasses import replace
from pathlib import Path
from typing import Any

import bake_synthetic as S
import numpy as np
import pytest
from bake_readback import accessor, load
from click.testing import CliRunner

from mpmlc.bake import bake_timeline
from mpmlc.bake.options import BakeOptions
from mpmlc.cli import main
from mpmlc.diagnostics import Sink
from mpmlc.motion import quat

DIALOGUE = Path(__file__).resolve().parents[2] / "samples" / "presentations" / "dialogue.mpml"


def _bake(*args: str) -> Any:
    return CliRunner().invoke(main, ["bake", str(DIALOGUE), "--no-audio", "--no-color", *args])


def _world(doc: dict[str, Any], rotation: dict[int, np.ndarray],
           translation: dict[int, np.ndarray]) -> tuple[dict[int, np.ndarray],
                                                        dict[int, np.ndarray]]:
    """World rotations and positions of every node (a node's own TRS unless given)."""
    parent = {c: i for i, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    rot: dict[int, np.ndarray] = {}
    pos: dict[int, np.ndarray] = {}

    def visit(i: int) -> None:
        node = doc["nodes"][i]
        q = rotation.get(i, np.array(node.get("rotation", [0.0, 0.0, 0.0, 1.0])))
        t = translation.get(i, np.array(node.get("translation", [0.0, 0.0, 0.0])))
        p = parent.get(i)
        rot[i] = q if p is None else quat.multiply(rot[p], q)
        pos[i] = t if p is None else pos[p] + quat.rotate(rot[p], t)
        for c in node.get("children", []):
            visit(c)
    for i in range(len(doc["nodes"])):
        if i not in parent:
            visit(i)
    return rot, pos


def _channels(doc: dict[str, Any], blob: bytes) -> dict[tuple[int, str], tuple[Any, Any]]:
    anim = doc["animations"][0]
    return {(c["target"]["node"], c["target"]["path"]): (
        accessor(doc, blob, anim["samplers"][c["sampler"]]["input"]).astype(np.float64),
        accessor(doc, blob, anim["samplers"][c["sampler"]]["output"]).astype(np.float64))
        for c in anim["channels"]}


@pytest.fixture(scope="module")
def yuki(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    folder = tmp_path_factory.mktemp("vrma")
    vrma, glb = folder / "yuki.vrma", folder / "yuki.glb"
    for out in (vrma, glb):
        result = _bake("-o", str(out), "--entity", "yuki")
        assert result.exit_code == 0, result.output
    return {"vrma": load(vrma), "glb": load(glb)}


def test_the_vrma_names_every_humanoid_bone_and_expression(yuki: dict[str, Any]) -> None:
    doc, _ = yuki["vrma"]
    assert doc["extensionsUsed"] == ["VRMC_vrm_animation"]
    ext = doc["extensions"]["VRMC_vrm_animation"]
    assert ext["specVersion"] == "1.0"
    bones = ext["humanoid"]["humanBones"]
    assert len(bones) == 52 and "leftThumbMetacarpal" in bones and "leftThumbIntermediate" \
        not in bones
    assert all(doc["nodes"][b["node"]]["name"] == name for name, b in bones.items())
    assert set(ext["expressions"]["preset"]) == {"aa", "ih", "ou", "ee", "oh", "blink"}
    assert set(ext["expressions"]["custom"]) == {"closed"}
    assert "lookAt" not in ext  # no gaze in the timeline
    assert len(doc["nodes"]) == 52 + 7 and "meshes" not in doc and "skins" not in doc


def test_the_vrma_rests_in_the_t_pose_at_the_origin(yuki: dict[str, Any]) -> None:
    doc, _ = yuki["vrma"]
    bones = {k: v["node"] for k, v in doc["extensions"]["VRMC_vrm_animation"]["humanoid"]
             ["humanBones"].items()}
    _, pos = _world(doc, {}, {})
    for side, x in (("left", 1.0), ("right", -1.0)):
        arm = pos[bones[f"{side}Hand"]] - pos[bones[f"{side}UpperArm"]]
        assert np.allclose(arm / np.linalg.norm(arm), [x, 0, 0], atol=1e-6)
    assert pos[bones["hips"]][1] == pytest.approx(0.92, abs=1e-6)  # the girl's hips
    assert np.allclose(pos[bones["hips"]][[0, 2]], 0.0)


def test_the_vrma_channels_point_every_bone_as_the_glb_does(yuki: dict[str, Any]) -> None:
    """VRMC_vrm_animation's arithmetic (what a player does): the normalized world
    rotation of a bone is its world rotation in the file times the inverse of its rest
    world rotation; applied to the bone's T-pose offset from its parent it must point
    where the .glb's joint does, and the hips go where the .glb's go."""
    vrma, vblob = yuki["vrma"]
    glb, gblob = yuki["glb"]
    vch, gch = _channels(vrma, vblob), _channels(glb, gblob)
    bones = {k: v["node"] for k, v in vrma["extensions"]["VRMC_vrm_animation"]["humanoid"]
             ["humanBones"].items()}
    rest_rot, rest_pos = _world(vrma, {}, {})
    joints = {n["name"]: i for i, n in enumerate(glb["nodes"])}
    times = next(iter(vch.values()))[0]
    for frame in np.linspace(0, times.size - 1, 7).round().astype(int):
        vrot, _ = _world(vrma, {n: v[frame] for (n, p), (_, v) in vch.items() if p == "rotation"},
                         {})
        _, gpos = _world(glb, {n: v[frame] for (n, p), (_, v) in gch.items() if p == "rotation"},
                         {n: v[frame] for (n, p), (_, v) in gch.items() if p == "translation"})
        hips = bones["hips"]
        assert np.allclose(vch[(hips, "translation")][1][frame], gpos[joints["hips"]], atol=1e-5)
        for name, node in bones.items():
            parent = next((i for i, n in enumerate(vrma["nodes"]) if node in n.get("children",
                                                                                    [])), None)
            if parent is None:
                continue
            normalized = quat.multiply(vrot[parent], quat.inverse(rest_rot[parent]))
            offset = quat.rotate(normalized, rest_pos[node] - rest_pos[parent])
            joint = name.replace("ThumbProximal", "ThumbIntermediate").replace(
                "ThumbMetacarpal", "ThumbProximal")
            parent_joint = vrma["nodes"][parent]["name"].replace(
                "ThumbProximal", "ThumbIntermediate").replace("ThumbMetacarpal", "ThumbProximal")
            want = gpos[joints[joint]] - gpos[joints[parent_joint]]
            cos = offset @ want / np.linalg.norm(offset) / np.linalg.norm(want)
            assert np.degrees(np.arccos(min(cos, 1.0))) < 0.01, (frame, name)


def test_the_expressions_are_weights_in_x(yuki: dict[str, Any]) -> None:
    doc, blob = yuki["vrma"]
    ext = doc["extensions"]["VRMC_vrm_animation"]["expressions"]
    channels = _channels(doc, blob)
    spoken = 0.0
    for name, entry in (ext["preset"] | ext["custom"]).items():
        _, values = channels[(entry["node"], "translation")]
        assert np.all(values[:, 1:] == 0.0) and 0.0 <= values[:, 0].min() <= 1.0
        assert values[:, 0].max() <= 1.0
        if name in ("aa", "oh"):
            spoken = max(spoken, float(values[:, 0].max()))
    assert spoken > 0.3  # yuki speaks (the phonemes of eSpeak NG or the estimate)


def test_several_agents_need_an_entity_and_nothing_is_written(tmp_path: Path) -> None:
    result = _bake("-o", str(tmp_path / "out.vrma"))
    assert result.exit_code == 1
    assert "error[S270]" in result.output and "yuki, ken" in result.output
    assert "--entity yuki" in result.output
    assert list(tmp_path.iterdir()) == []


def test_an_unknown_entity_is_s271_and_lists_the_agents(tmp_path: Path) -> None:
    result = _bake("-o", str(tmp_path / "out.vrma"), "--entity", "bob", "--format", "json")
    assert result.exit_code == 1
    [diagnostic] = json.loads(result.stdout)
    assert diagnostic["code"] == "S271" and "yuki, ken" in diagnostic["message"]
    assert list(tmp_path.iterdir()) == []


def test_entity_bakes_one_agent_into_a_glb_too(tmp_path: Path) -> None:
    out = tmp_path / "ken.glb"
    assert _bake("-o", str(out), "--entity", "ken").exit_code == 0
    doc, _ = load(out)
    names = {n["name"] for n in doc["nodes"]}
    assert "ken_body" in names and "yuki_body" not in names and "yuki" not in names


def test_an_unknown_output_suffix_is_a_usage_error() -> None:
    result = _bake("-o", "out.txt")
    assert result.exit_code == 2
    assert "must end in .glb, .gltf, .vrm or .vrma" in result.output


def test_a_character_without_humanoid_hips_is_s272(tmp_path: Path) -> None:
    timeline = S.timeline(2.0)
    track = timeline.tracks[0]
    skeleton = replace(track.library.skeleton, names=("a", "b", "c", "d", "e", "f"))
    track = replace(track, library=replace(track.library, skeleton=skeleton))
    sink = Sink()
    out = tmp_path / "out.vrma"
    assert not bake_timeline(replace(timeline, tracks=(track,)), BakeOptions(out), sink)
    assert [d.code.code for d in sink.diagnostics] == ["S272"]
    assert not out.exists()


def test_a_partial_humanoid_writes_the_bones_it_has(tmp_path: Path) -> None:
    out = tmp_path / "out.vrma"
    sink = Sink()
    assert bake_timeline(S.timeline(2.0), BakeOptions(out), sink), sink.diagnostics
    doc, _ = load(out)
    bones = doc["extensions"]["VRMC_vrm_animation"]["humanoid"]["humanBones"]
    assert {"hips", "spine", "chest", "head"} <= set(bones)
