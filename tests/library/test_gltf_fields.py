"""gltf_fields.FIELDS is pygltflib's dataclasses (regenerate it when pygltflib changes)."""
from __future__ import annotations

import dataclasses
import types
import typing
from typing import Any

import pygltflib


def spec(tp: Any) -> str:
    origin = typing.get_origin(tp)
    if origin is typing.Union or origin is types.UnionType:
        rest = [a for a in typing.get_args(tp) if a is not type(None)]
        if len(rest) != 1 or type(None) not in typing.get_args(tp):
            return "unsure"
        return "?" + spec(rest[0])
    if tp is Any:
        return "any"
    if origin is list:
        (item,) = typing.get_args(tp) or (Any,)
        return "[" + spec(item) + "]"
    if origin is dict:
        key, item = typing.get_args(tp) or (Any, Any)
        return "{" + spec(item) + "}" if key is str else "unsure"
    if tp is pygltflib.Attributes:
        return "Attributes"
    if dataclasses.is_dataclass(tp):
        return tp.__name__
    if tp in (int, str, bool, float):
        return tp.__name__
    return "unsure"


def default(f: dataclasses.Field[Any]) -> Any:
    if f.default is not dataclasses.MISSING:
        return f.default
    if f.default_factory is not dataclasses.MISSING:
        value = f.default_factory()
        if isinstance(value, (list, dict)) and all(
                type(v) in (int, float, str, bool) for v in (value if isinstance(value, list)
                                                            else value.values())):
            return value
        return "=" + type(value).__name__  # an object: built fresh (Attributes) or required
    return "required"


def derive() -> dict[str, dict[str, tuple[str, Any]]]:
    out: dict[str, dict[str, tuple[str, Any]]] = {}
    todo: list[Any] = [pygltflib.GLTF2]
    while todo:
        cls = todo.pop(0)
        if cls.__name__ in out:
            continue
        hints = typing.get_type_hints(cls)
        fields = {f.name: (spec(hints[f.name]), default(f)) for f in dataclasses.fields(cls)
                  if f.init}
        out[cls.__name__] = fields
        for f in dataclasses.fields(cls):
            for name in spec(hints[f.name]).strip("?[]{}").split():
                if hasattr(pygltflib, name) and dataclasses.is_dataclass(getattr(pygltflib, name)):
                    todo.append(getattr(pygltflib, name))
    return out


def test_table_matches_installed_pygltflib() -> None:
    from mpmlc.library.gltf_fields import FIELDS

    assert derive() == FIELDS
