"""`dataclasses.dataclass`, made in a fraction of the time on Python 3.11 and 3.12.

Every run imports some 80 dataclasses, and those Pythons compile each generated method
with an `exec` of its own (six for a frozen class: `__init__`, `__repr__`, `__eq__`,
`__hash__`, `__setattr__`, `__delattr__`), about 0.7 ms a class, most of the import time
of mpmlc's own modules. `dataclass` here takes the same arguments and makes the same
class with one `exec` (its `__init__`, so that constructing stays as fast) and closures
for the other methods: the standard library collects the fields (`fields`, `replace`,
`asdict`, `__match_args__` and `__dataclass_params__` are its own), and the methods do
exactly what the generated ones do (the same tuples compared and hashed, the same repr,
`FrozenInstanceError` with the same words, the same `__init__` signature and default
docstring; with `order`, the four comparisons of the same tuples). Anything outside what
mpmlc's classes use (`unsafe_hash`, `slots`, `kw_only`, `InitVar`, fields with `init`,
`repr`, `compare` or `hash` given, a method the class defines itself, a field named
`self`) goes to `dataclasses.dataclass` as it is, and so does everything on Python 3.13
and later, which makes a class's methods in one `exec` itself. tests/test_records.py holds
each of mpmlc's classes to the standard library's.
"""

from __future__ import annotations

import dataclasses
import inspect
import operator
import sys
from collections.abc import Callable
from typing import Any, TypeVar, dataclass_transform

_T = TypeVar("_T")
_ORDER = (("__lt__", operator.lt), ("__le__", operator.le), ("__gt__", operator.gt),
          ("__ge__", operator.ge))
_OWN = ("__init__", "__repr__", "__eq__", "__hash__", "__setattr__", "__delattr__",
        *(name for name, _ in _ORDER))
_FAST = frozenset({"init", "repr", "eq", "order", "frozen"})
_STANDARD = sys.version_info >= (3, 13)
# the generated __repr__'s guard against cycles (it prints "..." for an instance inside
# itself), the standard library's own
_recursive: Callable[[Callable[[Any], str]], Callable[[Any], str]] = \
    dataclasses._recursive_repr  # type: ignore[attr-defined]


@dataclass_transform(field_specifiers=(dataclasses.field, dataclasses.Field))
def dataclass(cls: type[_T] | None = None, /, **options: bool) -> Any:
    """`dataclasses.dataclass(cls, **options)`, the same class made faster (above)."""
    def wrap(cls: type[_T]) -> type[_T]:
        if _STANDARD or not _simple(cls, options):
            made: type[_T] = dataclasses.dataclass(cls, **options)
            return made
        return _make(cls, options.get("eq", True), options.get("order", False),
                     options.get("frozen", False))
    return wrap if cls is None else wrap(cls)


def _odd_name(name: str) -> bool:
    """A field the generated `__init__` would spell otherwise (`self`, or a name that
    could meet the helpers' own `__` names)."""
    return name == "self" or name.startswith("__")


def _plain(field: dataclasses.Field[Any]) -> bool:
    """Whether a field asks for nothing but a default or a default factory."""
    return (field.init and field.repr and field.compare and field.hash is None
            and field.kw_only in (dataclasses.MISSING, False)
            and not (field.name and _odd_name(field.name)))  # None before it is collected


def _simple(cls: type, options: dict[str, bool]) -> bool:
    """Whether `cls` and `options` are within what `_make` writes exactly."""
    if not set(options) <= _FAST or not options.get("init", True) or \
            not options.get("repr", True) or \
            (options.get("order", False) and not options.get("eq", True)) or \
            any(name in cls.__dict__ for name in _OWN):
        return False
    annotations = inspect.get_annotations(cls)
    for name, annotation in annotations.items():
        if _odd_name(name) or isinstance(annotation, dataclasses.InitVar) or \
                annotation is dataclasses.KW_ONLY or \
                (isinstance(annotation, str) and ("InitVar" in annotation
                                                  or "KW_ONLY" in annotation)):
            return False
    if any(isinstance(v, dataclasses.Field) and not _plain(v) for v in cls.__dict__.values()):
        return False
    for base in cls.__mro__[1:]:
        inherited = base.__dict__.get("__dataclass_fields__", {})
        if any(f._field_type is not dataclasses._FIELD_CLASSVAR  # type: ignore[attr-defined]
               and (f._field_type is not dataclasses._FIELD  # type: ignore[attr-defined]
                    or not _plain(f)) for f in inherited.values()):
            return False
    return True


def _make(cls: type[_T], eq: bool, order: bool, frozen: bool) -> type[_T]:
    documented = bool(cls.__doc__)
    inherits = any("__dataclass_fields__" in b.__dict__ for b in cls.__mro__[1:])
    # a dataclass base: the standard library checks that both are frozen or neither, and
    # writes __setattr__ and __delattr__ itself
    cls = dataclasses.dataclass(cls, init=False, repr=False, eq=False,
                                frozen=frozen and inherits)
    fields = dataclasses.fields(cls)  # type: ignore[arg-type]
    names = tuple(f.name for f in fields)
    _set(cls, _init(cls, fields, frozen))
    _set(cls, _repr(names))
    if eq:
        get = _getter(names)
        _set(cls, _eq(get))
        for name, op in _ORDER if order else ():
            _set(cls, _compare(name, op, get))
        if frozen:
            _set(cls, _hash(get))
        else:
            cls.__hash__ = None  # type: ignore[assignment]
    if frozen and not inherits:
        for method in _frozen(cls, names):
            _set(cls, method)
    params = cls.__dataclass_params__  # type: ignore[attr-defined]
    params.init = params.repr = True
    params.eq, params.order, params.frozen = eq, order, frozen
    if not documented:
        try:
            signature = str(inspect.signature(cls)).replace(" -> None", "")
        except (TypeError, ValueError):
            signature = ""
        cls.__doc__ = cls.__name__ + signature
    return cls


def _set(cls: type, method: Callable[..., Any]) -> None:
    method.__qualname__ = f"{cls.__qualname__}.{method.__name__}"
    method.__module__ = cls.__module__
    setattr(cls, method.__name__, method)


def _init(cls: type, fields: tuple[dataclasses.Field[Any], ...],
          frozen: bool) -> Callable[..., None]:
    """The generated `__init__`: the same parameters, defaults and annotations, each
    field assigned in order (through object.__setattr__ when frozen), then
    `__post_init__()` when the class has one."""
    seen_default = False
    for f in fields:
        if f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING:
            seen_default = True
        elif seen_default:
            raise TypeError(f"non-default argument {f.name!r} follows default argument")
    scope: dict[str, Any] = {"__set": object.__setattr__,
                             "__factory": dataclasses._HAS_DEFAULT_FACTORY}  # type: ignore[attr-defined]
    params, lines = [], []
    for f in fields:
        value = f.name
        if f.default_factory is not dataclasses.MISSING:
            scope[f"__default_{f.name}"] = f.default_factory
            params.append(f"{f.name}=__factory")
            value = f"__default_{f.name}() if {f.name} is __factory else {f.name}"
        elif f.default is not dataclasses.MISSING:
            scope[f"__default_{f.name}"] = f.default
            params.append(f"{f.name}=__default_{f.name}")
        else:
            params.append(f.name)
        lines.append(f"__set(self, {f.name!r}, {value})" if frozen else
                     f"self.{f.name} = {value}")
    if hasattr(cls, "__post_init__"):
        lines.append("self.__post_init__()")
    source = (f"def __init__(self, {', '.join(params)}):\n "
              + ("\n ".join(lines) or "pass"))
    exec(source, scope)
    init: Callable[..., None] = scope["__init__"]
    init.__annotations__ = {f.name: f.type for f in fields} | {"return": None}
    return init


def _getter(names: tuple[str, ...]) -> Callable[[Any], tuple[Any, ...]]:
    """The tuple of the fields' values, as the generated methods spell it."""
    if len(names) > 1:
        return operator.attrgetter(*names)
    if names:
        one = operator.attrgetter(names[0])
        return lambda obj: (one(obj),)
    return lambda obj: ()


def _repr(names: tuple[str, ...]) -> Callable[[Any], str]:
    @_recursive
    def __repr__(self: Any) -> str:
        name: str = self.__class__.__qualname__
        return name + "(" + ", ".join(
            f"{field}={getattr(self, field)!r}" for field in names) + ")"
    return __repr__


def _eq(get: Callable[[Any], tuple[Any, ...]]) -> Callable[[Any, Any], Any]:
    def __eq__(self: Any, other: Any) -> Any:
        if other.__class__ is self.__class__:
            return get(self) == get(other)
        return NotImplemented
    return __eq__


def _compare(name: str, op: Callable[[Any, Any], Any],
             get: Callable[[Any], tuple[Any, ...]]) -> Callable[[Any, Any], Any]:
    def compare(self: Any, other: Any) -> Any:
        if other.__class__ is self.__class__:
            return op(get(self), get(other))
        return NotImplemented
    compare.__name__ = name
    return compare


def _hash(get: Callable[[Any], tuple[Any, ...]]) -> Callable[[Any], int]:
    def __hash__(self: Any) -> int:
        return hash(get(self))
    return __hash__


def _frozen(cls: type, names: tuple[str, ...]) -> tuple[Callable[..., None], ...]:
    def __setattr__(self: object, name: str, value: Any) -> None:
        if type(self) is cls or name in names:
            raise dataclasses.FrozenInstanceError(f"cannot assign to field {name!r}")
        super(cls, self).__setattr__(name, value)  # type: ignore[arg-type]  # mypy: a variable

    def __delattr__(self: object, name: str) -> None:
        if type(self) is cls or name in names:
            raise dataclasses.FrozenInstanceError(f"cannot delete field {name!r}")
        super(cls, self).__delattr__(name)  # type: ignore[arg-type]
    return __setattr__, __delattr__
