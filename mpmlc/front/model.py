"""The immutable model of an MPML3D document: what the front end hands to the timeline.

Every node is a frozen dataclass with tuples and carries the `Span` it came from. The
model holds only what parsed: a node whose text could not be read is left out (its
diagnostic is in the sink), so later stages never see half-built values.
"""

from __future__ import annotations

from dataclasses import field
from pathlib import Path

from mpmlc.diagnostics import Span
from mpmlc.front.nodes import ActionNode
from mpmlc.records import dataclass

Value = str | float | bool  # a literal argument of an action call


@dataclass(frozen=True)
class Argument:
    """One argument of a call: `name` is set for keyword arguments (`volume=0.8`)."""

    value: Value
    span: Span
    name: str | None = None


@dataclass(frozen=True)
class Call:
    """`receiver.verb(args)`, parsed from an Action's text (language.md section 2)."""

    receiver: str
    verb: str
    args: tuple[Argument, ...]
    span: Span  # the whole call
    receiver_span: Span
    verb_span: Span

    def positional(self) -> tuple[Argument, ...]:
        return tuple(a for a in self.args if a.name is None)

    def keywords(self) -> dict[str, Argument]:
        return {a.name: a for a in self.args if a.name is not None}


@dataclass(frozen=True)
class SyncRef:
    """`start="ID:start"`, `"ID:end"`, `"ID:wN"`, with an optional offset in seconds."""

    action_id: str
    point: str  # "start" | "end" | "word"
    word: int | None  # 1-based word index for point == "word"
    offset: float
    span: Span


@dataclass(frozen=True)
class Action:
    """One Action element: its parsed call (None when the text did not parse) and the
    call bound into its typed node (None when the call has an error)."""

    text: str
    call: Call | None
    span: Span
    id: str | None = None
    start: SyncRef | None = None
    align: str | None = None  # a phase name of the gesture, only with `start`
    node: ActionNode | None = None


# A 6 MB document has 64,000 actions; a frozen dataclass's __init__ sets each field with
# object.__setattr__, which costs three to four times what filling the instance's
# __dict__ does. The front end's fast path makes its Arguments, Calls and Actions with
# these; the results equal the ordinary ones (tests/front/test_front.py checks that the
# fields are the dataclasses' own, in order, so a new field cannot be forgotten here).
_new = object.__new__


def new_argument(value: Value, span: Span, name: str | None) -> Argument:
    """`Argument(value, span, name)`, without the frozen dataclass's `__init__`.

    >>> new_argument(1.0, Span("f"), "volume") == Argument(1.0, Span("f"), "volume")
    True
    """
    argument = _new(Argument)
    d = argument.__dict__
    d["value"], d["span"], d["name"] = value, span, name
    return argument


def new_call(receiver: str, verb: str, args: tuple[Argument, ...], span: Span,
             receiver_span: Span, verb_span: Span) -> Call:
    """`Call(...)` with every field, without the frozen dataclass's `__init__`."""
    call = _new(Call)
    d = call.__dict__
    d["receiver"], d["verb"], d["args"] = receiver, verb, args
    d["span"], d["receiver_span"], d["verb_span"] = span, receiver_span, verb_span
    return call


def new_sync(action_id: str, point: str, word: int | None, offset: float,
             span: Span) -> SyncRef:
    """`SyncRef(...)` with every field, without the frozen dataclass's `__init__`."""
    ref = _new(SyncRef)
    d = ref.__dict__
    d["action_id"], d["point"], d["word"], d["offset"], d["span"] = (
        action_id, point, word, offset, span)
    return ref


def new_action(text: str, call: Call | None, span: Span, id: str | None,
               start: SyncRef | None, align: str | None, node: ActionNode | None) -> Action:
    """`Action(...)` with every field, without the frozen dataclass's `__init__`."""
    action = _new(Action)
    d = action.__dict__
    d["text"], d["call"], d["span"] = text, call, span
    d["id"], d["start"], d["align"], d["node"] = id, start, align, node
    return action


@dataclass(frozen=True)
class Task:
    """A task: its actions in order, its priority, the perceptions that start it."""

    name: str
    priority: int
    actions: tuple[Action, ...]
    span: Span
    start_on: tuple[str, ...] = ()  # perception names


@dataclass(frozen=True)
class Perception:
    """A perception the document declares (a name tasks can start on)."""

    name: str
    span: Span


@dataclass(frozen=True)
class Binding:
    """`BindParameter`: maps a state parameter through a polynomial into a motion's slot.

    `mapping` holds the coefficients highest power first, as numpy.polyval reads them.
    """

    type: str  # "gesture" | "secondary"
    motion: str
    slot: str
    mapping: tuple[float, ...]
    span: Span

    def apply(self, x: float) -> float:
        """Evaluate the mapping polynomial (Horner; no numpy so validate stays light).

        >>> Binding("gesture", "beat", "volume", (5.0, 4.0), Span("f")).apply(0.5)
        6.5
        """
        result = 0.0
        for c in self.mapping:
            result = result * x + c
        return result


@dataclass(frozen=True)
class StateParameter:
    """An entity's state parameter: its range, default and bindings to adverbs."""

    name: str
    type: str  # "float" | "int" | "bool"
    min: float
    max: float
    default: float
    bindings: tuple[Binding, ...]
    span: Span


@dataclass(frozen=True)
class Property:
    """An entity's `<Property>`: a name and its text."""

    name: str
    value: str
    span: Span
    secret: bool = False  # password-like: never copied into any output


@dataclass(frozen=True)
class Resource:
    """An entity's `<Resource>`: its type and the path it names."""

    type: str  # "model" | "motions" | anything else (kept as metadata)
    value: str
    span: Span


@dataclass(frozen=True)
class Entity:
    """A scene entity. `type == "human"` is animated; others are static props.

    `model_path` and `library_path` are the resolved files (None when unresolved or
    absent); `library_path` falls back to the library that comes with the model.
    """

    type: str
    name: str
    span: Span
    resource_path: str | None = None
    resources: tuple[Resource, ...] = ()
    properties: tuple[Property, ...] = ()
    state_parameters: tuple[StateParameter, ...] = ()
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)  # metres
    orientation: float = 0.0  # yaw in degrees, about +Y
    voice: str | None = None
    speech_rate: float = 150.0  # words per minute
    model_path: Path | None = None
    library_path: Path | None = None

    @property
    def animated(self) -> bool:
        return self.type == "human"

    def state_parameter(self, name: str) -> StateParameter | None:
        return next((p for p in self.state_parameters if p.name == name), None)

    def public_properties(self) -> dict[str, str]:
        """Properties safe to copy into outputs (password-like ones left out)."""
        return {p.name: p.value for p in self.properties if not p.secret}


@dataclass(frozen=True)
class Document:
    """A whole MPML3D document, as the front end built it."""

    path: Path
    version: str
    entities: tuple[Entity, ...]
    perceptions: tuple[Perception, ...]
    tasks: tuple[Task, ...]
    start_immediately: tuple[str, ...]
    span: Span
    scene_name: str | None = None
    secrets: frozenset[str] = field(default_factory=frozenset)  # values to redact everywhere

    def entity(self, name: str) -> Entity | None:
        return next((e for e in self.entities if e.name == name), None)

    def task(self, name: str) -> Task | None:
        return next((t for t in self.tasks if t.name == name), None)
