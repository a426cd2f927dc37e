"""mpmlc.records.dataclass makes the class dataclasses.dataclass makes: every dataclass of
mpmlc against its twin, the same module run again with the standard library's."""

from __future__ import annotations

import copy
import dataclasses
import importlib.util
import inspect
import pickle
import sys
from pathlib import Path
from types import ModuleType
from typing import Any, ClassVar

import pytest

from mpmlc import records

PACKAGE = Path(__file__).resolve().parents[1] / "mpmlc"
USERS = sorted(".".join(p.relative_to(PACKAGE.parent).with_suffix("").parts)
               for p in PACKAGE.rglob("*.py")
               if "from mpmlc.records import" in p.read_text(encoding="utf-8"))
_PARAMS = ("init", "repr", "eq", "order", "unsafe_hash", "frozen")
_ORDER = ("__lt__", "__le__", "__gt__", "__ge__")


def _twin(name: str, monkeypatch: pytest.MonkeyPatch) -> ModuleType:
    """The module `name` executed afresh with `records.dataclass` the standard one."""
    spec = importlib.util.find_spec(name)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    with monkeypatch.context() as patch:
        patch.setattr(records, "_STANDARD", True)
        patch.setitem(sys.modules, name, module)  # for dataclasses' own lookups
        spec.loader.exec_module(module)
    return module


def _classes(module: ModuleType) -> dict[str, type]:
    return {k: v for k, v in vars(module).items() if isinstance(v, type)
            and dataclasses.is_dataclass(v) and v.__module__ == module.__name__}


class _Value:
    """A field value that compares, hashes and prints by its number."""

    def __init__(self, n: int) -> None:
        self.n = n

    def __eq__(self, other: object) -> bool:
        return isinstance(other, _Value) and other.n == self.n

    def __hash__(self) -> int:
        return hash(("value", self.n))

    def __repr__(self) -> str:
        return f"V{self.n}"


def _outcome(call: Any) -> Any:
    try:
        return ("value", call())
    except Exception as exc:
        return ("raised", type(exc), str(exc))


def _behaviour(cls: type) -> list[Any]:
    """What a caller can see of a dataclass and of its instances."""
    fields = dataclasses.fields(cls)
    seen: list[Any] = [
        str(inspect.signature(cls)), cls.__doc__, getattr(cls, "__match_args__", None),
        [(f.name, f.type, f.default, f.default_factory, f.init, f.repr, f.compare, f.hash,
          f.kw_only) for f in fields],
        [getattr(cls.__dataclass_params__, p) for p in _PARAMS],  # type: ignore[attr-defined]
        cls.__hash__ is None, "__eq__" in cls.__dict__, "__setattr__" in cls.__dict__,
        [name in cls.__dict__ for name in _ORDER],
        {n: getattr(cls, n) for n in (f.name for f in fields) if n in cls.__dict__},
    ]
    if hasattr(cls, "__post_init__"):  # needs real values
        return seen
    one = cls(*(_Value(i) for i in range(len(fields))))
    same = cls(*(_Value(i) for i in range(len(fields))))
    other = cls(*(_Value(i + 1) for i in range(len(fields))))
    seen += [repr(one), _outcome(lambda: one == same), _outcome(lambda: one == other),
             _outcome(lambda: one != same), _outcome(lambda: one == 1),
             _outcome(lambda: hash(one) == hash(same)),
             _outcome(lambda: one < other), _outcome(lambda: other <= one),
             _outcome(lambda: one > 1), _outcome(lambda: sorted([other, one])[0] is one),
             _outcome(lambda: hash(one) if cls.__hash__ is not object.__hash__ else None)]
    if fields:
        name = fields[0].name
        seen += [_outcome(lambda: setattr(one, name, _Value(9))),
                 _outcome(lambda: getattr(one, name)),
                 _outcome(lambda: delattr(same, name)),
                 _outcome(lambda: setattr(other, "elsewhere", 1)),
                 _outcome(lambda: delattr(other, "elsewhere")),
                 repr(dataclasses.replace(other, **{name: _Value(7)})),
                 dataclasses.astuple(other) == tuple(_Value(i + 1) for i in range(len(fields)))]
    clone = copy.deepcopy(other)
    seen += [repr(clone), vars(clone) == vars(other)]
    return seen


def _fast(cls: type) -> bool:
    """Made by records' own path (the standard library's `__init__` is a local function
    of its `__create_fn__`)."""
    return cls.__init__.__code__.co_qualname == "__init__" and \
        cls.__repr__.__wrapped__.__code__.co_filename == records.__file__  # type: ignore[attr-defined]


def _same(fast: type, standard: type) -> list[str]:
    """What differs between a class and its twin (nothing, when they agree)."""
    a, b = _behaviour(fast), _behaviour(standard)
    return [f"{fast.__qualname__}[{i}]: {x!r} != {y!r}"
            for i, (x, y) in enumerate(zip(a, b, strict=True)) if x != y]


def test_every_user_is_found() -> None:
    assert {"mpmlc.library.types", "mpmlc.diagnostics.core", "mpmlc.timeline.types"} <= set(USERS)


@pytest.mark.parametrize("name", USERS)
def test_each_class_is_the_standard_one(name: str, monkeypatch: pytest.MonkeyPatch) -> None:
    module = importlib.import_module(name)
    twin = _twin(name, monkeypatch)
    fast, standard = _classes(module), _classes(twin)
    assert fast.keys() == standard.keys() and fast
    for key, cls in fast.items():
        assert _same(cls, standard[key]) == []
        assert not _fast(standard[key])
    assert any(_fast(cls) for cls in fast.values())


@records.dataclass(frozen=True)
class Frozen:
    """A frozen record."""

    a: int
    b: str = "b"
    c: tuple[int, ...] = dataclasses.field(default_factory=tuple)
    kind: ClassVar[str] = "frozen"


@records.dataclass
class Mutable:
    a: int
    b: list[int] = dataclasses.field(default_factory=list)

    def __post_init__(self) -> None:
        self.b.append(self.a)


@records.dataclass(frozen=True, eq=False)
class Opaque:
    a: int


@records.dataclass(frozen=True)
class Empty:
    pass


@records.dataclass(frozen=True)
class Base:
    a: int


@records.dataclass(frozen=True)
class Derived(Base):
    b: int = 2


@records.dataclass(frozen=True, order=True)
class Ordered:
    a: int


def test_the_forms_mpmlc_uses() -> None:
    assert Frozen(1) == Frozen(1, "b", ()) and hash(Frozen(1)) == hash((1, "b", ()))
    assert repr(Frozen(1, c=(2,))) == "Frozen(a=1, b='b', c=(2,))"
    with pytest.raises(dataclasses.FrozenInstanceError, match="cannot assign to field 'a'"):
        Frozen(1).a = 2  # type: ignore[misc]
    assert Mutable(3).b == [3] and Mutable.__hash__ is None
    assert Opaque(1) != Opaque(1) and hash(Opaque(1)) != hash((1,))
    assert repr(Empty()) == "Empty()" and Empty() == Empty() and hash(Empty()) == hash(())
    assert Derived(1) == Derived(1, 2) and repr(Derived(1)) == "Derived(a=1, b=2)"
    assert Ordered(1) < Ordered(2) and not Ordered(2) <= Ordered(1)
    assert sorted([Ordered(3), Ordered(1)]) == [Ordered(1), Ordered(3)]
    assert Empty.__doc__ == "Empty()" and Mutable.__doc__ is not None
    assert pickle.loads(pickle.dumps(Frozen(1, "x", (3,)))) == Frozen(1, "x", (3,))
    assert all(_fast(made) for made in (Frozen, Mutable, Opaque, Empty, Derived, Ordered))


def test_the_local_forms_against_the_standard_library(monkeypatch: pytest.MonkeyPatch) -> None:
    twin = _twin(__name__, monkeypatch)
    for key, cls in _classes(sys.modules[__name__]).items():
        assert _same(cls, _classes(twin)[key]) == []


def test_what_it_does_not_write_goes_to_the_standard_library() -> None:
    @records.dataclass(frozen=True)
    class Hidden:
        a: int = dataclasses.field(repr=False)

    @records.dataclass(frozen=True, kw_only=True)
    class Keywords:
        a: int

    @records.dataclass
    class Own:
        a: int

        def __repr__(self) -> str:
            return "own"

    with pytest.raises(TypeError, match="Cannot overwrite attribute __lt__"):
        @records.dataclass(order=True)
        class OwnOrder:
            a: int

            def __lt__(self, other: object) -> bool:
                return True
    with pytest.raises(ValueError, match="eq must be true if order is true"):
        @records.dataclass(order=True, eq=False)
        class Unordered:
            a: int

    assert not any(cls.__init__.__code__.co_qualname == "__init__"
                   for cls in (Hidden, Keywords, Own))
    assert repr(Hidden(1)) == "test_what_it_does_not_write_goes_to_the_standard_library" \
        ".<locals>.Hidden()"
    assert repr(Own(1)) == "own" and Keywords(a=1).a == 1
    with pytest.raises(TypeError, match="non-default argument 'b' follows default argument"):
        @records.dataclass
        class Wrong:
            a: int = 1
            b: int  # type: ignore[misc]


def test_a_difference_is_seen() -> None:
    """Negative control: a class whose hash, repr or frozenness differs from its twin's."""
    @records.dataclass(frozen=True)
    class One:
        """The same class."""

        a: int

    @dataclasses.dataclass(frozen=True)
    class Two:
        """The same class."""

        a: int

    Two.__qualname__, Two.__name__ = One.__qualname__, One.__name__
    assert _same(One, Two) == []
    One.__hash__ = lambda self: 1  # type: ignore[assignment,method-assign]
    assert _same(One, Two) != []

    @dataclasses.dataclass(frozen=True, repr=False)
    class Three:
        """The same class."""

        a: int

    Three.__qualname__, Three.__name__ = Two.__qualname__, Two.__name__
    assert _same(Two, Three) != []

    @dataclasses.dataclass
    class Four:
        """The same class."""

        a: int

    Four.__qualname__, Four.__name__ = Two.__qualname__, Two.__name__
    assert _same(Two, Four) != []
