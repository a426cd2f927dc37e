"""The bytes of a cache entry (cache.py) and back, without pickle: a JSON header that
describes the values and raw little-endian arrays after it, so reading an entry never
runs code from it.

An entry is ``MAGIC``, the CRC-32 of the rest (4 bytes), the header's length (8 bytes),
the header (UTF-8 JSON) and the arrays' bytes. Values are encoded as JSON with tags:
``{"a": i}`` the i-th array, ``{"t": [...]}`` a tuple, ``{"d": [[k, v], ...]}`` a dict
(any key type, order kept), ``{"p": "..."}`` a path, ``{"c": name, "f": {...}}`` one of
the dataclasses in ``TYPES`` by its fields. Anything else cannot be cached
(`Uncacheable`); anything unexpected in an entry is `BadEntry`, and the caller loads
the library afresh.
"""

from __future__ import annotations

import dataclasses
import json
import math
import zlib
from collections.abc import Callable
from pathlib import Path, PurePath
from typing import Any

import numpy as np

from mpmlc.library.humanoid import HumanoidMap
from mpmlc.library.types import MaterialData, MeshPart, Skeleton, SkinnedMesh
from mpmlc.motion.blend import SampleTrack

MAGIC = b"mpmlc library cache 1\n"
TYPES: dict[str, type] = {cls.__name__: cls for cls in (
    Skeleton, SkinnedMesh, MeshPart, MaterialData, HumanoidMap, SampleTrack)}
# the dtypes a loaded library holds (float64 footage, float32/uint16/uint32 mesh, bool)
DTYPES = frozenset({"<f8", "<f4", "<u2", "<u4", "<i8", "<i4", "|u1", "|b1"})
_ALIGN = 16


class Uncacheable(Exception):
    """A value the codec cannot write exactly (the library is loaded, not cached)."""


class BadEntry(Exception):
    """An entry that is not one this codec wrote whole (corrupt, truncated, foreign)."""


class _Writer:
    def __init__(self) -> None:
        self.arrays: list[np.ndarray] = []
        self.seen: dict[int, int] = {}  # id of an array -> its index (aliasing is kept)

    def encode(self, value: Any) -> Any:
        kind = type(value)
        if value is None or kind in (bool, int, str):
            return value
        if kind is float:
            if value != value or value in (float("inf"), float("-inf")):
                raise Uncacheable("a non-finite float")  # JSON has no exact spelling
            return value
        if kind is np.ndarray:
            return {"a": self._array(value)}
        if kind is tuple:
            return {"t": [self.encode(v) for v in value]}
        if kind is dict:
            return {"d": [[self.encode(k), self.encode(v)] for k, v in value.items()]}
        if isinstance(value, PurePath) and kind is type(Path()):
            return {"p": str(value)}
        if TYPES.get(kind.__name__) is kind:
            return {"c": kind.__name__, "f": {f.name: self.encode(getattr(value, f.name))
                                              for f in dataclasses.fields(value)}}
        raise Uncacheable(f"a value of type {kind.__name__}")

    def _array(self, array: np.ndarray) -> int:
        if id(array) in self.seen:
            return self.seen[id(array)]
        if array.dtype.str not in DTYPES or not array.flags.c_contiguous:
            raise Uncacheable(f"an array of {array.dtype.str} (contiguous: "
                              f"{array.flags.c_contiguous})")
        self.seen[id(array)] = len(self.arrays)
        self.arrays.append(array)
        return len(self.arrays) - 1


def entry_bytes(key: str, value: Any, seal: Any = None) -> bytes:
    """The entry of `value` under `key`, with `seal` (plain JSON) in its header (raises
    Uncacheable)."""
    writer = _Writer()
    encoded = writer.encode(value)
    table, chunks, offset = [], [], 0
    for array in writer.arrays:
        data = array.tobytes()
        pad = -offset % _ALIGN
        chunks.append(b"\0" * pad + data)
        offset += pad
        table.append([array.dtype.str, list(array.shape), offset, array.flags.writeable])
        offset += len(data)
    header = json.dumps({"key": key, "seal": seal, "arrays": table, "value": encoded},
                        separators=(",", ":"), allow_nan=False).encode("utf-8")
    header += b" " * (-(len(MAGIC) + 12 + len(header)) % _ALIGN)  # arrays aligned
    rest = len(header).to_bytes(8, "little") + header + b"".join(chunks)
    return MAGIC + zlib.crc32(rest).to_bytes(4, "little") + rest


def read_entry(data: bytes | bytearray, key: str | Callable[[dict[str, Any]], bool]) -> Any:
    """The value of an entry written under `key`, or whose header `key` accepts (raises
    BadEntry for anything else).
    The arrays are views of `data` when it is a bytearray (else of a copy of it), so
    that an array that was writeable when written is writeable again."""
    try:
        return _read(data, key)
    except BadEntry:
        raise
    except (ValueError, TypeError, KeyError, IndexError, AttributeError,
            OverflowError, RecursionError, UnicodeDecodeError) as exc:
        raise BadEntry(type(exc).__name__) from None


def _read(data: bytes | bytearray, key: str | Callable[[dict[str, Any]], bool]) -> Any:
    start = len(MAGIC) + 4
    if data[:len(MAGIC)] != MAGIC or len(data) < start + 8:
        raise BadEntry("not an entry")
    if zlib.crc32(memoryview(data)[start:]) != int.from_bytes(data[len(MAGIC):start], "little"):
        raise BadEntry("checksum")
    size = int.from_bytes(data[start:start + 8], "little")
    body = start + 8 + size
    header = json.loads(data[start + 8:body].decode("utf-8"))
    if not isinstance(header, dict) or not (header.get("key") == key if isinstance(key, str)
                                            else key(header)):
        raise BadEntry("another key")
    # writeable where the loaded array was: a bytearray (the caller's, or a copy)
    buffer = data if isinstance(data, bytearray) else bytearray(data)
    arrays = [_array(buffer, body, row) for row in header["arrays"]]
    return _decode(header["value"], arrays)


def _array(buffer: bytearray, body: int, row: Any) -> np.ndarray:
    dtype, shape, offset, writeable = row
    if dtype not in DTYPES or type(shape) is not list or \
            not all(type(n) is int and n >= 0 for n in shape) or \
            type(offset) is not int or offset < 0 or type(writeable) is not bool:
        raise BadEntry("an array's row")
    count = math.prod(shape)
    if body + offset + count * np.dtype(dtype).itemsize > len(buffer):
        raise BadEntry("an array beyond the end")
    array = np.frombuffer(buffer, dtype=dtype, count=count,
                          offset=body + offset).reshape(shape)
    array.setflags(write=writeable)
    return array


def _decode(value: Any, arrays: list[np.ndarray]) -> Any:
    if value is None or type(value) in (bool, int, float, str):
        return value
    if type(value) is not dict or len(value) not in (1, 2):
        raise BadEntry("an untagged value")
    if "a" in value:
        return arrays[value["a"]]
    if "t" in value:
        return tuple(_decode(v, arrays) for v in value["t"])
    if "d" in value:
        return {_decode(k, arrays): _decode(v, arrays) for k, v in value["d"]}
    if "p" in value and type(value["p"]) is str:
        return Path(value["p"])
    if "c" in value and value["c"] in TYPES and type(value.get("f")) is dict:
        cls = TYPES[value["c"]]
        fields = {f.name for f in dataclasses.fields(cls)}
        given = value["f"]
        if set(given) != fields:
            raise BadEntry(f"the fields of {value['c']}")
        return cls(**{name: _decode(v, arrays) for name, v in given.items()})
    raise BadEntry("an unknown tag")
