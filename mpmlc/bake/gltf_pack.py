"""glTF objects built by reference, then packed: every index assigned in one final pass.

The builders (`mpmlc.bake.gltf_writer`) make `Node`, `Mesh`, `Skin`, `Accessor`, ...
objects that point at each other directly, as glTF-Blender-IO gathers before it exports.
`pack` walks them once in a fixed order (scene roots depth first, then what each node
uses, then the animations), gives each object its index on first sight, lays every
accessor's bytes into one buffer (4-byte aligned, identical accessors shared) and returns
a `pygltflib.GLTF2` and the binary blob. `to_glb` / `to_gltf` serialise it; the same
objects always give the same bytes.
"""

from __future__ import annotations

import base64
import copy
import dataclasses
import json
import struct
from collections.abc import Iterable
from dataclasses import field
from typing import Any

import numpy as np
import pygltflib

from mpmlc.records import dataclass
from mpmlc.vrm.avatar import VrmAvatar

_COMPONENT = {np.dtype(np.float32): pygltflib.FLOAT,
              np.dtype(np.uint16): pygltflib.UNSIGNED_SHORT,
              np.dtype(np.uint32): pygltflib.UNSIGNED_INT,
              np.dtype(np.uint8): pygltflib.UNSIGNED_BYTE}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT4": 16}


@dataclass(eq=False)
class Accessor:
    """Typed data for glTF: ``data`` is (N,) or (N, width) of float32/uint16/uint32."""

    data: np.ndarray
    type: str  # SCALAR, VEC3, VEC4, MAT4
    target: int | None = None  # ARRAY_BUFFER / ELEMENT_ARRAY_BUFFER for mesh data
    bounds: bool = False  # write min/max (required for POSITION and animation inputs)
    sparse: bool = False  # write only the non-zero rows (a morph target), glTF 3.6.2.3


@dataclass(eq=False)
class Material:
    name: str
    base_color: tuple[float, float, float, float]
    metallic: float = 0.0
    roughness: float = 0.8
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    double_sided: bool = False
    alpha_mode: str = "OPAQUE"
    alpha_cutoff: float | None = None


@dataclass(eq=False)
class Primitive:
    indices: Accessor
    material: Material


@dataclass(eq=False)
class Mesh:
    """One mesh: the vertex attributes, shared by its primitives (one per material)."""

    name: str
    attributes: dict[str, Accessor]  # POSITION, NORMAL, JOINTS_0, WEIGHTS_0
    primitives: list[Primitive]
    targets: list[Accessor] = field(default_factory=list)  # morph target POSITION deltas
    target_names: list[str] = field(default_factory=list)


@dataclass(eq=False)
class Node:
    name: str
    translation: tuple[float, float, float] | None = None
    rotation: tuple[float, float, float, float] | None = None
    children: list[Node] = field(default_factory=list)
    mesh: Mesh | None = None
    skin: Skin | None = None
    extras: dict[str, Any] | None = None


@dataclass(eq=False)
class Skin:
    name: str
    joints: list[Node]
    inverse_bind: Accessor
    skeleton: Node


@dataclass(eq=False)
class Channel:
    node: Node
    path: str  # rotation | translation | weights
    input: Accessor
    output: Accessor


@dataclass(eq=False)
class Animation:
    name: str
    channels: list[Channel]


@dataclass(eq=False)
class Scene:
    name: str
    roots: list[Node]
    animations: list[Animation]
    extras: dict[str, Any] | None = None
    generator: str = "mpmlc"
    base: VrmAvatar | None = None  # the VRM avatar whose file the output keeps (bake/avatar.py)


class _Indexer:
    """Index on first sight, per kind of object."""

    def __init__(self) -> None:
        self.items: list[Any] = []
        self._ids: dict[int, int] = {}

    def __call__(self, item: Any) -> int:
        key = id(item)
        if key not in self._ids:
            self._ids[key] = len(self.items)
            self.items.append(item)
        return self._ids[key]


def _floats(values: np.ndarray) -> list[float]:
    return [float(v) for v in np.asarray(values, dtype=np.float64).reshape(-1)]


def pack(scene: Scene) -> tuple[pygltflib.GLTF2, bytes]:
    """The one packing pass: (glTF document without a buffer uri, binary blob)."""
    nodes, meshes, skins, materials = _Indexer(), _Indexer(), _Indexer(), _Indexer()

    def walk(node: Node) -> None:
        nodes(node)
        for child in node.children:
            walk(child)

    for root in scene.roots:
        walk(root)
    for node in nodes.items:
        if node.mesh is not None:
            for primitive in meshes.items[meshes(node.mesh)].primitives:
                materials(primitive.material)
        if node.skin is not None:
            skins(node.skin)

    blob = bytearray()
    accessors: list[pygltflib.Accessor] = []
    views: list[pygltflib.BufferView] = []
    by_content: dict[tuple[Any, ...], int] = {}
    by_object: dict[int, int] = {}

    def accessor(acc: Accessor) -> int:
        if id(acc) in by_object:
            return by_object[id(acc)]
        data = np.ascontiguousarray(acc.data)
        raw = data.tobytes()
        key = (raw, acc.type, data.dtype.str, acc.target, acc.bounds, acc.sparse)
        if key not in by_content and acc.sparse:
            accessors.append(sparse(data, acc.type))
            by_content[key] = len(accessors) - 1
        if key not in by_content:
            while len(blob) % 4:
                blob.append(0)
            views.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob),
                                              byteLength=len(raw), target=acc.target))
            blob.extend(raw)
            flat = data.reshape(data.shape[0], -1)
            accessors.append(pygltflib.Accessor(
                bufferView=len(views) - 1, byteOffset=0,
                componentType=_COMPONENT[data.dtype], count=int(data.shape[0]), type=acc.type,
                min=_floats(flat.min(axis=0)) if acc.bounds else None,
                max=_floats(flat.max(axis=0)) if acc.bounds else None))
            by_content[key] = len(accessors) - 1
        by_object[id(acc)] = by_content[key]
        return by_object[id(acc)]

    def view(raw: bytes) -> int:
        while len(blob) % 4:
            blob.append(0)
        views.append(pygltflib.BufferView(buffer=0, byteOffset=len(blob), byteLength=len(raw)))
        blob.extend(raw)
        return len(views) - 1

    def sparse(data: np.ndarray, kind: str) -> pygltflib.Accessor:
        """Zeros but at the non-zero rows: no buffer view, a sparse substitution."""
        flat = data.reshape(data.shape[0], -1)
        rows = np.flatnonzero(np.any(flat != 0, axis=1))
        out = pygltflib.Accessor(componentType=_COMPONENT[data.dtype], count=int(data.shape[0]),
                                 type=kind, byteOffset=None,
                                 min=_floats(np.minimum(flat.min(axis=0), 0)),
                                 max=_floats(np.maximum(flat.max(axis=0), 0)))
        if rows.size:
            out.sparse = pygltflib.Sparse(
                count=int(rows.size),
                indices=pygltflib.AccessorSparseIndices(
                    bufferView=view(rows.astype(np.uint32).tobytes()),
                    componentType=pygltflib.UNSIGNED_INT),
                values=pygltflib.AccessorSparseValues(
                    bufferView=view(np.ascontiguousarray(flat[rows]).tobytes())))
        return out

    gl_meshes = []
    for mesh in meshes.items:
        attributes = pygltflib.Attributes(**{k: accessor(v) for k, v in mesh.attributes.items()})
        # the primitives share the vertex attributes, so they share the morph targets too
        targets = [pygltflib.Attributes(POSITION=accessor(t)) for t in mesh.targets]
        gl_meshes.append(pygltflib.Mesh(
            name=mesh.name, primitives=[pygltflib.Primitive(
                attributes=attributes, indices=accessor(p.indices),
                material=materials(p.material), mode=pygltflib.TRIANGLES,
                targets=list(targets))
                for p in mesh.primitives],
            weights=[0.0] * len(targets) if targets else None,
            extras={"targetNames": list(mesh.target_names)} if targets else {}))
    gl_skins = [pygltflib.Skin(name=s.name, inverseBindMatrices=accessor(s.inverse_bind),
                               skeleton=nodes(s.skeleton), joints=[nodes(j) for j in s.joints])
                for s in skins.items]
    gl_animations = []
    for anim in scene.animations:
        samplers, channels = [], []
        for ch in anim.channels:
            samplers.append(pygltflib.AnimationSampler(input=accessor(ch.input),
                                                       output=accessor(ch.output),
                                                       interpolation="LINEAR"))
            channels.append(pygltflib.AnimationChannel(
                sampler=len(samplers) - 1,
                target=pygltflib.AnimationChannelTarget(node=nodes(ch.node), path=ch.path)))
        if channels:
            gl_animations.append(pygltflib.Animation(name=anim.name, samplers=samplers,
                                                     channels=channels))
    gl_nodes = [pygltflib.Node(
        name=n.name,
        translation=list(n.translation) if n.translation is not None else None,
        rotation=list(n.rotation) if n.rotation is not None else None,
        children=[nodes(c) for c in n.children] or None,
        mesh=meshes(n.mesh) if n.mesh is not None else None,
        skin=skins(n.skin) if n.skin is not None else None,
        extras=n.extras or {}) for n in nodes.items]
    gl_materials = [pygltflib.Material(
        name=m.name, doubleSided=m.double_sided,
        emissiveFactor=list(m.emissive) if any(m.emissive) else None,
        alphaMode=m.alpha_mode if m.alpha_mode != "OPAQUE" else None,
        alphaCutoff=m.alpha_cutoff,
        pbrMetallicRoughness=pygltflib.PbrMetallicRoughness(
            baseColorFactor=list(m.base_color), metallicFactor=m.metallic,
            roughnessFactor=m.roughness))
        for m in materials.items]
    while len(blob) % 4:
        blob.append(0)
    gltf = pygltflib.GLTF2(
        asset=pygltflib.Asset(version="2.0", generator=scene.generator),
        scene=0,
        scenes=[pygltflib.Scene(name=scene.name, nodes=[nodes(r) for r in scene.roots],
                                extras=scene.extras or {})],
        nodes=gl_nodes, meshes=gl_meshes, skins=gl_skins, materials=gl_materials,
        animations=gl_animations, accessors=accessors, bufferViews=views,
        buffers=[pygltflib.Buffer(byteLength=len(blob))] if blob else [])
    return gltf, bytes(blob)


_ATOMS = (str, int, float, bool, type(None))
_FIELDS: dict[type, tuple[str, ...]] = {}


def _asdict(obj: Any) -> Any:
    """What ``pygltflib.gltf_asdict`` returns (a fresh copy: dataclasses become dicts of
    their fields in order, Attributes its ``__dict__``), without its generic walk: that
    deep-copies every leaf, and the scene extras hold the whole trace (thousands of
    small dicts), most of the time of writing a long bake. Exact dicts and lists are
    rebuilt, exact atoms shared (``copy.deepcopy`` returns them as they are); any other
    object goes through pygltflib's own walk."""
    t = type(obj)
    if t in _ATOMS:
        return obj
    if t is dict:
        return {_asdict(k): _asdict(v) for k, v in obj.items()}
    if t is list:
        return [_asdict(v) for v in obj]
    if t is pygltflib.Attributes:
        return copy.deepcopy(obj.__dict__)
    names = _fields(t)
    if names is not None:
        return {name: _asdict(getattr(obj, name)) for name in names}
    return pygltflib._asdict_inner(obj, dict)


def _fields(t: type) -> tuple[str, ...] | None:
    """A dataclass's field names, once per class (None for anything else, and for
    Attributes, which `_asdict` copies by its ``__dict__``)."""
    names = _FIELDS.get(t)
    if names is None and dataclasses.is_dataclass(t) and t is not pygltflib.Attributes:
        names = _FIELDS[t] = tuple(f.name for f in dataclasses.fields(t))
    return names


def _empty(value: Any) -> bool:
    """The values pygltflib's ``delete_empty_keys`` drops from a dict."""
    return value is None or (hasattr(value, "__iter__") and len(value) == 0)


def _prune_converted(value: Any, key: Any) -> Any:
    """What ``delete_empty_keys`` does below a kept value of a pruned dict at ``key``."""
    if isinstance(value, dict) and key != "extensions":
        pygltflib.delete_empty_keys(value)
    elif isinstance(value, list):
        for item in value:
            if isinstance(item, dict):
                pygltflib.delete_empty_keys(item)
    return value


def _pruned_dict(pairs: Iterable[tuple[Any, Any]]) -> dict[Any, Any]:
    """``delete_empty_keys({_asdict(k): _asdict(v) ...})`` in one walk: pygltflib drops
    a dict's values that are None or empty (judged before their own pruning), then
    prunes its values that are dicts (but under "extensions") and the dicts directly in
    its lists. The trace in a long bake's scene extras is tens of thousands of small
    dicts: one walk instead of two."""
    out: dict[Any, Any] = {}
    for key, value in pairs:
        key = _asdict(key)
        t = type(value)
        if t in _ATOMS:
            if not _empty(value):
                out[key] = value
        elif t is dict:
            if value:
                out[key] = _pruned_dict(value.items()) if key != "extensions" \
                    else _asdict(value)
        elif t is list:
            if value:
                out[key] = [_pruned_item(v) for v in value]
        elif (names := _fields(t)) is not None:
            if names:  # a dataclass becomes the dict of its fields: empty only without any
                out[key] = _pruned_dict((n, getattr(value, n)) for n in names) \
                    if key != "extensions" else _asdict(value)
        else:
            converted = _asdict(value)
            if not _empty(converted):
                out[key] = _prune_converted(converted, key)
    return out


def _pruned_item(value: Any) -> Any:
    """An item of a list in a pruned dict: pruned when it becomes a dict."""
    t = type(value)
    if t is dict:
        return _pruned_dict(value.items())
    if t not in _ATOMS and t is not list and (names := _fields(t)) is not None:
        return _pruned_dict((n, getattr(value, n)) for n in names)
    converted = _asdict(value)
    if isinstance(converted, dict):
        pygltflib.delete_empty_keys(converted)
    return converted


def _json_bytes(gltf: pygltflib.GLTF2) -> bytes:
    """``gltf.to_json(separators=(",", ":"), allow_nan=False)`` byte for byte: the same
    dict (`_asdict`), the same pruning of empty values (`_pruned_dict`, in the same walk)
    and the same encoder."""
    names = _fields(type(gltf))
    assert names is not None
    data = _pruned_dict((n, getattr(gltf, n)) for n in names)
    return json.dumps(data, cls=pygltflib.JsonEncoder, separators=(",", ":"),
                      allow_nan=False).encode("utf-8")


def json_dict(gltf: pygltflib.GLTF2) -> dict[str, Any]:
    """The document as the JSON dict `to_glb` would write (a fresh copy)."""
    result: dict[str, Any] = json.loads(_json_bytes(gltf))
    return result


def glb_container(text: bytes, blob: bytes) -> bytes:
    """A binary glTF of compact JSON `text` and `blob`: header, JSON chunk (space
    padded), BIN chunk (zero padded; none for an empty blob)."""
    text += b" " * (-len(text) % 4)
    parts = [struct.pack("<I4s", len(text), b"JSON"), text]
    if blob:  # joined once: the blob (tens of MB for a long bake) is copied once
        parts += [struct.pack("<I4s", len(blob), b"BIN\x00"), blob,
                  b"\x00" * (-len(blob) % 4)]
    size = 12 + sum(len(p) for p in parts)
    return b"".join([struct.pack("<4sII", b"glTF", 2, size), *parts])


def data_uri(blob: bytes) -> str:
    """A buffer embedded in a text glTF."""
    return "data:application/octet-stream;base64," + base64.b64encode(blob).decode("ascii")


def gltf_text(data: dict[str, Any]) -> bytes:
    """A text glTF's bytes: the JSON indented for a reader, UTF-8, a final newline."""
    return (json.dumps(data, indent=1, ensure_ascii=False, allow_nan=False) + "\n").encode("utf-8")


def to_glb(gltf: pygltflib.GLTF2, blob: bytes) -> bytes:
    """A binary glTF of the document and its buffer."""
    return glb_container(_json_bytes(gltf), blob)


def to_gltf(gltf: pygltflib.GLTF2, blob: bytes) -> bytes:
    """A text glTF with the buffer embedded as a base64 data URI."""
    if gltf.buffers:
        gltf.buffers[0].uri = data_uri(blob)
    return gltf_text(json.loads(_json_bytes(gltf)))
