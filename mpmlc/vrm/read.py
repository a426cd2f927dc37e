"""Read a .vrm file's avatar: its humanoid, expressions and look-at (no numpy, no pygltflib,
so `validate` checks VRM models too).

A .vrm is a binary glTF with the VRM 1.0 extension `VRMC_vrm` (humanoid.humanBones: a
dict of bone name -> {node}; expressions.preset / .custom with morphTargetBinds {node,
index, weight 0-1}; lookAt) or the VRM 0.x extension `VRM` (humanoid.humanBones: a list
of {bone, node}; blendShapeMaster.blendShapeGroups with presetName and binds {mesh, index,
weight 0-100}; firstPerson's lookAt settings). Both become one `VrmInfo` in mpmlc's
canonical bone names (VRM 0.x's thumb names; 1.0's thumbMetacarpal is 0.x's
thumbProximal). What is wrong is an S26x error naming the file.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path
from typing import Any

from mpmlc.diagnostics import Code, Sink, Span, codes
from mpmlc.library.humanoid import BONES, SIDES, vrm1_name
from mpmlc.vrm.avatar import PRESETS, Expression, LookAt, MorphBind, VrmInfo

MAX_BYTES = 512 * 2**20  # a .vrm beyond this is refused before reading it

# each version's bone name -> the canonical one (VRM 1.0 spells the thumb differently)
BONES_10: dict[str, str] = {vrm1_name(b): b for b in BONES}
BONES_0X: dict[str, str] = {b: b for b in BONES}

_LIMBS = tuple(s + p for s in SIDES for p in ("UpperArm", "LowerArm", "Hand", "UpperLeg",
                                               "LowerLeg", "Foot"))
REQUIRED_10: tuple[str, ...] = ("hips", "spine", "head", *_LIMBS)
REQUIRED_0X: tuple[str, ...] = ("hips", "spine", "chest", "neck", "head", *_LIMBS)

# VRM 0.x blend shape preset names -> VRM 1.0 expression presets
_PRESETS_0X = {"a": "aa", "i": "ih", "u": "ou", "e": "ee", "o": "oh", "blink": "blink",
               "joy": "happy", "angry": "angry", "sorrow": "sad", "fun": "relaxed",
               "lookup": "lookUp", "lookdown": "lookDown", "lookleft": "lookLeft",
               "lookright": "lookRight", "blink_l": "blinkLeft", "blink_r": "blinkRight",
               "neutral": "neutral"}
_RANGE_MAPS_10 = ("rangeMapHorizontalInner", "rangeMapHorizontalOuter", "rangeMapVerticalDown",
                  "rangeMapVerticalUp")
_RANGE_MAPS_0X = dict(zip(("lookAtHorizontalInner", "lookAtHorizontalOuter",
                           "lookAtVerticalDown", "lookAtVerticalUp"), _RANGE_MAPS_10))


class VrmError(Exception):
    """What is wrong, in words, with the code it is reported under."""

    def __init__(self, code: Code, message: str, hint: str) -> None:
        super().__init__(message)
        self.code = code
        self.hint = hint


def _fail(code: Code, message: str, hint: str) -> VrmError:
    return VrmError(code, message, hint)


def split_glb(data: bytes) -> tuple[dict[str, Any], bytes | None]:
    """A GLB's JSON (a dict) and its BIN chunk; VrmError (S261) when it is not one."""
    hint = "a .vrm is a binary glTF (GLB) as VRoid Studio or UniVRM export it"
    if len(data) < 20 or data[:4] != b"glTF":
        raise _fail(codes.VRM_UNREADABLE, "not a binary glTF (no 'glTF' header)", hint)
    version, length = struct.unpack_from("<II", data, 4)
    if version != 2 or length > len(data):
        raise _fail(codes.VRM_UNREADABLE, f"a GLB of version {version} or truncated "
                    f"({len(data)} of {length} bytes)", hint)
    offset = 12
    chunks: dict[int, bytes] = {}
    while offset + 8 <= length:
        size, kind = struct.unpack_from("<II", data, offset)
        if offset + 8 + size > length:
            raise _fail(codes.VRM_UNREADABLE, f"a chunk at byte {offset} runs past the end", hint)
        chunks.setdefault(kind, data[offset + 8:offset + 8 + size])
        offset += 8 + size + (-size % 4)
    try:
        doc = json.loads(chunks[0x4E4F534A].decode("utf-8-sig"))
    except (KeyError, UnicodeDecodeError, json.JSONDecodeError, RecursionError):
        raise _fail(codes.VRM_UNREADABLE, "its JSON chunk is missing or does not parse",
                    hint) from None
    if not isinstance(doc, dict) or not isinstance(doc.get("asset"), dict):
        raise _fail(codes.VRM_UNREADABLE, "its JSON is not a glTF (no 'asset')", hint)
    return doc, chunks.get(0x004E4942)


def _nodes(doc: dict[str, Any]) -> list[Any]:
    nodes = doc.get("nodes")
    return nodes if isinstance(nodes, list) else []


def _is_index(value: Any, count: int) -> bool:
    return type(value) is int and 0 <= value < count


def _extension(doc: dict[str, Any]) -> tuple[str, dict[str, Any]]:
    ext = doc.get("extensions")
    ext = ext if isinstance(ext, dict) else {}
    new, old = ext.get("VRMC_vrm"), ext.get("VRM")
    if new is not None and old is not None:
        raise _fail(codes.VRM_MIXED_VERSIONS, "it has both the VRM 1.0 extension VRMC_vrm and "
                    "the VRM 0.x extension VRM", "export it again as one VRM version (VRM 1.0 "
                    "from UniVRM 0.100+ or VRoid Studio); mpmlc reads either")
    if new is None and old is None:
        raise _fail(codes.VRM_NO_HUMANOID, "it has no VRM extension (neither VRMC_vrm nor VRM): "
                    "a plain glTF, not a VRM avatar", "rename it .glb (docs/characters.md), or "
                    "export it as VRM")
    name, body = ("VRMC_vrm", new) if new is not None else ("VRM", old)
    if not isinstance(body, dict):
        raise _fail(codes.VRM_NO_HUMANOID, f"its {name} extension is not an object",
                    "export it again as VRM")
    spec = str(body.get("specVersion", ""))
    if name == "VRMC_vrm" and spec.startswith("0."):
        raise _fail(codes.VRM_MIXED_VERSIONS, f"its VRMC_vrm (VRM 1.0) extension says "
                    f"specVersion {spec!r}, a VRM 0.x version", "VRM 0.x files use the "
                    "extension VRM; export it again as one VRM version")
    if name == "VRM" and spec.startswith("1"):
        raise _fail(codes.VRM_MIXED_VERSIONS, f"its VRM (VRM 0.x) extension says specVersion "
                    f"{spec!r}, a VRM 1.0 version", "VRM 1.0 files use the extension VRMC_vrm; "
                    "export it again as one VRM version")
    return name, body


def _bones(name: str, body: dict[str, Any], count: int) -> dict[str, int]:
    """Canonical bone -> node, checked: names, node indices, nothing twice, required."""
    humanoid = body.get("humanoid")
    bones = humanoid.get("humanBones") if isinstance(humanoid, dict) else None
    if not bones:
        raise _fail(codes.VRM_NO_HUMANOID, f"its {name} extension has no humanoid "
                    "(humanoid.humanBones)", "set up the humanoid in the VRM exporter")
    ten = name == "VRMC_vrm"
    if (ten and isinstance(bones, list)) or (not ten and isinstance(bones, dict)):
        have, want = ("a list of {bone, node} (VRM 0.x)", "an object of bone name: {node}") \
            if ten else ("an object of bone name: {node} (VRM 1.0)", "a list of {bone, node}")
        raise _fail(codes.VRM_MIXED_VERSIONS, f"its {name} humanoid.humanBones is {have}; "
                    f"{name} wants {want}", "export it again as one VRM version")
    pairs: list[tuple[Any, Any]]
    if isinstance(bones, dict):
        pairs = [(k, v.get("node") if isinstance(v, dict) else None) for k, v in bones.items()]
    elif isinstance(bones, list):
        pairs = [(b.get("bone"), b.get("node")) if isinstance(b, dict) else (None, None)
                 for b in bones]
    else:
        raise _fail(codes.VRM_NO_HUMANOID, f"its {name} humanoid.humanBones is not a list or "
                    "an object", "export it again as VRM")
    table, other = (BONES_10, BONES_0X) if ten else (BONES_0X, BONES_10)
    out: dict[str, int] = {}
    by_node: dict[int, str] = {}
    for bone, node in pairs:
        if not isinstance(bone, str) or bone not in table:
            if isinstance(bone, str) and bone in other:
                raise _fail(codes.VRM_MIXED_VERSIONS, f"the humanoid bone {bone!r} is VRM "
                            f"{'0.x' if ten else '1.0'}'s name, in a VRM "
                            f"{'1.0' if ten else '0.x'} humanoid", "VRM 1.0 names the thumb "
                            "Metacarpal, Proximal, Distal; 0.x Proximal, Intermediate, Distal")
            raise _fail(codes.VRM_BAD_BONE, f"{str(bone)[:40]!r} is not a VRM humanoid bone",
                        "see vrm.dev's humanoid bone list")
        if not _is_index(node, count):
            raise _fail(codes.VRM_BAD_BONE, f"the humanoid bone '{bone}' names node {node!r}, "
                        f"but the file has {count} nodes (0 to {count - 1})",
                        "export the avatar again; the file is damaged")
        canon = table[bone]
        if canon in out:
            raise _fail(codes.VRM_BAD_BONE, f"the humanoid bone '{bone}' is given twice",
                        "a humanoid bone is one node")
        if node in by_node:
            raise _fail(codes.VRM_BAD_BONE, f"node {node} is both the humanoid bone "
                        f"'{by_node[node]}' and '{bone}'", "a node plays one humanoid bone")
        out[canon] = node
        by_node[node] = str(bone)
    required = REQUIRED_10 if ten else REQUIRED_0X
    missing = [b for b in required if b not in out]
    if missing:
        raise _fail(codes.VRM_MISSING_BONE, f"its humanoid lacks the required bone(s) "
                    f"{', '.join(missing)} (VRM {'1.0' if ten else '0.x'} requires "
                    f"{', '.join(b for b in required if b not in _LIMBS)} and both arms "
                    "(upper, lower, hand) and legs (upper, lower, foot))",
                    "assign them in the VRM exporter's humanoid settings")
    return out


def _targets(doc: dict[str, Any], mesh: int) -> int:
    prims = doc["meshes"][mesh].get("primitives") if isinstance(doc["meshes"][mesh], dict) \
        else None
    first = prims[0] if isinstance(prims, list) and prims and isinstance(prims[0], dict) else {}
    targets = first.get("targets")
    return len(targets) if isinstance(targets, list) else 0


def _bind(doc: dict[str, Any], expression: str, node: Any, index: Any,
          weight: Any, scale: float) -> MorphBind:
    nodes = _nodes(doc)
    hint = "fix the expression's binds in the VRM exporter"
    where = f"the expression '{expression}'"
    if not _is_index(node, len(nodes)) or not isinstance(nodes[node], dict) or \
            not _is_index(nodes[node].get("mesh"), len(doc.get("meshes") or [])):
        raise _fail(codes.VRM_BAD_EXPRESSION, f"{where} binds node {node!r}, which is not a "
                    "node with a mesh", hint)
    count = _targets(doc, nodes[node]["mesh"])
    if not _is_index(index, count):
        raise _fail(codes.VRM_BAD_EXPRESSION, f"{where} binds morph target {index!r} of node "
                    f"{node}, whose mesh has {count} morph target(s)", hint)
    if type(weight) not in (int, float) or not 0.0 <= weight <= scale:
        raise _fail(codes.VRM_BAD_EXPRESSION, f"{where} has the weight {weight!r}, outside "
                    f"0 to {scale:g}", hint)
    return MorphBind(node, index, float(weight) / scale)


def _expressions_10(doc: dict[str, Any], body: dict[str, Any]) -> dict[str, Expression]:
    section = body.get("expressions")
    section = section if isinstance(section, dict) else {}
    out: dict[str, Expression] = {}
    for group, preset in (("preset", True), ("custom", False)):
        table = section.get(group)
        for name, spec in (table.items() if isinstance(table, dict) else ()):
            if not isinstance(spec, dict) or (preset and name not in PRESETS):
                continue  # an unknown preset name: not ours to judge
            binds = spec.get("morphTargetBinds")
            out[str(name)] = Expression(str(name), preset, tuple(
                _bind(doc, name, b.get("node"), b.get("index"), b.get("weight", 1.0), 1.0)
                for b in (binds if isinstance(binds, list) else []) if isinstance(b, dict)),
                bool(spec.get("isBinary", False)))
    return out


def _expressions_0x(doc: dict[str, Any], body: dict[str, Any]) -> dict[str, Expression]:
    master = body.get("blendShapeMaster")
    groups = master.get("blendShapeGroups") if isinstance(master, dict) else None
    nodes = _nodes(doc)
    out: dict[str, Expression] = {}
    for group in groups if isinstance(groups, list) else []:
        if not isinstance(group, dict):
            continue
        preset = _PRESETS_0X.get(str(group.get("presetName", "unknown")).lower())
        name = preset or str(group.get("name") or f"expression_{len(out)}")
        binds: list[MorphBind] = []
        for b in group.get("binds") or []:
            if not isinstance(b, dict):
                continue
            mesh = b.get("mesh")
            users = [n for n, node in enumerate(nodes)
                     if isinstance(node, dict) and node.get("mesh") == mesh and type(mesh) is int]
            if not users:
                raise _fail(codes.VRM_BAD_EXPRESSION, f"the blend shape '{name}' binds mesh "
                            f"{mesh!r}, which no node shows (the file has "
                            f"{len(doc.get('meshes') or [])} meshes)",
                            "fix the blend shape's binds in the VRM exporter")
            binds.extend(_bind(doc, name, n, b.get("index"), b.get("weight", 100.0), 100.0)
                         for n in users)
        if name not in out or binds:
            out[name] = Expression(name, preset is not None, tuple(binds),
                                   bool(group.get("isBinary", False)))
    return out


def _floats(value: Any, count: int) -> tuple[float, ...] | None:
    if isinstance(value, dict):
        value = [value.get(k, 0.0) for k in "xyz"[:count]]
    if isinstance(value, list) and len(value) == count and \
            all(type(v) in (int, float) for v in value):
        return tuple(float(v) for v in value)
    return None


def _look_at(name: str, body: dict[str, Any]) -> LookAt | None:
    if name == "VRMC_vrm":
        spec = body.get("lookAt")
        if not isinstance(spec, dict):
            return None
        maps = {k: (float(m.get("inputMaxValue", 90.0)), float(m.get("outputScale", 10.0)))
                for k in _RANGE_MAPS_10 if isinstance(m := spec.get(k), dict)}
        offset = _floats(spec.get("offsetFromHeadBone"), 3) or (0.0, 0.06, 0.0)
        kind = "expression" if spec.get("type") == "expression" else "bone"
    else:
        spec = body.get("firstPerson")
        if not isinstance(spec, dict) or "lookAtTypeName" not in spec:
            return None
        maps = {new: (float(m.get("xRange", 90.0)), float(m.get("yRange", 10.0)))
                for old, new in _RANGE_MAPS_0X.items() if isinstance(m := spec.get(old), dict)}
        offset = _floats(spec.get("firstPersonBoneOffset"), 3) or (0.0, 0.06, 0.0)
        kind = "expression" if spec.get("lookAtTypeName") == "BlendShape" else "bone"
    return LookAt(kind, offset, maps)  # type: ignore[arg-type]


def _below_hips(doc: dict[str, Any], bones: dict[str, int]) -> None:
    """Every humanoid bone hangs below the hips (S264 otherwise)."""
    parent: dict[int, int] = {}
    for p, node in enumerate(_nodes(doc)):
        children = node.get("children") if isinstance(node, dict) else None
        for c in children if isinstance(children, list) else []:
            if type(c) is int:
                parent.setdefault(c, p)
    hips = bones["hips"]
    outside = []
    for bone, node in bones.items():
        seen: set[int] = set()
        while node != hips and node in parent and node not in seen:
            seen.add(node)
            node = parent[node]
        if node != hips:
            outside.append(bone)
    if outside:
        raise _fail(codes.VRM_BAD_BONE, f"the humanoid bone(s) {', '.join(outside[:6])} are "
                    "not below its hips", "every humanoid bone hangs below the hips "
                    "(vrm.dev, humanoid)")


def vrm_info(doc: dict[str, Any]) -> VrmInfo:
    """The avatar a VRM document describes; VrmError for what is wrong with it."""
    try:
        name, body = _extension(doc)
        bones = _bones(name, body, len(_nodes(doc)))
        _below_hips(doc, bones)
        expressions = (_expressions_10 if name == "VRMC_vrm" else _expressions_0x)(doc, body)
        look_at = _look_at(name, body)
    except (TypeError, ValueError, AttributeError, KeyError, IndexError) as exc:
        # values of odd types where the checks above did not look (a hostile file)
        raise _fail(codes.VRM_UNREADABLE, f"its glTF or VRM JSON has the wrong shape "
                    f"({type(exc).__name__})", "export it again as VRM") from None
    return VrmInfo("1.0" if name == "VRMC_vrm" else "0.x", str(body.get("specVersion", "")),
                   bones, expressions, look_at, name)


def hips_tree(doc: dict[str, Any], hips: int) -> tuple[list[int], tuple[str, ...]]:
    """The nodes of the avatar's skeleton, the hips and every node below them (parents
    first, children in file order), and their joint names (a name given twice gets
    `#2`, `#3`, ...: bone maps and messages name joints by name)."""
    nodes = _nodes(doc)
    order = [hips]
    seen_nodes = {hips}
    k = 0
    while k < len(order):
        children = nodes[order[k]].get("children") if isinstance(nodes[order[k]], dict) else None
        for c in children if isinstance(children, list) else []:
            if _is_index(c, len(nodes)) and c not in seen_nodes:
                order.append(c)
                seen_nodes.add(c)
        k += 1
    seen: dict[str, int] = {}
    names = []
    for n in order:
        name = str(nodes[n].get("name") or f"node_{n}")
        seen[name] = seen.get(name, 0) + 1
        names.append(name if seen[name] == 1 else f"{name}#{seen[name]}")
    return order, tuple(names)


def read_vrm_file(path: Path, sink: Sink, span: Span
                  ) -> tuple[dict[str, Any], bytes, VrmInfo] | None:
    """The file's glTF JSON, binary chunk and avatar; None with an S26x error at `span`."""
    try:
        with open(path, "rb") as f:
            data = f.read(MAX_BYTES + 1)
        if len(data) > MAX_BYTES:
            raise _fail(codes.VRM_UNREADABLE, f"it is larger than {MAX_BYTES // 2**20} MB",
                        "decimate the avatar's meshes and textures")
        doc, blob = split_glb(data)
        return doc, blob or b"", vrm_info(doc)
    except OSError as exc:
        sink.error(codes.VRM_UNREADABLE, f"the VRM model {path.name}: cannot read it "
                   f"({exc.strerror or exc})", span)
    except VrmError as exc:
        sink.error(exc.code, f"the VRM model {path.name}: {exc}", span, hint=exc.hint)
    return None
