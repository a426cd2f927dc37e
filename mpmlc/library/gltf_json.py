"""A fast path for ``pygltflib.GLTF2.from_json`` on well-typed glTF JSON.

pygltflib decodes through dataclasses_json, which costs about 0.6 s for the bundled
footage (a thousand accessors and buffer views), most of a bake's library load. When
every key of the JSON is a field of the pygltflib dataclass it lands in and every value
has exactly the field's type, building the dataclasses directly gives equal objects
(tests/library/test_gltf_json.py compares them on every glTF the tests have). Anything
else (an unknown key, a string where a number belongs, ...) returns None, and the caller
decodes with pygltflib as before, so odd and hostile files behave exactly as they did.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from typing import Any


class _Unsure(Exception):
    """The value is not exactly of its field's type: leave it to pygltflib."""


@functools.cache
def _fields(cls: type) -> dict[str, Any]:
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls) if f.init}


def _decode(tp: Any, value: Any) -> Any:
    origin = typing.get_origin(tp)
    if origin is typing.Union or origin is types.UnionType:
        args = typing.get_args(tp)
        if value is None and type(None) in args:
            return None
        rest = [a for a in args if a is not type(None)]
        if len(rest) != 1:
            raise _Unsure
        return _decode(rest[0], value)
    if tp is Any:
        return value
    if origin is list:
        if type(value) is not list:
            raise _Unsure
        (item,) = typing.get_args(tp) or (Any,)
        return [_decode(item, v) for v in value]
    if origin is dict:
        if type(value) is not dict:
            raise _Unsure
        key, item = typing.get_args(tp) or (Any, Any)
        if key is not str:
            raise _Unsure
        return {k: _decode(item, v) for k, v in value.items()}
    if dataclasses.is_dataclass(tp):
        return _object(tp, value)
    if tp is float:
        if type(value) is float:
            return value
        if type(value) is int:
            return float(value)  # as dataclasses_json does
        raise _Unsure
    if tp in (int, str, bool):
        if type(value) is tp:
            return value
        raise _Unsure
    raise _Unsure


def _object(cls: Any, value: Any) -> Any:
    if type(value) is not dict:
        raise _Unsure
    fields = _fields(cls)
    kwargs = {}
    for key, item in value.items():
        if key not in fields:
            raise _Unsure
        if key == "attributes" and cls.__name__ == "Primitive":
            # kept as a dict here; fast_from_json makes it Attributes, as from_json does
            if type(item) is not dict or any(type(v) is not int for v in item.values()):
                raise _Unsure
            kwargs[key] = dict(item)
            continue
        kwargs[key] = _decode(fields[key], item)
    return cls(**kwargs)


def fast_from_json(raw: dict[str, Any]) -> Any:
    """``pygltflib.GLTF2`` equal to ``GLTF2.from_json(json.dumps(raw))``, or None when
    ``raw`` has anything this fast path is not sure about."""
    import pygltflib

    try:
        doc = _object(pygltflib.GLTF2, raw)
    except _Unsure:
        return None
    # what GLTF2.from_json does after decoding
    for mesh in doc.meshes:
        for primitive in mesh.primitives:
            raw_attributes = primitive.attributes
            if raw_attributes:
                if not isinstance(raw_attributes, dict):
                    return None
                primitive.attributes = pygltflib.Attributes(**raw_attributes)
    return doc
