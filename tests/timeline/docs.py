"""Building `Document` values directly in Python for timeline tests."""

from __future__ import annotations

import dataclasses
import re
from functools import cache
from pathlib import Path

from mpmlc.diagnostics import Sink, Span
from mpmlc.front import checks
from mpmlc.front.model import (
    Action,
    Argument,
    Binding,
    Call,
    Document,
    Entity,
    Perception,
    StateParameter,
    SyncRef,
    Task,
)
from mpmlc.library.decl import LibraryDecl

S = Span("test.mpml")
LIB = Path("synth.xml")
_TOKEN = re.compile(
    r"""\s*(?:(\w+)\s*=\s*)?("(?:[^"\\]|\\.)*"|'[^']*'|[-+0-9.eE]+|true|false)\s*""")


def call(text: str) -> Call:
    m = re.fullmatch(r"\s*(\w+)\.(\w+)\((.*)\)\s*", text, re.S)
    assert m, text
    receiver, verb, rest = m.groups()
    args = []
    pos = 0
    while pos < len(rest):
        t = _TOKEN.match(rest, pos)
        assert t, rest[pos:]
        name, raw = t.groups()
        if raw[0] in "\"'":
            value: str | float | bool = raw[1:-1]
        elif raw in ("true", "false"):
            value = raw == "true"
        else:
            value = float(raw)
        args.append(Argument(value, S, name))
        pos = t.end()
        if pos < len(rest) and rest[pos] == ",":
            pos += 1
    return Call(receiver, verb, tuple(args), S, S, S)


def sync(text: str) -> SyncRef:
    m = re.fullmatch(r"(\w+):(start|end|w(\d+))([-+][0-9.]+)?", text)
    assert m, text
    point = m.group(2)
    word = int(m.group(3)) if m.group(3) else None
    return SyncRef(m.group(1), "word" if word else point, word,
                   float(m.group(4) or 0.0), S)


def act(text: str, id: str | None = None, start: str | None = None,
        align: str | None = None) -> Action:
    return Action(text, call(text), S, id, sync(start) if start else None, align)


def task(name: str, *actions: Action, priority: int = 0, on: tuple[str, ...] = ()) -> Task:
    return Task(name, priority, tuple(actions), S, on)


def agent(name: str, *params: StateParameter, rate: float = 150.0) -> Entity:
    return Entity("human", name, S, state_parameters=params, speech_rate=rate,
                  library_path=LIB)


def param(name: str, default: float, *bindings: tuple[str, str, tuple[float, ...]],
          lo: float = 0.0, hi: float = 1.0) -> StateParameter:
    return StateParameter(name, "float", lo, hi, default,
                          tuple(Binding("gesture", m, s, mp, S) for m, s, mp in bindings), S)


@cache
def _synth_decl() -> LibraryDecl:
    from tests.timeline.synth import synthetic_library

    return synthetic_library().decl


def document(entities: list[Entity], tasks: list[Task], start: tuple[str, ...],
             perceptions: tuple[str, ...] = ()) -> Document:
    """The document, each call bound into its action node as the front end does (the
    synthetic library for entities that use it); a call with an error gets no node."""
    names = checks.Names({e.name: e for e in entities}, perceptions)
    decls = {e.name: _synth_decl() if e.library_path == LIB else None for e in entities}

    def bound(action: Action) -> Action:
        if action.call is None:
            return action
        node, _ = checks.check_call(action.call, names, decls, Sink())
        return dataclasses.replace(action, node=node)

    tasks = [dataclasses.replace(t, actions=tuple(bound(a) for a in t.actions))
             for t in tasks]
    return Document(Path("test.mpml"), "1.0", tuple(entities),
                    tuple(Perception(p, S) for p in perceptions), tuple(tasks), start, S)
