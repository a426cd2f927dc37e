"""glTF JSON as plain objects with pygltflib's fields, without importing pygltflib.

Reading footage and models needs only attribute access to the glTF's objects
(``doc.accessors[i].count``, ``prim.attributes.POSITION``). pygltflib costs about 60 ms to
import (dataclasses_json, marshmallow) on every simulate that loads a library. When every
key of the JSON is a field of its class in `gltf_fields.FIELDS` and every value has
exactly the field's type, this builds objects whose attributes equal those of
``pygltflib.GLTF2.from_json`` (tests/library/test_gltf_light.py compares them on every
glTF in the repository); anything else returns
None and the caller goes through pygltflib as before, so odd and hostile files behave
exactly as they did.
"""

from __future__ import annotations

from typing import Any

from mpmlc.library.gltf_fields import FIELDS

_ATTRIBUTES = ("POSITION", "NORMAL", "TANGENT", "TEXCOORD_0", "TEXCOORD_1", "COLOR_0",
               "JOINTS_0", "WEIGHTS_0")


class GltfObject:
    """One glTF object: its fields as attributes (the class name as pygltflib's)."""

    def __init__(self, kind: str, fields: dict[str, Any]) -> None:
        self.__dict__.update(fields)
        self._kind = kind  # not a glTF field name (they never start with _)

    def __repr__(self) -> str:
        fields = ", ".join(f"{k}={v!r}" for k, v in vars(self).items() if k != "_kind")
        return f"{self._kind}({fields})"


class _Unsure(Exception):
    """Not exactly of the field's type: leave it to pygltflib."""


def _attributes(value: Any) -> Any:
    # what from_json makes of "attributes": Attributes(**dict) for a non-empty dict,
    # the dict itself when empty (Attributes accepts any key)
    if type(value) is not dict or any(type(v) is not int for v in value.values()):
        raise _Unsure
    if not value:
        return {}
    return GltfObject("Attributes", {**dict.fromkeys(_ATTRIBUTES), **value})


def _decode(spec: str, value: Any) -> Any:
    if spec[0] == "?":
        return None if value is None else _decode(spec[1:], value)
    if spec == "any":
        return value
    if spec[0] == "[":
        if type(value) is not list:
            raise _Unsure
        item = spec[1:-1]
        return [_decode(item, v) for v in value]
    if spec[0] == "{":
        if type(value) is not dict:
            raise _Unsure
        item = spec[1:-1]
        return {k: _decode(item, v) for k, v in value.items()}
    if spec == "float":
        if type(value) is float:
            return value
        if type(value) is int:
            return float(value)  # as dataclasses_json does
        raise _Unsure
    if spec in ("int", "str", "bool"):
        if type(value).__name__ == spec:
            return value
        raise _Unsure
    if spec in FIELDS:
        return _object(spec, value)
    raise _Unsure


def _object(kind: str, value: Any) -> GltfObject:
    if type(value) is not dict:
        raise _Unsure
    table = FIELDS[kind]
    fields: dict[str, Any] = {}
    for key, item in value.items():
        spec = table.get(key)
        if spec is None:
            raise _Unsure
        if kind == "Primitive" and key == "attributes":
            fields[key] = _attributes(item)
        elif kind == "Primitive" and key == "targets":
            # morph targets: from_json leaves them dicts of accessor indices
            if type(item) is not list or any(type(t) is not dict or any(
                    type(v) is not int for v in t.values()) for t in item):
                raise _Unsure
            fields[key] = [dict(t) for t in item]
        else:
            fields[key] = _decode(spec[0], item)
    for key, (_, default) in table.items():
        if key in fields:
            continue
        if default == "=Attributes":
            fields[key] = GltfObject("Attributes", dict.fromkeys(_ATTRIBUTES))
        elif (isinstance(default, str) and default.startswith("=")) or default == "required":
            raise _Unsure
        else:
            fields[key] = (list(default) if isinstance(default, list)
                           else dict(default) if isinstance(default, dict) else default)
    return GltfObject(kind, fields)


def light_from_json(raw: dict[str, Any]) -> GltfObject | None:
    """Objects with the attributes of ``GLTF2.from_json(json.dumps(raw))``, or None when
    ``raw`` has anything this path is not sure about."""
    try:
        return _object("GLTF2", raw)
    except (_Unsure, RecursionError):
        return None
