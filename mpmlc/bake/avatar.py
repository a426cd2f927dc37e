"""Baking onto a VRM avatar: the avatar's own file is kept, the animation is added to it.

The writer builds the presentation as for any character, but for the avatar it makes
*proxy* nodes (`proxy`): empty nodes that stand for node N of the avatar's file, marked in
their extras. Channels target them, the entity's node holds the proxies of the avatar's
scene roots. `merged_document` then lays the packed presentation behind the avatar's
JSON and binary chunk: every index of the avatar stays what it was (so its extensions,
VRMC_vrm or VRM, VRMC_springBone, VRMC_materials_mtoon, ..., stay valid untouched), the
presentation's own nodes, meshes, accessors and buffer views are shifted behind the
avatar's, and each proxy becomes the avatar node it stands for.
"""

from __future__ import annotations

import copy
import json
from typing import Any

import numpy as np

from mpmlc.bake.gltf_pack import Node, data_uri, glb_container, gltf_text
from mpmlc.motion import quat
from mpmlc.vrm.avatar import VrmAvatar

PROXY = "mpmlc_avatar_node"  # the extras key of a proxy node (never written out)
LIP_SYNC = ("aa", "ih", "ou", "ee", "oh", "blink")  # expressions the bake drives


def proxy(node: int, name: str = "") -> Node:
    """A stand-in for node `node` of the avatar's file."""
    return Node(name=name or f"avatar_{node}", extras={PROXY: node})


def scene_roots(avatar: VrmAvatar) -> tuple[list[int], list[int]]:
    """The avatar's scene roots: (skinned mesh nodes, which stay at the scene root as the
    validator wants them, and the others, which the entity's node may hold)."""
    doc = avatar.document
    scenes = doc.get("scenes") or [{}]
    index = doc.get("scene", 0)
    scene = scenes[index] if isinstance(index, int) and 0 <= index < len(scenes) else scenes[0]
    nodes = doc.get("nodes") or []
    listed = scene.get("nodes") if isinstance(scene, dict) else None
    roots = [r for r in listed if type(r) is int and 0 <= r < len(nodes)] \
        if isinstance(listed, list) else []
    skinned = [r for r in roots if "skin" in nodes[r] and "mesh" in nodes[r]]
    return skinned, [r for r in roots if r not in skinned]


def root_in_parent(avatar: VrmAvatar, rotations: np.ndarray, translation: np.ndarray,
                   root: int) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (F, J, 4) and root translations (F, 3) with the root's taken from the
    skeleton's frame back into its parent's in the file (the parent chain taken off)."""
    (ta, qa) = avatar.root_parent
    inverse = quat.inverse(np.asarray(qa, dtype=np.float64))
    out = np.array(rotations, copy=True)
    out[:, root] = quat.multiply(np.broadcast_to(inverse, out[:, root].shape), out[:, root])
    moved = quat.rotate(np.broadcast_to(inverse, (translation.shape[0], 4)),
                        translation - np.asarray(ta))
    return out, moved


def expression_weights(avatar: VrmAvatar, weights: dict[str, np.ndarray]
                       ) -> dict[int, np.ndarray]:
    """Morph weights (F, T) per mesh node from expression weights (F,) by name: each
    expression's binds accumulate (VRM's update rule), clamped to 0-1; a node's targets
    no expression moves keep the mesh's default weight."""
    counts = avatar.morph_counts()
    doc = avatar.document
    out: dict[int, np.ndarray] = {}
    for name, w in weights.items():
        expression = avatar.info.expressions.get(name)
        for bind in expression.binds if expression is not None else ():
            if bind.node not in counts:
                continue
            if bind.node not in out:
                mesh = doc["nodes"][bind.node]["mesh"]
                default = doc["meshes"][mesh].get("weights")
                if not isinstance(default, list) or len(default) != counts[bind.node]:
                    default = [0.0] * counts[bind.node]  # glTF's default: every weight 0
                out[bind.node] = np.tile(np.asarray(default, dtype=np.float64),
                                         (w.shape[0], 1))
            out[bind.node][:, bind.index] += bind.weight * w
    return {n: np.clip(v, 0.0, 1.0) for n, v in out.items()}


def _shift(value: Any, by: int) -> Any:
    return value + by if isinstance(value, int) else value


def merged_document(avatar: VrmAvatar, new: dict[str, Any], new_blob: bytes
                    ) -> tuple[dict[str, Any], bytes]:
    """The avatar's document with the packed presentation `new` (JSON dict, blob) behind
    it (see the module docstring)."""
    out = copy.deepcopy(avatar.document)
    count = {k: len(out.get(k) or []) for k in ("nodes", "meshes", "skins", "materials",
                                                 "accessors", "bufferViews")}
    nodes = new.get("nodes") or []
    node_map: dict[int, int] = {}
    own: list[dict[str, Any]] = []
    for i, node in enumerate(nodes):
        extras = node.get("extras") or {}
        if PROXY in extras:
            node_map[i] = int(extras[PROXY])
        else:
            node_map[i] = count["nodes"] + len(own)
            own.append(node)
    for node in own:
        if "children" in node:
            node["children"] = [node_map[c] for c in node["children"]]
        node["mesh"] = _shift(node.get("mesh"), count["meshes"])
        node["skin"] = _shift(node.get("skin"), count["skins"])
        for key in ("mesh", "skin"):
            if node[key] is None:
                del node[key]
    acc = count["accessors"]
    for mesh in new.get("meshes") or []:
        for prim in mesh.get("primitives") or []:
            prim["attributes"] = {k: v + acc for k, v in prim["attributes"].items()}
            prim["indices"] = _shift(prim.get("indices"), acc)
            prim["material"] = _shift(prim.get("material"), count["materials"])
            if "targets" in prim:
                prim["targets"] = [{k: v + acc for k, v in t.items()} for t in prim["targets"]]
    for skin in new.get("skins") or []:
        skin["inverseBindMatrices"] = _shift(skin.get("inverseBindMatrices"), acc)
        skin["skeleton"] = node_map[skin["skeleton"]]
        skin["joints"] = [node_map[j] for j in skin["joints"]]
    for accessor in new.get("accessors") or []:
        if "bufferView" in accessor:
            accessor["bufferView"] += count["bufferViews"]
        for part in ("indices", "values"):
            sparse = accessor.get("sparse", {}).get(part)
            if sparse is not None:
                sparse["bufferView"] += count["bufferViews"]
    blob = bytearray(avatar.blob)
    blob.extend(b"\x00" * (-len(blob) % 4))
    for view in new.get("bufferViews") or []:
        view["buffer"] = 0
        view["byteOffset"] = view.get("byteOffset", 0) + len(blob)
    blob.extend(new_blob)
    blob.extend(b"\x00" * (-len(blob) % 4))
    for animation in new.get("animations") or []:
        for sampler in animation["samplers"]:
            sampler["input"] += acc
            sampler["output"] += acc
        for channel in animation["channels"]:
            channel["target"]["node"] = node_map[channel["target"]["node"]]
    for key in ("nodes", "meshes", "skins", "materials", "accessors", "bufferViews",
                "animations"):
        items = own if key == "nodes" else new.get(key) or []
        if items:
            out[key] = (out.get(key) or []) + items
    buffers = out.get("buffers") or [{}]
    buffers[0] = {k: v for k, v in buffers[0].items() if k != "uri"}
    buffers[0]["byteLength"] = len(blob)
    out["buffers"] = buffers
    scene = new["scenes"][0]
    scene["nodes"] = [node_map[r] for r in scene["nodes"]]
    out["scenes"], out["scene"] = [scene], 0
    out["asset"] = {**out.get("asset", {}), "generator": new["asset"]["generator"]}
    return out, bytes(blob)


def document_bytes(doc: dict[str, Any], blob: bytes, binary: bool) -> bytes:
    """A merged document as GLB (a .vrm, .glb) or as a .gltf with the buffer embedded."""
    if not binary:
        doc["buffers"][0]["uri"] = data_uri(blob)
        return gltf_text(doc)
    return glb_container(json.dumps(doc, separators=(",", ":"), allow_nan=False).encode(), blob)
