"""glTF 2.0 (.gltf, .glb) through pygltflib's object model: a skin as a skeleton (with its
mesh), and animations as footage.

- Objects: well-typed JSON as `gltf_light` objects (pygltflib's fields, without importing
  it); anything else decoded by pygltflib itself.
- Containers: JSON .gltf with embedded (data: URI) or external buffers (resolved relative
  to the file, refused when they leave its folder), and GLB (header, JSON chunk, BIN
  chunk), each length checked before it is trusted.
- Accessors: every componentType, normalized integers, byteStride, sparse substitution;
  buffer views and accessors out of range are diagnostics, as are NaN/infinite values.
- Samplers: LINEAR (slerp/lerp), STEP, CUBICSPLINE (the Hermite form of the glTF spec,
  Appendix C); an animation is put on one grid: the union of its key times, plus 120 Hz
  where a STEP or CUBICSPLINE sampler is involved.
- Joints are matched by node name. Transforms of non-joint ancestors of a skeleton root
  (a Z-up correction node, an armature object) are folded into that root.

Failures are LP002 (structure, missing animation), LP003 (not a tree) and LP041 (values);
nothing here raises for bad input.
"""

from __future__ import annotations

import base64
import binascii
import json
import struct
from pathlib import Path
from typing import Any
from urllib.parse import unquote

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.library.footage import Footage, check_finite, check_unit, find_flips, read_regular_file
from mpmlc.library.gltf_resample import resample_channels
from mpmlc.library.gltf_shape import cycle_problem, shape_problem
from mpmlc.motion import quat
from mpmlc.paths import name_too_long
from mpmlc.records import dataclass

MAX_BYTES = 512 * 1024 * 1024
DENSE_HZ = 120.0
MAX_GRID = 2_000_000  # keys on one animation's grid: far above real footage
_GLB_MAGIC = b"glTF"
_JSON_CHUNK = 0x4E4F534A
_BIN_CHUNK = 0x004E4942
_COMPONENTS: dict[int, type[np.integer[Any]] | type[np.float32]] = {
    5120: np.int8, 5121: np.uint8, 5122: np.int16, 5123: np.uint16,
    5125: np.uint32, 5126: np.float32}
_WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}


class GltfError(Exception):
    """A broken or hostile glTF; the message says what and where (turned into LP002)."""


@dataclass
class GltfFile:
    path: Path
    doc: Any  # gltf_light.GltfObject or pygltflib.GLTF2 (the same attributes)
    buffers: list[bytes | None]
    parents: dict[int, int]  # node -> parent node


def _glb_chunks(data: bytes) -> tuple[bytes, bytes | None]:
    if len(data) < 12:
        raise GltfError(f"the GLB is {len(data)} bytes, shorter than its 12-byte header")
    magic, version, length = struct.unpack_from("<4sII", data, 0)
    if magic != _GLB_MAGIC:
        raise GltfError(f"wrong magic {magic!r} (a GLB starts with b'glTF')")
    if version != 2:
        raise GltfError(f"GLB version {version}; only glTF 2.0 is read")
    if length > len(data):
        raise GltfError(f"the header says {length} bytes but the file has {len(data)} "
                        "(truncated)")
    offset, json_chunk, bin_chunk = 12, None, None
    while offset + 8 <= length:
        chunk_length, chunk_type = struct.unpack_from("<II", data, offset)
        start, end = offset + 8, offset + 8 + chunk_length
        if end > length:
            raise GltfError(f"a chunk at byte {offset} says it is {chunk_length} bytes, past "
                            f"the end of the file ({length} bytes)")
        if chunk_type == _JSON_CHUNK and json_chunk is None:
            json_chunk = data[start:end]
        elif chunk_type == _BIN_CHUNK and bin_chunk is None:
            bin_chunk = data[start:end]
        offset = end + (-chunk_length % 4)
    if json_chunk is None:
        raise GltfError("the GLB has no JSON chunk")
    return json_chunk, bin_chunk


def _resolve_uri(path: Path, uri: str) -> bytes:
    if uri.startswith("data:"):
        header, sep, payload = uri.partition(",")
        if not sep or not header.endswith(";base64"):
            raise GltfError("a data: URI that is not base64")
        try:
            return base64.b64decode(payload, validate=True)
        except (binascii.Error, ValueError):
            raise GltfError("a data: URI whose base64 does not decode") from None
    if "://" in uri or uri.startswith(("/", "\\")):
        raise GltfError(f"buffer URI '{uri[:80]}' is not a relative file path (refused)")
    if name_too_long(unquote(uri)):
        raise GltfError(f"buffer URI '{uri[:80]}...': its file name is too long (refused)")
    folder = path.parent.resolve()
    target = (folder / unquote(uri)).resolve()
    if not target.is_relative_to(folder):
        raise GltfError(f"buffer URI '{uri[:80]}' leaves the file's folder (refused)")
    try:
        return read_regular_file(target, MAX_BYTES)
    except OSError as exc:
        raise GltfError(f"cannot read buffer '{uri[:80]}' ({exc.strerror or exc})") from None


def open_gltf(path: Path, sink: Sink, span: Span, label: str | None = None) -> GltfFile | None:
    """Read a .gltf or .glb with its buffers; None with an LP002 diagnostic when broken."""
    label = label or path.name
    try:
        return _open(path)
    except GltfError as exc:
        sink.error(codes.FOOTAGE_UNREADABLE,
                   f"{label}: {exc}", span, hint="re-export the glTF; the Khronos "
                   "glTF-Validator shows what is wrong with it")
    except OSError as exc:
        sink.error(codes.FOOTAGE_UNREADABLE,
                   f"{label}: cannot read the footage ({exc.strerror or exc})", span,
                   hint="check the footage path, relative to the library file")
    return None


def _open(path: Path) -> GltfFile:
    data = read_regular_file(path, MAX_BYTES)
    bin_chunk = None
    if data[:4] == _GLB_MAGIC or path.suffix.lower() == ".glb":
        json_bytes, bin_chunk = _glb_chunks(data)
    else:
        json_bytes = data
    try:
        raw = json.loads(json_bytes.decode("utf-8-sig"))
    except (UnicodeDecodeError, json.JSONDecodeError, RecursionError) as exc:
        raise GltfError(f"the JSON does not parse ({type(exc).__name__})") from None
    if not isinstance(raw, dict) or not isinstance(raw.get("asset"), dict):
        raise GltfError("not a glTF: the JSON has no 'asset' object")
    if not str(raw["asset"].get("version", "")).startswith("2."):
        raise GltfError(f"glTF version {raw['asset'].get('version')!r}; only 2.x is read")
    problem = shape_problem(raw)
    if problem:
        raise GltfError(problem)
    from mpmlc.library.gltf_light import light_from_json

    doc: Any = light_from_json(raw)  # well-typed JSON: no pygltflib needed
    try:
        if doc is None:  # not sure it is well-typed: pygltflib decides, as always
            import pygltflib

            doc = pygltflib.GLTF2.from_json(json.dumps(raw))
    except (TypeError, ValueError, KeyError, AttributeError) as exc:
        raise GltfError(f"the glTF JSON has the wrong shape ({type(exc).__name__})") from None
    buffers: list[bytes | None] = []
    for i, buffer in enumerate(doc.buffers or []):
        if buffer.uri is None:
            buffers.append(bin_chunk if i == 0 else None)
        else:
            buffers.append(_resolve_uri(path, str(buffer.uri)))
        got = buffers[-1]
        if got is not None and buffer.byteLength is not None and len(got) < buffer.byteLength:
            raise GltfError(f"buffer {i} has {len(got)} bytes, less than its byteLength "
                            f"{buffer.byteLength}")
    parents: dict[int, int] = {}
    count = len(doc.nodes or [])
    for p, node in enumerate(doc.nodes or []):
        for c in node.children or []:
            if not isinstance(c, int) or not 0 <= c < count:
                raise GltfError(f"node {p} has a child {c!r} that is not a node")
            if c in parents or c == p:
                raise GltfError(f"node {c} has two parents (the nodes are not a tree)")
            parents[c] = p
    problem = cycle_problem(parents)
    if problem:
        raise GltfError(problem)
    return GltfFile(path, doc, buffers, parents)


# the elements of one accessor (checked before any allocation); the keys of
# a footage are far fewer (an hour at 240 fps is 864,000)
MAX_COUNT = 2**22


def read_accessor(gf: GltfFile, index: Any, what: str) -> np.ndarray:
    """An accessor as float64 (count, width) (normalized integers mapped to -1..1 / 0..1)."""
    doc = gf.doc
    accessors = doc.accessors or []
    if not isinstance(index, int) or not 0 <= index < len(accessors):
        raise GltfError(f"{what}: accessor {index!r} does not exist")
    acc = accessors[index]
    dtype = _COMPONENTS.get(acc.componentType)
    width = _WIDTH.get(acc.type)
    count = acc.count
    # a bool is an int in Python: "count": true is not a count
    if dtype is None or width is None or not isinstance(count, int) or \
            isinstance(count, bool) or count < 0:
        raise GltfError(f"{what}: accessor {index} has a bad componentType, type or count")
    if count > MAX_COUNT:  # checked before anything is allocated
        raise GltfError(f"{what}: accessor {index} has count {count}, above the limit of "
                        f"{MAX_COUNT} elements")
    itemsize = np.dtype(dtype).itemsize
    element = itemsize * width
    if acc.bufferView is not None:  # its range is checked before the values are read
        out = _view_values(gf, acc, index, dtype, width, count, element, what)
    else:
        out = np.zeros((count, width), dtype=np.float64)
    if acc.sparse is not None:
        out = out.copy()
        _apply_sparse(gf, acc, index, out, dtype, width, what)
    if acc.normalized and dtype is not np.float32:
        info = np.iinfo(dtype)  # type: ignore[type-var]  # an integer type here
        out = np.maximum(out / info.max, -1.0)
    return out


def _view_bytes(gf: GltfFile, view_index: Any, what: str) -> tuple[bytes, Any]:
    views = gf.doc.bufferViews or []
    if not isinstance(view_index, int) or not 0 <= view_index < len(views):
        raise GltfError(f"{what}: bufferView {view_index!r} does not exist")
    view = views[view_index]
    buffer = view.buffer
    if not isinstance(buffer, int) or not 0 <= buffer < len(gf.buffers) or \
            gf.buffers[buffer] is None:
        raise GltfError(f"{what}: bufferView {view_index} names buffer {buffer!r}, which has "
                        "no data")
    data = gf.buffers[buffer]
    assert data is not None
    start = view.byteOffset or 0
    length = view.byteLength
    if not isinstance(length, int) or start < 0 or length < 0 or start + length > len(data):
        raise GltfError(f"{what}: bufferView {view_index} (bytes {start}..{start + (length or 0)})"
                        f" lies outside buffer {buffer} ({len(data)} bytes)")
    return data[start:start + length], view


def _view_values(gf: GltfFile, acc: Any, index: int, dtype: Any, width: int, count: int,
                 element: int, what: str) -> np.ndarray:
    data, view = _view_bytes(gf, acc.bufferView, what)
    stride = view.byteStride or element
    offset = acc.byteOffset or 0
    if stride < element or offset < 0:
        raise GltfError(f"{what}: accessor {index} has byteStride {stride} smaller than an "
                        f"element ({element} bytes) or a negative offset")
    needed = offset + (stride * (count - 1) + element if count else 0)
    if needed > len(data):
        raise GltfError(f"{what}: accessor {index} needs {needed} bytes but its bufferView "
                        f"has {len(data)} (out of range)")
    if count == 0:
        return np.zeros((0, width))
    raw = np.frombuffer(data, dtype=np.uint8, count=needed - offset, offset=offset)
    rows = np.lib.stride_tricks.as_strided(raw, shape=(count, element), strides=(stride, 1))
    values = np.ascontiguousarray(rows).view(np.dtype(dtype).newbyteorder("<"))
    # a signalling NaN warns on the cast; callers check finiteness (LP041)
    with np.errstate(invalid="ignore"):
        result: np.ndarray = values.reshape(count, width).astype(np.float64)
        return result


def _apply_sparse(gf: GltfFile, acc: Any, index: int, out: np.ndarray, dtype: Any, width: int,
                  what: str) -> None:
    sparse = acc.sparse
    n = sparse.count
    if not isinstance(n, int) or n < 0 or n > out.shape[0]:
        raise GltfError(f"{what}: accessor {index} has a bad sparse count")
    if sparse.indices is None or sparse.values is None:
        raise GltfError(f"{what}: accessor {index} is sparse without indices or values")
    idx_dtype = _COMPONENTS.get(sparse.indices.componentType)
    if idx_dtype not in (np.uint8, np.uint16, np.uint32):
        raise GltfError(f"{what}: accessor {index} has bad sparse index type")
    ib, _ = _view_bytes(gf, sparse.indices.bufferView, what)
    vb, _ = _view_bytes(gf, sparse.values.bufferView, what)
    io, vo = sparse.indices.byteOffset or 0, sparse.values.byteOffset or 0
    isz, vsz = np.dtype(idx_dtype).itemsize * n, np.dtype(dtype).itemsize * width * n
    if io + isz > len(ib) or vo + vsz > len(vb):
        raise GltfError(f"{what}: accessor {index}'s sparse data is out of range")
    indices = np.frombuffer(ib, dtype=idx_dtype, count=n, offset=io).astype(np.int64)
    if n and (indices.max() >= out.shape[0]):
        raise GltfError(f"{what}: accessor {index} has sparse indices past its count")
    with np.errstate(invalid="ignore"):  # signalling NaNs: finiteness is checked later
        out[indices] = np.frombuffer(vb, dtype=dtype, count=n * width,
                                     offset=vo).reshape(n, width)


def node_name(gf: GltfFile, index: int) -> str:
    name = gf.doc.nodes[index].name
    return str(name) if name else f"node_{index}"


def node_local(gf: GltfFile, index: int) -> tuple[np.ndarray, np.ndarray]:
    """A node's rest translation (3,) and rotation (4,) xyzw (scale is not kept)."""
    node = gf.doc.nodes[index]
    if node.matrix is not None and len(node.matrix) == 16:
        m = np.asarray(node.matrix, dtype=np.float64).reshape(4, 4).T  # column-major
        basis = m[:3, :3]
        norms = np.linalg.norm(basis, axis=0)
        if not np.all(np.isfinite(m)) or np.any(norms < 1e-12):
            raise GltfError(f"node {index} has a degenerate matrix")
        basis = basis / norms
        if np.linalg.det(basis) < 0:  # a mirror: keep a proper rotation
            basis[:, 0] = -basis[:, 0]
        return m[:3, 3].copy(), quat.from_matrix(basis)
    t = np.asarray(node.translation if node.translation is not None else (0, 0, 0), float)
    r = np.asarray(node.rotation if node.rotation is not None else (0, 0, 0, 1), float)
    if t.shape != (3,) or r.shape != (4,) or not np.all(np.isfinite(t)) or \
            not np.all(np.isfinite(r)) or np.linalg.norm(r) < 1e-9:
        raise GltfError(f"node {index} has a bad translation or rotation")
    return t, r / np.linalg.norm(r)


def ancestors_transform(gf: GltfFile, index: int,
                        stop: set[int]) -> tuple[np.ndarray, np.ndarray]:
    """World transform (t, q) of the chain of non-joint ancestors above `index`."""
    t, q = np.zeros(3), np.array([0.0, 0.0, 0.0, 1.0])
    chain = []
    node = gf.parents.get(index)
    while node is not None and node not in stop:
        chain.append(node)
        node = gf.parents.get(node)
    for a in reversed(chain):  # outermost first
        ta, qa = node_local(gf, a)
        t = t + quat.rotate(q, ta)
        q = quat.multiply(q, qa)
    return t, q


def joint_nodes(gf: GltfFile) -> set[int]:
    """Nodes that are joints of some skin (every node when the file has no skin)."""
    skins = gf.doc.skins or []
    if not skins:
        return set(range(len(gf.doc.nodes or [])))
    return {j for skin in skins for j in (skin.joints or []) if isinstance(j, int)}


def animation_names(gf: GltfFile) -> list[str]:
    return [a.name or f"animation_{i}" for i, a in enumerate(gf.doc.animations or [])]


# --- animations ------------------------------------------------------------------------

def _times(gf: GltfFile, accessor: Any, what: str) -> np.ndarray:
    t = read_accessor(gf, accessor, what)
    if t.shape[1] != 1 or t.shape[0] == 0:
        raise GltfError(f"{what}: the input accessor must be SCALAR with at least one key")
    t = t[:, 0]
    if not np.all(np.isfinite(t)):
        raise _Values(f"{what}: key times have NaN or infinite values")
    if np.any(np.diff(t) <= 0):
        k = int(np.argmax(np.diff(t) <= 0)) + 1
        raise GltfError(f"{what}: key times are not strictly increasing (key {k} at "
                        f"{t[k]:.6g} s)")
    return t


class _Values(Exception):
    """NaN/infinite or non-unit values (LP041)."""


def gltf_footage(gf: GltfFile, animation: str | None, sink: Sink, span: Span,
                 label: str | None = None) -> Footage | None:
    """One animation (by name, or the first) as a Footage; None with a diagnostic."""
    label = label or gf.path.name
    names = animation_names(gf)
    if not names:
        sink.error(codes.FOOTAGE_UNREADABLE, f"{label}: the file has no animation", span,
                   hint="export the action as a glTF animation")
        return None
    index = 0 if animation is None else (names.index(animation) if animation in names else -1)
    if index < 0:
        sink.error(codes.FOOTAGE_UNREADABLE, f"{label}: no animation named '{animation}' (it has: "
                   f"{', '.join(names[:20])})", span, hint="set animation= to one of these")
        return None
    where = f"{label}#{names[index]}"
    try:
        return _footage(gf, index, sink, span, where)
    except GltfError as exc:
        sink.error(codes.FOOTAGE_UNREADABLE, f"{where}: {exc}", span,
                   hint="re-export the glTF; the Khronos glTF-Validator shows what is wrong")
    except _Values as exc:
        sink.error(codes.BAD_VALUES, f"{where}: {exc}", span,
                   hint="re-export the footage; every key must be a finite number")
    return None


def _footage(gf: GltfFile, index: int, sink: Sink, span: Span, where: str) -> Footage | None:
    anim = gf.doc.animations[index]
    joints = joint_nodes(gf)
    samplers = anim.samplers or []
    wanted: list[tuple[int, str, int]] = []  # (node, path, sampler)
    for c, channel in enumerate(anim.channels or []):
        target = channel.target
        node = target.node if target is not None else None
        if node is None or target.path not in ("rotation", "translation") or node not in joints:
            continue  # scale, weights, non-joint nodes: not part of a skeleton's motion
        if not isinstance(channel.sampler, int) or not 0 <= channel.sampler < len(samplers):
            raise GltfError(f"channel {c} names sampler {channel.sampler!r}, which does not "
                            "exist")
        if not isinstance(node, int) or not 0 <= node < len(gf.doc.nodes or []):
            raise GltfError(f"channel {c} targets node {node!r}, which does not exist")
        wanted.append((node, target.path, channel.sampler))
    keys: list[tuple[int, str, np.ndarray, np.ndarray, str]] = []
    bad_values = False
    flips: list[tuple[str, float]] = []
    times_of: dict[int, np.ndarray] = {}  # the channels of an animation share their times
    for node, path, s in wanted:
        sampler = samplers[s]
        mode = sampler.interpolation or "LINEAR"
        if mode not in ("LINEAR", "STEP", "CUBICSPLINE"):
            raise GltfError(f"sampler {s} has interpolation '{mode}'")
        what = f"sampler {s} ({node_name(gf, node)} {path})"
        t = times_of.get(sampler.input) if type(sampler.input) is int else None
        if t is None:
            t = _times(gf, sampler.input, what)
            if type(sampler.input) is int:
                times_of[sampler.input] = t
        v = read_accessor(gf, sampler.output, what)
        width = 4 if path == "rotation" else 3
        per_key = 3 if mode == "CUBICSPLINE" else 1
        if v.shape != (per_key * len(t), width):
            raise GltfError(f"{what}: {v.shape[0]} output values of width {v.shape[1]} for "
                            f"{len(t)} keys (expected {per_key * len(t)} of width {width})")
        if not check_finite(v, what, sink, span, where):
            bad_values = True
            continue
        if path == "rotation":
            vals = v[1::3] if mode == "CUBICSPLINE" else v
            if not check_unit(vals, what, sink, span, where):
                bad_values = True
                continue
            if mode != "CUBICSPLINE":
                v = quat.normalize(v)
            flips.extend(find_flips((node_name(gf, node),), t, vals[:, None, :]))
        keys.append((node, path, t, v, mode))
    if bad_values:
        return None
    grid = _grid(keys)
    rot_names: list[str] = []
    rotations: list[np.ndarray] = []
    translations: dict[str, np.ndarray] = {}
    sampled = resample_channels([(id(t), t, v, mode, path == "rotation")
                                 for _, path, t, v, mode in keys], grid)
    for (node, path, *_), values in zip(keys, sampled, strict=True):
        name = node_name(gf, node)
        if gf.parents.get(node) not in joints:  # a root: fold non-joint ancestors in
            ta, qa = ancestors_transform(gf, node, joints)
            values = quat.multiply(qa, values) if path == "rotation" else \
                ta + quat.rotate(qa, values)
        if path == "rotation":
            if name in rot_names:
                raise GltfError(f"two rotation channels for joint '{name}'")
            rot_names.append(name)
            rotations.append(values)
        else:
            translations[name] = values
    rot = (quat.make_continuous(np.stack(rotations, axis=1), axis=0) if rotations
           else np.zeros((len(grid), 0, 4)))
    return Footage(gf.path, where, tuple(rot_names), grid, rot, translations, tuple(flips))


def _grid(keys: list[tuple[int, str, np.ndarray, np.ndarray, str]]) -> np.ndarray:
    if not keys:
        return np.zeros(1)
    all_times = np.unique(np.concatenate([k[2] for k in keys]))
    if any(k[4] != "LINEAR" for k in keys):
        lo, hi = float(all_times[0]), float(all_times[-1])
        steps = int(np.ceil((hi - lo) * DENSE_HZ))
        if steps + all_times.size > MAX_GRID:
            raise GltfError(f"the animation is {hi - lo:.6g} s long; resampled at "
                            f"{DENSE_HZ:g} Hz that is more than {MAX_GRID} keys")
        all_times = np.unique(np.concatenate([all_times, lo + np.arange(steps) / DENSE_HZ]))
    if all_times.size > MAX_GRID:
        raise GltfError(f"more than {MAX_GRID} distinct key times")
    return all_times
