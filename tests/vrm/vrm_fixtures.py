"""VRM test avatars, made from the bundled girl.glb by editing its JSON (plain numpy, no
mpmlc code): what a VRoid or UniVRM export would hold.

- `vrm10(path)`: a VRM 1.0 (`VRMC_vrm`): VRoid-like node names (J_Bip_C_Hips, ...: no
  convention mpmlc guesses, so the humanoid must come from the file), the 1.0 thumb names,
  a 4x4 PNG texture on the dress (with TEXCOORD_0), KHR_materials_unlit on the hair,
  VRMC_materials_mtoon on the skin, expressions aa ih ou ee oh blink bound to the girl's
  morph targets, a custom expression, and lookAt.
- `vrm0(path)`: a VRM 0.x (`VRM`): the same girl turned to face -Z, with no bone
  rotations at rest (0.x's convention: every joint's rotation is identity, its offset is
  the world offset), vertices, normals and morph deltas turned with her, inverse bind
  matrices made again; blend shape groups a i u e o blink joy (weights 0-100, bound by
  mesh), firstPerson's lookAt, materialProperties.
- `edited(src, dst, change)`: a copy whose JSON `change(doc)` edits (broken inputs).
"""

from __future__ import annotations

import json
import struct
import zlib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

from tests.retarget.fk import qmul, rotate

GIRL = Path(__file__).resolve().parents[2] / "mpmlc" / "resources" / "girl" / "girl.glb"
_DT = {5126: np.float32, 5123: np.uint16, 5125: np.uint32, 5121: np.uint8}
_W = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}
_CT = {np.dtype(np.float32): 5126, np.dtype(np.uint16): 5123, np.dtype(np.uint32): 5125,
       np.dtype(np.uint8): 5121}
MORPHS = ("aa", "ih", "ou", "ee", "oh", "closed", "blink")


def read_glb(path: Path) -> tuple[dict[str, Any], bytes]:
    data = path.read_bytes()
    n = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + n])
    off = 20 + n
    m = struct.unpack_from("<I", data, off)[0]
    return doc, data[off + 8:off + 8 + m]


def write_glb(path: Path, doc: dict[str, Any], blob: bytes) -> None:
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    blob += b"\x00" * (-len(blob) % 4)
    chunks = struct.pack("<I4s", len(text), b"JSON") + text + struct.pack(
        "<I4s", len(blob), b"BIN\x00") + blob
    path.write_bytes(struct.pack("<4sII", b"glTF", 2, 12 + len(chunks)) + chunks)


def accessor(doc: dict[str, Any], blob: bytes, i: int) -> np.ndarray:
    acc = doc["accessors"][i]
    width = _W[acc["type"]]
    out = np.zeros((acc["count"], width), _DT[acc["componentType"]])
    if "bufferView" in acc:
        view = doc["bufferViews"][acc["bufferView"]]
        start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
        out = np.frombuffer(blob, _DT[acc["componentType"]], acc["count"] * width,
                            start).reshape(-1, width).copy()
    sparse = acc.get("sparse")
    if sparse:
        iv = doc["bufferViews"][sparse["indices"]["bufferView"]]
        vv = doc["bufferViews"][sparse["values"]["bufferView"]]
        idx = np.frombuffer(blob, _DT[sparse["indices"]["componentType"]], sparse["count"],
                            iv.get("byteOffset", 0))
        out[idx] = np.frombuffer(blob, _DT[acc["componentType"]], sparse["count"] * width,
                                 vv.get("byteOffset", 0)).reshape(-1, width)
    return out


class Builder:
    """Accessors and buffer views written afresh (every accessor dense, one view each)."""

    def __init__(self) -> None:
        self.blob = bytearray()
        self.views: list[dict[str, Any]] = []
        self.accessors: list[dict[str, Any]] = []

    def view(self, raw: bytes, target: int | None = None) -> int:
        self.blob.extend(b"\x00" * (-len(self.blob) % 4))
        view: dict[str, Any] = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(raw)}
        if target:
            view["target"] = target
        self.views.append(view)
        self.blob.extend(raw)
        return len(self.views) - 1

    def add(self, data: np.ndarray, kind: str, target: int | None = None,
            bounds: bool = False) -> int:
        data = np.ascontiguousarray(data)
        acc: dict[str, Any] = {"bufferView": self.view(data.tobytes(), target),
                               "componentType": _CT[data.dtype], "count": int(data.shape[0]),
                               "type": kind}
        if bounds:
            flat = data.reshape(data.shape[0], -1).astype(np.float64)
            acc["min"] = flat.min(axis=0).tolist()
            acc["max"] = flat.max(axis=0).tolist()
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _png(size: int = 4) -> bytes:
    """A small RGBA checkerboard PNG (zlib, no imaging library)."""
    rows = b"".join(b"\x00" + b"".join(
        (b"\xff\x40\x40\xff" if (x + y) % 2 else b"\x40\x40\xff\xff") for x in range(size))
        for y in range(size))

    def chunk(kind: bytes, body: bytes) -> bytes:
        return struct.pack(">I", len(body)) + kind + body + struct.pack(
            ">I", zlib.crc32(kind + body) & 0xFFFFFFFF)
    header = struct.pack(">IIBBBBB", size, size, 8, 6, 0, 0, 0)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", header) + chunk(b"IDAT", zlib.compress(rows))
            + chunk(b"IEND", b""))


def _vroid(name: str) -> str:
    """A VRoid-like node name for a girl joint (no convention mpmlc knows)."""
    return "J_Bip_" + name[:1].upper() + name[1:]


def _thumb10(bone: str) -> str:
    for old, new in (("ThumbProximal", "ThumbMetacarpal"), ("ThumbIntermediate", "ThumbProximal")):
        if bone.endswith(old):
            return bone[:-len(old)] + new
    return bone


def _girl() -> tuple[dict[str, Any], bytes, list[int], int]:
    doc, blob = read_glb(GIRL)
    joints = doc["skins"][0]["joints"]
    body = next(i for i, n in enumerate(doc["nodes"]) if "mesh" in n)
    return doc, blob, joints, body


def _rebuild(doc: dict[str, Any], blob: bytes, turn: bool) -> Builder:
    """Every mesh and skin accessor written again (turned 180 degrees about Y if asked)."""
    b = Builder()
    flip = np.array([-1.0, 1.0, -1.0], dtype=np.float32)
    mesh = doc["meshes"][0]
    for prim in mesh["primitives"]:
        attrs = {}
        for key, i in prim["attributes"].items():
            data = accessor(doc, blob, i)
            if turn and key in ("POSITION", "NORMAL"):
                data = data * flip
            attrs[key] = b.add(data, doc["accessors"][i]["type"], 34962, key == "POSITION")
        prim["attributes"] = attrs
        prim["indices"] = b.add(accessor(doc, blob, prim["indices"])[:, 0], "SCALAR", 34963)
        prim["targets"] = [{"POSITION": b.add(accessor(doc, blob, t["POSITION"])
                                              * (flip if turn else 1), "VEC3", bounds=True)}
                           for t in prim["targets"]]
    return b


def vrm10(path: Path) -> Path:
    doc, blob, joints, body = _girl()
    b = _rebuild(doc, blob, turn=False)
    skin = doc["skins"][0]
    skin["inverseBindMatrices"] = b.add(accessor(doc, blob, skin["inverseBindMatrices"]), "MAT4")
    dress = doc["meshes"][0]["primitives"][0]
    positions = np.frombuffer(bytes(b.blob), np.float32, b.accessors[dress["attributes"][
        "POSITION"]]["count"] * 3, b.views[b.accessors[dress["attributes"]["POSITION"]][
            "bufferView"]]["byteOffset"]).reshape(-1, 3)
    uv = np.stack([positions[:, 0] * 2 + 0.5, 1.0 - positions[:, 1] / 1.6], -1)
    dress["attributes"]["TEXCOORD_0"] = b.add(uv.astype(np.float32), "VEC2", 34962)
    doc["images"] = [{"name": "dress_pattern", "mimeType": "image/png",
                      "bufferView": b.view(_png())}]
    doc["samplers"] = [{"magFilter": 9728, "minFilter": 9728}]
    doc["textures"] = [{"source": 0, "sampler": 0}]
    materials = {m["name"]: m for m in doc["materials"]}
    materials["dress"]["pbrMetallicRoughness"]["baseColorTexture"] = {"index": 0}
    materials["hair"]["extensions"] = {"KHR_materials_unlit": {}}
    materials["skin"]["extensions"] = {"VRMC_materials_mtoon": {
        "specVersion": "1.0", "shadeColorFactor": [0.8, 0.55, 0.5], "shadingToonyFactor": 0.9,
        "shadeMultiplyTexture": {"index": 0}}}
    bones = {}
    for j in joints:
        name = doc["nodes"][j]["name"]
        bones[_thumb10(name)] = {"node": j}
        doc["nodes"][j]["name"] = _vroid(name)
    expressions = {n: {"morphTargetBinds": [{"node": body, "index": MORPHS.index(n),
                                             "weight": 1.0}]}
                   for n in ("aa", "ih", "ou", "ee", "oh", "blink")}
    doc["extensionsUsed"] = ["KHR_materials_unlit", "VRMC_materials_mtoon", "VRMC_vrm"]
    doc["extensions"] = {"VRMC_vrm": {
        "specVersion": "1.0",
        "meta": {"name": "girl (test VRM 1.0)", "version": "1", "authors": ["mpmlc tests"],
                 "licenseUrl": "https://vrm.dev/licenses/1.0/"},
        "humanoid": {"humanBones": bones},
        "expressions": {"preset": {**expressions, "happy": {"morphTargetBinds": [
            {"node": body, "index": MORPHS.index("ee"), "weight": 0.4}]}},
            "custom": {"pout": {"morphTargetBinds": [
                {"node": body, "index": MORPHS.index("ou"), "weight": 0.7}], "isBinary": True}}},
        "lookAt": {"type": "bone", "offsetFromHeadBone": [0.0, 0.06, 0.02],
                   "rangeMapHorizontalOuter": {"inputMaxValue": 90, "outputScale": 10}}}}
    doc["accessors"], doc["bufferViews"] = b.accessors, b.views
    doc["buffers"] = [{"byteLength": len(b.blob)}]
    doc["asset"] = {"version": "2.0", "generator": "tests/vrm/vrm_fixtures.py"}
    write_glb(path, doc, bytes(b.blob))
    return path


def vrm0(path: Path) -> Path:
    doc, blob, joints, _ = _girl()
    nodes = doc["nodes"]
    parent = {c: p for p, n in enumerate(nodes) for c in n.get("children", [])}
    world_p: dict[int, np.ndarray] = {}
    world_q: dict[int, np.ndarray] = {}
    for j in joints:  # the girl's joints come parents first
        t = np.array(nodes[j].get("translation", [0, 0, 0]), float)
        q = np.array(nodes[j].get("rotation", [0, 0, 0, 1]), float)
        p = parent.get(j)
        if p is None or p not in world_p:
            world_p[j], world_q[j] = t, q
        else:
            world_p[j] = world_p[p] + rotate(world_q[p], t)
            world_q[j] = qmul(world_q[p], q)
    flip = np.array([-1.0, 1.0, -1.0])
    b = _rebuild(doc, blob, turn=True)
    ibm = []
    for j in joints:
        p = parent.get(j)
        offset = world_p[j] - world_p.get(p, 0.0)
        nodes[j]["translation"] = (offset * flip).tolist()
        nodes[j].pop("rotation", None)
        m = np.eye(4)
        m[:3, 3] = -(world_p[j] * flip)
        ibm.append(m.T.reshape(16))  # column-major
    doc["skins"][0]["inverseBindMatrices"] = b.add(np.array(ibm, np.float32), "MAT4")
    doc["materials"][2]["extensions"] = {"KHR_materials_unlit": {}}
    groups = [{"name": n.upper(), "presetName": p, "isBinary": False,
               "binds": [{"mesh": 0, "index": MORPHS.index(m), "weight": 100}]}
              for n, p, m in (("A", "a", "aa"), ("I", "i", "ih"), ("U", "u", "ou"),
                              ("E", "e", "ee"), ("O", "o", "oh"), ("Blink", "blink", "blink"))]
    groups.append({"name": "Joy", "presetName": "joy", "binds": [
        {"mesh": 0, "index": MORPHS.index("ee"), "weight": 40}]})
    head = next(j for j in joints if nodes[j]["name"] == "head")
    doc["extensionsUsed"] = ["KHR_materials_unlit", "VRM"]
    doc["extensions"] = {"VRM": {
        "exporterVersion": "tests/vrm", "specVersion": "0.0",
        "meta": {"title": "girl (test VRM 0.x)", "author": "mpmlc tests",
                 "allowedUserName": "Everyone", "licenseName": "CC0"},
        "humanoid": {"humanBones": [{"bone": nodes[j]["name"], "node": j,
                                     "useDefaultValues": True} for j in joints]},
        "blendShapeMaster": {"blendShapeGroups": groups},
        "firstPerson": {"firstPersonBone": head, "firstPersonBoneOffset":
                        {"x": 0, "y": 0.06, "z": 0}, "lookAtTypeName": "Bone",
                        **{f"lookAt{m}": {"curve": [0, 0, 0, 1, 1, 1, 1, 0], "xRange": 90,
                                           "yRange": 10} for m in ("HorizontalInner",
                                           "HorizontalOuter", "VerticalDown", "VerticalUp")}},
        "materialProperties": [{"name": m["name"], "shader": "VRM_USE_GLTFSHADER",
                                "floatProperties": {}, "vectorProperties": {},
                                "textureProperties": {}, "keywordMap": {}, "tagMap": {}}
                               for m in doc["materials"]]}}
    doc["accessors"], doc["bufferViews"] = b.accessors, b.views
    doc["buffers"] = [{"byteLength": len(b.blob)}]
    doc["asset"] = {"version": "2.0", "generator": "tests/vrm/vrm_fixtures.py"}
    write_glb(path, doc, bytes(b.blob))
    return path


def edited(src: Path, dst: Path, change: Callable[[dict[str, Any]], None]) -> Path:
    doc, blob = read_glb(src)
    change(doc)
    write_glb(dst, doc, blob)
    return dst
