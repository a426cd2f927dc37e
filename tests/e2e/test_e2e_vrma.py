"""VRM Animation out, in the real client: three-vrm and three-vrm-animation in node.

One agent of the two-agent dialogue is baked twice through the CLI, to a .glb and to a
.vrma (--entity yuki). three-vrm loads the avatars (the shipped girl.vrm and ken.vrm,
else fixtures made from girl.glb: vrm_fixture.py), plays the .vrma on each, and the
world directions of its normalized humanoid bones are compared with what three.js
shows of the same agent in the .glb, at 12 frame times (half of them spread over the
presentation, half where she speaks); the expression weights with the .glb's morph
target weights; ken's directions with the girl's.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pygltflib
import pytest
from e2e_support import HERE, REPO, node_client, run_json
from vrm_fixture import avatar_path

pytestmark = pytest.mark.slow  # real clients

DIALOGUE = REPO / "samples" / "presentations" / "dialogue.mpml"
REQUIRED_BONES = ("hips", "spine", "head", "leftUpperArm", "leftLowerArm", "leftHand",
                  "rightUpperArm", "rightLowerArm", "rightHand", "leftUpperLeg",
                  "leftLowerLeg", "leftFoot", "rightUpperLeg", "rightLowerLeg", "rightFoot")
EXPRESSIONS = ("aa", "ih", "ou", "ee", "oh", "blink", "closed")
# VRM 1.0's humanoid hierarchy, for the bones of the bundled skeleton (child: parent)
_V1_TO_JOINT = {f"{s}Thumb{new}": f"{s}Thumb{old}" for s in ("left", "right")
                for new, old in (("Metacarpal", "Proximal"), ("Proximal", "Intermediate"))}
# bones whose T-pose direction VRM fixes (along the limb), for the ken-versus-girl check
LIMBS = tuple(f"{s}{p}" for s in ("left", "right") for p in (
    "UpperArm", "LowerArm", "UpperLeg", "LowerLeg", "IndexProximal", "IndexIntermediate",
    "MiddleProximal", "MiddleIntermediate"))
_LIMB_CHILD = {"UpperArm": "LowerArm", "LowerArm": "Hand", "UpperLeg": "LowerLeg",
               "LowerLeg": "Foot", "IndexProximal": "IndexIntermediate",
               "IndexIntermediate": "IndexDistal", "MiddleProximal": "MiddleIntermediate",
               "MiddleIntermediate": "MiddleDistal"}


def _bake(out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "mpmlc", "bake", str(DIALOGUE), "-o", str(out),
                           "--no-audio", *extra], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def bakes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    node_client()
    folder = tmp_path_factory.mktemp("vrma")
    glb, vrma = folder / "dialogue.glb", folder / "yuki.vrma"
    for out, extra in ((glb, ()), (vrma, ("--entity", "yuki"))):
        proc = _bake(out, *extra)
        assert proc.returncode == 0, proc.stderr
    return {"folder": folder, "glb": glb, "vrma": vrma, "times": _sample_times(glb)}


def _sample_times(glb: Path) -> list[float]:
    """12 key times of the .glb: 6 spread over it, 6 where yuki's mouth is most open."""
    gltf = pygltflib.GLTF2().load(str(glb))
    blob = gltf.binary_blob()

    def read(index: int) -> np.ndarray:
        acc = gltf.accessors[index]
        view = gltf.bufferViews[acc.bufferView]
        start = view.byteOffset + (acc.byteOffset or 0)
        return np.frombuffer(blob, np.float32, acc.count * {"SCALAR": 1, "VEC3": 3,
                                                            "VEC4": 4}[acc.type], start)
    anim = gltf.animations[0]
    body = next(i for i, n in enumerate(gltf.nodes) if n.name == "yuki_body")
    channel = next(c for c in anim.channels if c.target.node == body and c.target.path == "weights")
    sampler = anim.samplers[channel.sampler]
    keys = read(sampler.input).astype(np.float64)
    weights = read(sampler.output).reshape(keys.shape[0], -1)
    spread = np.linspace(0, keys.shape[0] - 1, 6).round().astype(int)
    speaking = np.argsort(-weights[:, :5].sum(axis=1), kind="stable")
    chosen = [int(i) for i in speaking if i not in spread][:6]
    assert weights[chosen[-1], :5].sum() > 0.1  # she does speak at all six
    return [float(keys[i]) for i in sorted({*spread.tolist(), *chosen})]


def _play(avatar: Path, vrma: Path, times: list[float]) -> dict[str, Any]:
    out: dict[str, Any] = run_json([node_client(), str(HERE / "three_vrm.mjs"), "play",
                                    str(avatar), str(vrma), *map(repr, times)])
    return out


def _glb_positions(glb: Path, entity: str, times: list[float]) -> dict[str, np.ndarray]:
    """three.js's world positions of the entity's joints: joint name -> (T, 3)."""
    nodes = run_json([node_client(), str(HERE / "three_vrm.mjs"), "glb", str(glb),
                      *map(repr, times)])["nodes"]
    root = next(i for i, n in nodes.items() if n["name"] == entity)
    out: dict[str, np.ndarray] = {}
    for i, n in nodes.items():
        up = n["parent"]
        while up is not None and str(up) != root:
            up = nodes[str(up)]["parent"]
        if up is not None:
            out[n["name"]] = np.array(n["p"])
    return out


def _angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a = a / np.linalg.norm(a, axis=-1, keepdims=True)
    b = b / np.linalg.norm(b, axis=-1, keepdims=True)
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


def _pairs(played: dict[str, Any]) -> list[tuple[str, str]]:
    """(parent, child) of every humanoid bone with a humanoid parent in the avatar."""
    from mpmlc.vrm.bones import present_parent

    bones = played["normalized"]
    return [(p, b) for b in bones if (p := present_parent(b, bones)) is not None]


@pytest.mark.parametrize("who", ["girl", "ken"])
def test_three_vrm_loads_the_avatar(who: str, bakes: dict[str, Any]) -> None:
    avatar, _ = avatar_path(who, bakes["folder"])
    info = run_json([node_client(), str(HERE / "three_vrm.mjs"), "avatar", str(avatar)])
    assert info["metaVersion"] == "1"
    assert set(REQUIRED_BONES) <= set(info["bones"]), info["bones"]
    assert {"aa", "ih", "ou", "ee", "oh", "blink"} <= set(info["expressions"])
    rest = {b: np.array(p) for b, p in info["rest"].items()}
    for side, x in (("left", 1.0), ("right", -1.0)):  # a T-pose: arms out along x
        arm = rest[f"{side}Hand"] - rest[f"{side}UpperArm"]
        assert _angle(arm, np.array([x, 0.0, 0.0])) < 2.0, (side, arm)
        leg = rest[f"{side}Foot"] - rest[f"{side}UpperLeg"]
        assert _angle(leg, np.array([0.0, -1.0, 0.0])) < 2.0, (side, leg)


@pytest.mark.parametrize("who", ["girl", "ken"])
def test_the_vrma_on_the_avatar_points_every_bone_as_the_glb_does(
        who: str, bakes: dict[str, Any]) -> None:
    avatar, _ = avatar_path(who, bakes["folder"])
    times = bakes["times"]
    assert len(times) == 12
    played = _play(avatar, bakes["vrma"], times)
    assert played["warnings"] == []
    assert {"hips", *LIMBS} <= set(played["humanBones"])
    glb = _glb_positions(bakes["glb"], "yuki", times)
    worst = {}
    for parent, child in _pairs(played):
        normalized = (np.array(played["normalized"][child])
                      - np.array(played["normalized"][parent]))
        joint_parent = _V1_TO_JOINT.get(parent, parent)
        joint_child = _V1_TO_JOINT.get(child, child)
        baked = glb[joint_child] - glb[joint_parent]
        worst[f"{parent}->{child}"] = float(np.max(_angle(normalized, baked)))
    assert len(worst) >= 50
    assert max(worst.values()) < 2.0, sorted(worst.items(), key=lambda kv: -kv[1])[:5]


def test_the_vrma_expressions_are_the_glb_morph_weights(bakes: dict[str, Any]) -> None:
    avatar, _ = avatar_path("girl", bakes["folder"])
    times = bakes["times"]
    played = _play(avatar, bakes["vrma"], times)
    morph = run_json([node_client(), str(HERE / "three_morph.mjs"), str(bakes["glb"]),
                      *map(repr, times)])["meshes"]["yuki_body_1"]
    for name in EXPRESSIONS:
        got, want = np.array(played["expressions"][name]), np.array(morph[name])
        assert np.max(np.abs(got - want)) < 1e-3, (name, got, want)
    assert max(max(played["expressions"][v]) for v in ("aa", "ih", "ou", "ee", "oh")) > 0.3


def test_the_same_vrma_on_ken_and_on_the_girl_points_the_limbs_alike(
        bakes: dict[str, Any]) -> None:
    times = bakes["times"]
    girl = _play(avatar_path("girl", bakes["folder"])[0], bakes["vrma"], times)
    ken = _play(avatar_path("ken", bakes["folder"])[0], bakes["vrma"], times)
    for bone in LIMBS:
        side = "left" if bone.startswith("left") else "right"
        child = side + _LIMB_CHILD[bone.removeprefix(side)]
        a = np.array(girl["normalized"][child]) - np.array(girl["normalized"][bone])
        b = np.array(ken["normalized"][child]) - np.array(ken["normalized"][bone])
        assert np.max(_angle(a, b)) < 2.0, bone


def test_the_validator_finds_no_error_in_the_vrma(bakes: dict[str, Any]) -> None:
    report = run_json([node_client(), str(HERE / "validate.mjs"), str(bakes["vrma"])])
    issues = report["issues"]
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]
    unsupported = [m for m in issues["messages"] if m["code"] == "UNSUPPORTED_EXTENSION"]
    assert [m["message"].split("'")[1] for m in unsupported] == ["VRMC_vrm_animation"]
    data = json.loads(_json_chunk(bakes["vrma"]))
    assert data["extensionsUsed"] == ["VRMC_vrm_animation"]
    assert data["extensions"]["VRMC_vrm_animation"]["specVersion"] == "1.0"


def _json_chunk(path: Path) -> bytes:
    raw = path.read_bytes()
    length = int.from_bytes(raw[12:16], "little")
    return raw[20:20 + length]
