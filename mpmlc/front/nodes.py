"""Typed action nodes: one frozen class per verb, bound once by the front end.

`front/checks.py` binds a call's arguments to the verb's parameters (and a gesture's
adverbs to the motion's adverb names) and returns one of these nodes; the timeline
dispatches on the class (``match node: case Speak(): ...``), as Jinja's compiler does on
its `nodes.py`. A node holds the values the timeline needs, already typed (numbers as
floats, defaults filled). Where they came from is the Action's: `Action.span` and the
spans of `Action.call` (receiver, verb, each argument). A node holds no span, so it is a
plain value that equal calls share (a long document repeats its calls, and the front end
binds each distinct call text once).

Adding a verb: a class here (with ``verb: ClassVar[str]``), its signature and binding in
`checks.py`, one ``case`` in `timeline/verbs.py`.
"""

from __future__ import annotations

from typing import ClassVar

from mpmlc.records import dataclass


@dataclass(frozen=True)
class Node:
    """What every action node has: who does it."""

    receiver: str


@dataclass(frozen=True)
class Gesture(Node):
    """``gesture(motion, adverbs...)``: the literal adverb values by adverb name (in the
    order given: positional, then keywords); unnamed adverbs come from bindings or
    defaults in the timeline. Empty when the entity has no motion library."""

    verb: ClassVar[str] = "gesture"
    motion: str
    adverbs: tuple[tuple[str, float], ...] = ()


@dataclass(frozen=True)
class Speak(Node):
    """``speak(text, seconds=None)``: None lets the speech rate decide."""

    verb: ClassVar[str] = "speak"
    text: str
    seconds: float | None = None


@dataclass(frozen=True)
class Write(Node):
    """``write(text)``: a caption that takes no time."""

    verb: ClassVar[str] = "write"
    text: str


@dataclass(frozen=True)
class Wait(Node):
    """``wait(seconds)``."""

    verb: ClassVar[str] = "wait"
    seconds: float


@dataclass(frozen=True)
class SetStateParameter(Node):
    """``setStateParameter(name, value, seconds=0)``: true/false are 1.0/0.0."""

    verb: ClassVar[str] = "setStateParameter"
    name: str
    value: float
    seconds: float = 0.0


@dataclass(frozen=True)
class Signal(Node):
    """``signal(perception)``: fires the perception, taking no time."""

    verb: ClassVar[str] = "signal"
    perception: str


@dataclass(frozen=True)
class UnknownVerb(Node):
    """A verb mpmlc does not know (warned as S211): skipped, taking no time."""

    verb: str


ActionNode = Gesture | Speak | Write | Wait | SetStateParameter | Signal | UnknownVerb
"""Every kind of action node; `timeline/verbs.py` has a ``case`` for each."""
