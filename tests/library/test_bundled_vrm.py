"""The bundled characters as VRM 1.0 (mpmlc/resources/girl/girl.vrm, ken/ken.vrm), checked
from the files: the VRMC_vrm tables against the spec's rules, and the VRM T-pose by a
forward kinematics of our own over the node transforms (json, struct and numpy only).
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

import numpy as np
import pytest

REPO = Path(__file__).resolve().parents[2]
RES = REPO / "mpmlc" / "resources"
VRMS = {"girl": RES / "girl" / "girl.vrm", "ken": RES / "ken" / "ken.vrm"}
# VRMC_vrm-1.0 humanoid.md: the required bones
REQUIRED = ("hips", "spine", "head", "leftUpperLeg", "leftLowerLeg", "leftFoot",
            "rightUpperLeg", "rightLowerLeg", "rightFoot", "leftUpperArm", "leftLowerArm",
            "leftHand", "rightUpperArm", "rightLowerArm", "rightHand")
MOUTH_AND_BLINK = ("aa", "ih", "ou", "ee", "oh", "blink")
FINGERS = ("Index", "Middle", "Ring", "Little")


def read_glb(path: Path) -> tuple[dict[str, Any], bytes]:
    data = path.read_bytes()
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    assert (magic, version, length) == (b"glTF", 2, len(data))
    json_len = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + json_len])
    bin_len = struct.unpack_from("<I", data, 20 + json_len)[0]
    return doc, data[28 + json_len:28 + json_len + bin_len]


def q_to_m(q: list[float]) -> np.ndarray:
    x, y, z, w = q
    return np.array([
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ])


def world(doc: dict[str, Any]) -> np.ndarray:
    """(N, 4, 4) world matrices of every node from its TRS (the scene's roots at identity)."""
    nodes = doc["nodes"]
    out = np.zeros((len(nodes), 4, 4))

    def visit(i: int, parent: np.ndarray) -> None:
        n = nodes[i]
        local = np.eye(4)
        local[:3, :3] = q_to_m(n.get("rotation", [0, 0, 0, 1])) * n.get("scale", [1, 1, 1])
        local[:3, 3] = n.get("translation", [0, 0, 0])
        out[i] = parent @ local
        for c in n.get("children", []):
            visit(c, out[i])

    for root in doc["scenes"][doc.get("scene", 0)]["nodes"]:
        visit(root, np.eye(4))
    return out


def accessor(doc: dict[str, Any], blob: bytes, i: int) -> np.ndarray:
    acc = doc["accessors"][i]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4, "MAT4": 16}[acc["type"]]
    dtype = {5126: np.float32, 5121: np.uint8, 5123: np.uint16}[acc["componentType"]]
    view = doc["bufferViews"][acc["bufferView"]]
    arr = np.frombuffer(blob, dtype, acc["count"] * width,
                        view.get("byteOffset", 0) + acc.get("byteOffset", 0))
    return arr.reshape(acc["count"], width).astype(np.float64)


class Avatar:
    def __init__(self, path: Path) -> None:
        self.doc, self.blob = read_glb(path)
        self.vrm = self.doc["extensions"]["VRMC_vrm"]
        self.bones = {b: v["node"] for b, v in self.vrm["humanoid"]["humanBones"].items()}
        self.world = world(self.doc)

    def pos(self, bone: str) -> np.ndarray:
        return self.world[self.bones[bone]][:3, 3]

    def direction(self, a: str, b: str) -> np.ndarray:
        d = self.pos(b) - self.pos(a)
        return d / np.linalg.norm(d)

    def skinned_vertices(self) -> np.ndarray:
        """Every vertex at rest: skinned with the file's joints, weights and bind matrices."""
        skin = self.doc["skins"][0]
        ibm = accessor(self.doc, self.blob, skin["inverseBindMatrices"]).reshape(-1, 4, 4)
        ibm = np.swapaxes(ibm, 1, 2)  # column-major in the file
        out = []
        for prim in self.doc["meshes"][0]["primitives"]:
            a = prim["attributes"]
            pos = accessor(self.doc, self.blob, a["POSITION"])
            joints = accessor(self.doc, self.blob, a["JOINTS_0"]).astype(int)
            weights = accessor(self.doc, self.blob, a["WEIGHTS_0"])
            skinned = np.zeros_like(pos)
            for k in range(4):
                m = self.world[np.array(skin["joints"])[joints[:, k]]] @ ibm[joints[:, k]]
                skinned += weights[:, k:k + 1] * (m[:, :3, :3] @ pos[..., None])[..., 0] + \
                    weights[:, k:k + 1] * m[:, :3, 3]
            out.append(skinned)
        return np.concatenate(out)


@pytest.fixture(scope="module", params=sorted(VRMS))
def avatar(request: pytest.FixtureRequest) -> Avatar:
    return Avatar(VRMS[request.param])


def angle(a: np.ndarray, b: np.ndarray) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    c = np.dot(a, b) / np.linalg.norm(a) / np.linalg.norm(b)
    return float(np.degrees(np.arccos(np.clip(c, -1.0, 1.0))))


def test_vrmc_vrm_is_declared_and_has_meta(avatar: Avatar) -> None:
    assert "VRMC_vrm" in avatar.doc["extensionsUsed"]
    assert "VRMC_vrm" not in avatar.doc.get("extensionsRequired", [])
    assert avatar.vrm["specVersion"] == "1.0"
    meta = avatar.vrm["meta"]
    assert meta["name"] and meta["authors"] and meta["licenseUrl"] == \
        "https://vrm.dev/licenses/1.0/"
    assert meta["otherLicenseUrl"] == "https://creativecommons.org/publicdomain/zero/1.0/"
    assert meta["avatarPermission"] == "everyone" and meta["allowRedistribution"] is True


def test_humanoid_has_every_required_bone_once_on_a_joint(avatar: Avatar) -> None:
    assert set(REQUIRED) <= set(avatar.bones)
    nodes = list(avatar.bones.values())
    assert len(set(nodes)) == len(nodes)
    joints = set(avatar.doc["skins"][0]["joints"])
    assert set(nodes) <= joints
    # a humanoid bone's humanoid parent is an ancestor in the node tree (spec: the
    # hierarchy is kept), e.g. the hand under the lower arm under the upper arm
    parent_of = {c: p for p, n in enumerate(avatar.doc["nodes"]) for c in n.get("children", [])}

    def ancestors(i: int) -> set[int]:
        out = set()
        while i in parent_of:
            i = parent_of[i]
            out.add(i)
        return out

    for child, parent in (("spine", "hips"), ("head", "spine"), ("leftHand", "leftLowerArm"),
                          ("leftLowerArm", "leftUpperArm"), ("rightFoot", "rightLowerLeg"),
                          ("leftThumbDistal", "leftThumbMetacarpal")):
        assert avatar.bones[parent] in ancestors(avatar.bones[child]), child
    assert len(avatar.bones) == 52  # trunk 6, per side shoulder, arm 3, 15 fingers, leg 4


def test_expressions_bind_the_morph_targets_of_their_name(avatar: Avatar) -> None:
    expressions = avatar.vrm["expressions"]
    assert set(MOUTH_AND_BLINK) <= set(expressions["preset"])
    assert set(expressions["custom"]) == {"closed"}
    mesh_nodes = {i: n["mesh"] for i, n in enumerate(avatar.doc["nodes"]) if "mesh" in n}
    for name, e in {**expressions["preset"], **expressions["custom"]}.items():
        (bind,) = e["morphTargetBinds"]
        mesh = avatar.doc["meshes"][mesh_nodes[bind["node"]]]
        assert mesh["extras"]["targetNames"][bind["index"]] == name
        assert bind["weight"] == 1.0
        for prim in mesh["primitives"]:
            assert bind["index"] < len(prim["targets"])


def test_rest_is_the_vrm_t_pose(avatar: Avatar) -> None:
    """tpose.md: arms, hands, four fingers along X and level; thumbs level at 45 degrees
    between X and +Z; legs straight down; toes to +Z; symmetric about x = 0."""
    for side, s in (("left", 1.0), ("right", -1.0)):
        x = np.array([s, 0.0, 0.0])
        for a, b in ((f"{side}UpperArm", f"{side}LowerArm"), (f"{side}LowerArm", f"{side}Hand")):
            assert angle(avatar.direction(a, b), x) < 2.0, (a, b)
        # the middle finger's root sits 7 mm towards the thumb of the hand's axis: 4.5 deg
        assert angle(avatar.direction(f"{side}Hand", f"{side}MiddleProximal"), x) < 5.0
        for f in FINGERS:
            for a, b in ((f"{side}{f}Proximal", f"{side}{f}Intermediate"),
                         (f"{side}{f}Intermediate", f"{side}{f}Distal")):
                assert angle(avatar.direction(a, b), x) < 2.0, (a, b)
        thumb = np.array([s, 0.0, 1.0])
        for a, b in ((f"{side}ThumbMetacarpal", f"{side}ThumbProximal"),
                     (f"{side}ThumbProximal", f"{side}ThumbDistal")):
            assert angle(avatar.direction(a, b), thumb) < 2.0, (a, b)
        for a, b in ((f"{side}UpperLeg", f"{side}LowerLeg"), (f"{side}LowerLeg", f"{side}Foot")):
            assert angle(avatar.direction(a, b), [0, -1, 0]) < 3.0, (a, b)
        toes = avatar.direction(f"{side}Foot", f"{side}Toes")
        assert toes[2] > 0.5 and abs(toes[0]) < 1e-6
        mirrored = avatar.pos(f"right{f'{side}UpperArm'[len(side):]}") * [-1, 1, 1]
        assert np.allclose(avatar.pos(f"left{f'{side}UpperArm'[len(side):]}"), mirrored)
    assert angle(avatar.direction("hips", "head"), [0, 1, 0]) < 2.0


def test_faces_plus_z_and_stands_on_the_ground(avatar: Avatar) -> None:
    v = avatar.skinned_vertices()
    assert abs(v[:, 1].min()) < 1e-3  # the soles on y = 0
    assert abs(v[:, 0].max() + v[:, 0].min()) < 2e-3  # centred on x = 0
    # the face is in front: the eyes (lookAt's origin) ahead of the head bone, and so
    # are the vertices the blink and mouth expressions move (their sparse morph targets)
    look = avatar.vrm["lookAt"]["offsetFromHeadBone"]
    assert look[2] > 0.05 and look[1] > 0
    head_z = avatar.pos("head")[2]
    base = 0
    moved = []
    for prim in avatar.doc["meshes"][0]["primitives"]:
        count = avatar.doc["accessors"][prim["attributes"]["POSITION"]]["count"]
        for name in ("aa", "blink"):
            k = avatar.doc["meshes"][0]["extras"]["targetNames"].index(name)
            sparse = avatar.doc["accessors"][prim["targets"][k]["POSITION"]].get("sparse")
            if sparse is not None:
                view = avatar.doc["bufferViews"][sparse["indices"]["bufferView"]]
                index = np.frombuffer(avatar.blob, np.uint16, sparse["count"],
                                      view.get("byteOffset", 0))
                moved.append(base + index.astype(int))
        base += count
    face = v[np.concatenate(moved)]
    assert len(face) > 100 and (face[:, 2] - head_z).min() > 0.07


def test_girl_vrm_is_girl_glb_re_posed() -> None:
    """The same nodes, translations, materials and morph targets as girl.glb; each vertex
    where girl.glb's is, carried by its joint from her A pose to the T-pose."""
    vrm = Avatar(VRMS["girl"])
    glb_doc, glb_blob = read_glb(RES / "girl" / "girl.glb")
    assert [n["name"] for n in vrm.doc["nodes"]] == [n["name"] for n in glb_doc["nodes"]]
    assert [n.get("translation") for n in vrm.doc["nodes"]] == \
        [n.get("translation") for n in glb_doc["nodes"]]
    assert vrm.doc["materials"] == glb_doc["materials"]
    assert vrm.doc["meshes"][0]["extras"] == glb_doc["meshes"][0]["extras"]
    a_world = world(glb_doc)
    joints = np.array(vrm.doc["skins"][0]["joints"])
    rotated = 0
    for p_vrm, p_glb in zip(vrm.doc["meshes"][0]["primitives"],
                            glb_doc["meshes"][0]["primitives"], strict=True):
        pos_a = accessor(glb_doc, glb_blob, p_glb["attributes"]["POSITION"])
        pos_t = accessor(vrm.doc, vrm.blob, p_vrm["attributes"]["POSITION"])
        j = joints[accessor(vrm.doc, vrm.blob, p_vrm["attributes"]["JOINTS_0"])[:, 0]
                   .astype(int)]
        move = vrm.world[j] @ np.linalg.inv(a_world[j])
        expect = (move[:, :3, :3] @ pos_a[..., None])[..., 0] + move[:, :3, 3]
        assert np.abs(expect - pos_t).max() < 1e-5
        rotated += int((np.abs(pos_a - pos_t).max(axis=1) > 0.05).sum())
    assert rotated > 1000  # the arms did move


def test_ken_is_not_the_girl_scaled() -> None:
    """Taller, and broader than taller alone: shoulders, hands, head by measured amounts."""
    girl, ken = Avatar(VRMS["girl"]), Avatar(VRMS["ken"])
    g_v, k_v = girl.skinned_vertices(), ken.skinned_vertices()
    height = (k_v[:, 1].max(), g_v[:, 1].max())
    assert abs(height[0] - 1.789) < 0.005 and abs(height[1] - 1.632) < 0.005
    tall = height[0] / height[1]  # 1.096

    def span(a: Avatar, x: str, y: str) -> float:
        return float(np.linalg.norm(a.pos(x) - a.pos(y)))

    shoulders = span(ken, "leftUpperArm", "rightUpperArm") / span(girl, "leftUpperArm",
                                                                 "rightUpperArm")
    assert abs(shoulders - 0.41 / 0.32) < 0.01 and shoulders > tall + 0.15
    hand = span(ken, "leftHand", "leftMiddleDistal") / span(girl, "leftHand", "leftMiddleDistal")
    assert hand > tall + 0.05
    assert span(ken, "leftUpperArm", "leftHand") / span(girl, "leftUpperArm", "leftHand") > tall
    # his own look: other colours for skin and hair, a shirt and trousers, no dress
    colours = {a: {m["name"]: m["pbrMetallicRoughness"]["baseColorFactor"]
                   for m in a.doc["materials"]} for a in (girl, ken)}
    assert {"shirt", "trousers"} <= set(colours[ken]) and "dress" not in colours[ken]
    for name in ("skin", "hair"):
        assert np.abs(np.subtract(colours[ken][name], colours[girl][name])).max() > 0.1
