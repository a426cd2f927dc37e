"""VRM Animation out, in the real client: three-vrm and three-vrm-animation in node.

Two agents of a dialogue (vrma_dialogue.mpml: yuki is the bundled girl, ken the bundled
ken, onto whom the girl's gestures are retargeted) are baked through the CLI to one .glb
and to a .vrma each (--entity). three-vrm loads the shipped girl.vrm and ken.vrm, plays
each .vrma on each avatar, and the world directions of the normalized humanoid bones
are compared with what three.js shows of the same agent in the .glb at 12 frame times
(half spread over the presentation, half where the agent speaks); the expression
weights with the .glb's morph target weights; ken's directions with the girl's.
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

from mpmlc.vrm.bones import present_parent

pytestmark = pytest.mark.slow  # real clients

DOCUMENT = HERE / "vrma_dialogue.mpml"
AVATARS = {who: REPO / "mpmlc" / "resources" / who / f"{who}.vrm" for who in ("girl", "ken")}
AGENTS = ("yuki", "ken")
REQUIRED_BONES = ("hips", "spine", "head", "leftUpperArm", "leftLowerArm", "leftHand",
                  "rightUpperArm", "rightLowerArm", "rightHand", "leftUpperLeg",
                  "leftLowerLeg", "leftFoot", "rightUpperLeg", "rightLowerLeg", "rightFoot")
EXPRESSIONS = ("aa", "ih", "ou", "ee", "oh", "blink", "closed")
_V1_TO_JOINT = {f"{s}Thumb{new}": f"{s}Thumb{old}" for s in ("left", "right")
                for new, old in (("Metacarpal", "Proximal"), ("Proximal", "Intermediate"))}
# each bone and the child it points at (VRM 1.0 names): the spine, limbs, fingers, feet
BONE_CHILD = {"hips": "spine", "spine": "chest", "chest": "upperChest", "upperChest": "neck",
              "neck": "head"}
for _s in ("left", "right"):
    BONE_CHILD.update({f"{_s}{a}": f"{_s}{b}" for a, b in (
        ("Shoulder", "UpperArm"), ("UpperArm", "LowerArm"), ("LowerArm", "Hand"),
        ("Hand", "MiddleProximal"), ("UpperLeg", "LowerLeg"), ("LowerLeg", "Foot"),
        ("Foot", "Toes"), ("ThumbMetacarpal", "ThumbProximal"),
        ("ThumbProximal", "ThumbDistal"))})
    for _f in ("Index", "Middle", "Ring", "Little"):
        BONE_CHILD.update({f"{_s}{_f}Proximal": f"{_s}{_f}Intermediate",
                           f"{_s}{_f}Intermediate": f"{_s}{_f}Distal"})


def _bake(out: Path, *extra: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "mpmlc", "bake", str(DOCUMENT), "-o", str(out),
                           "--no-audio", *extra], capture_output=True, text=True, timeout=300)


@pytest.fixture(scope="module")
def bakes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Any]:
    node_client()
    folder = tmp_path_factory.mktemp("vrma")
    glb = folder / "dialogue.glb"
    outs = [(glb, ())] + [(folder / f"{a}.vrma", ("--entity", a)) for a in AGENTS]
    for out, extra in outs:
        proc = _bake(out, *extra)
        assert proc.returncode == 0, proc.stderr
    return {"folder": folder, "glb": glb, **{a: folder / f"{a}.vrma" for a in AGENTS},
            "times": {a: _sample_times(glb, a) for a in AGENTS}}


def _sample_times(glb: Path, agent: str) -> list[float]:
    """12 key times of the .glb: 6 spread over it, 6 where the agent's mouth is most open."""
    gltf = pygltflib.GLTF2().load(str(glb))
    blob = gltf.binary_blob()

    def read(index: int) -> np.ndarray:
        acc = gltf.accessors[index]
        view = gltf.bufferViews[acc.bufferView]
        start = view.byteOffset + (acc.byteOffset or 0)
        return np.frombuffer(blob, np.float32, acc.count * {"SCALAR": 1, "VEC3": 3,
                                                            "VEC4": 4}[acc.type], start)
    anim = gltf.animations[0]
    body = next(i for i, n in enumerate(gltf.nodes) if n.name == f"{agent}_body")
    channel = next(c for c in anim.channels if c.target.node == body and c.target.path == "weights")
    sampler = anim.samplers[channel.sampler]
    keys = read(sampler.input).astype(np.float64)
    weights = read(sampler.output).reshape(keys.shape[0], -1)
    spread = np.linspace(0, keys.shape[0] - 1, 6).round().astype(int)
    speaking = np.argsort(-weights[:, :5].sum(axis=1), kind="stable")
    chosen = [int(i) for i in speaking if i not in spread][:6]
    assert weights[chosen[-1], :5].sum() > 0.1  # the agent does speak at all six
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
    for n in nodes.values():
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
    bones = played["normalized"]
    return [(p, b) for b in bones if (p := present_parent(b, bones)) is not None]


def _worst(played: dict[str, Any], glb: dict[str, np.ndarray],
           pairs: list[tuple[str, str]]) -> dict[str, float]:
    """Per (bone, child): the largest angle, in degrees, over the times between the
    normalized bone's direction on the avatar and the joint's in the .glb."""
    worst = {}
    for bone, child in pairs:
        normalized = np.array(played["normalized"][child]) - np.array(played["normalized"][bone])
        baked = glb[_V1_TO_JOINT.get(child, child)] - glb[_V1_TO_JOINT.get(bone, bone)]
        worst[f"{bone}->{child}"] = float(np.max(_angle(normalized, baked)))
    return worst


@pytest.mark.parametrize("who", ["girl", "ken"])
def test_three_vrm_loads_the_shipped_avatar(who: str) -> None:
    info = run_json([node_client(), str(HERE / "three_vrm.mjs"), "avatar", str(AVATARS[who])])
    assert info["warnings"] == []
    assert info["metaVersion"] == "1"
    assert set(REQUIRED_BONES) <= set(info["bones"]), info["bones"]
    assert set(EXPRESSIONS) <= set(info["expressions"])
    rest = {b: np.array(p) for b, p in info["rest"].items()}
    for side, x in (("left", 1.0), ("right", -1.0)):  # a T-pose: arms out along x
        arm = rest[f"{side}Hand"] - rest[f"{side}UpperArm"]
        assert _angle(arm, np.array([x, 0.0, 0.0])) < 1.0, (side, arm)
        leg = rest[f"{side}Foot"] - rest[f"{side}UpperLeg"]
        assert _angle(leg, np.array([0.0, -1.0, 0.0])) < 2.0, (side, leg)


@pytest.mark.parametrize("agent", AGENTS)
@pytest.mark.parametrize("who", ["girl", "ken"])
def test_the_vrma_points_the_bones_of_each_avatar_as_the_glb_does(
        agent: str, who: str, bakes: dict[str, Any]) -> None:
    """Every bone's direction towards its child, on both avatars; on the avatar of the
    agent's own character (yuki is the girl) every offset of a bone from its parent too."""
    times = bakes["times"][agent]
    assert len(times) == 12
    played = _play(AVATARS[who], bakes[agent], times)
    assert played["warnings"] == []
    assert len(played["humanBones"]) == 52
    glb = _glb_positions(bakes["glb"], agent, times)
    own = (agent, who) in (("yuki", "girl"), ("ken", "ken"))
    worst = _worst(played, glb, list(BONE_CHILD.items()))
    assert len(worst) == 39
    assert max(worst.values()) < 2.0, sorted(worst.items(), key=lambda kv: -kv[1])[:5]
    if own:  # the same hips height: the hips go where the .glb's go
        hips = np.array(played["normalized"]["hips"])
        assert np.max(np.linalg.norm(hips - glb["hips"], axis=-1)) < 1e-3
        worst = _worst(played, glb, _pairs(played))
        assert len(worst) == 51
    assert max(worst.values()) < 2.0, sorted(worst.items(), key=lambda kv: -kv[1])[:5]


@pytest.mark.parametrize("agent", AGENTS)
def test_the_vrma_expressions_are_the_glb_morph_weights(agent: str,
                                                        bakes: dict[str, Any]) -> None:
    times = bakes["times"][agent]
    morph = run_json([node_client(), str(HERE / "three_morph.mjs"), str(bakes["glb"]),
                      *map(repr, times)])["meshes"][f"{agent}_body_1"]
    for who in ("girl", "ken"):
        played = _play(AVATARS[who], bakes[agent], times)
        for name in EXPRESSIONS:
            got, want = np.array(played["expressions"][name]), np.array(morph[name])
            assert np.max(np.abs(got - want)) < 1e-3, (who, name, got, want)
        assert max(max(played["expressions"][v]) for v in ("aa", "ih", "ou", "ee", "oh")) > 0.3


@pytest.mark.parametrize("agent", AGENTS)
def test_the_same_vrma_on_ken_and_on_the_girl_points_the_bones_alike(
        agent: str, bakes: dict[str, Any]) -> None:
    times = bakes["times"][agent]
    girl = _play(AVATARS["girl"], bakes[agent], times)
    ken = _play(AVATARS["ken"], bakes[agent], times)
    worst = {}
    for bone, child in BONE_CHILD.items():
        a = np.array(girl["normalized"][child]) - np.array(girl["normalized"][bone])
        b = np.array(ken["normalized"][child]) - np.array(ken["normalized"][bone])
        worst[bone] = float(np.max(_angle(a, b)))
    assert max(worst.values()) < 2.0, sorted(worst.items(), key=lambda kv: -kv[1])[:5]


@pytest.mark.parametrize("agent", AGENTS)
def test_the_validator_finds_no_error_in_the_vrma(agent: str, bakes: dict[str, Any]) -> None:
    report = run_json([node_client(), str(HERE / "validate.mjs"), str(bakes[agent])])
    issues = report["issues"]
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]
    unsupported = [m for m in issues["messages"] if m["code"] == "UNSUPPORTED_EXTENSION"]
    assert [m["message"].split("'")[1] for m in unsupported] == ["VRMC_vrm_animation"]
    data = json.loads(_json_chunk(bakes[agent]))
    assert data["extensionsUsed"] == ["VRMC_vrm_animation"]
    assert data["extensions"]["VRMC_vrm_animation"]["specVersion"] == "1.0"


def _json_chunk(path: Path) -> bytes:
    raw = path.read_bytes()
    length = int.from_bytes(raw[12:16], "little")
    return raw[20:20 + length]
