"""Checks of one parsed call: receiver, verb, arity, argument types, and, for gestures,
motion and adverb names against the entity's motion library (language.md, section 2).

A call that checks clean is bound once, here, into its typed action node (`nodes.py`):
the timeline reads the node and never the call's arguments.
"""

from __future__ import annotations

from collections.abc import Iterable

from mpmlc.diagnostics import Severity, Sink, Span, codes
from mpmlc.front.model import Argument, Call, Entity
from mpmlc.front.nodes import (
    ActionNode,
    Gesture,
    SetStateParameter,
    Signal,
    Speak,
    UnknownVerb,
    Wait,
    Write,
)
from mpmlc.library.decl import LibraryDecl, MotionDecl
from mpmlc.records import dataclass

# verb -> (parameter name, kind, required); kind: string | number | value (number or bool)
SIGNATURES: dict[str, tuple[tuple[str, str, bool], ...]] = {
    "speak": (("text", "string", True), ("seconds", "number", False)),
    "write": (("text", "string", True),),
    "setStateParameter": (("name", "string", True), ("value", "value", True),
                          ("seconds", "number", False)),
    "wait": (("seconds", "number", True),),
    "signal": (("perception", "string", True),),
}
VERBS = ("gesture", *SIGNATURES)
MAX_SECONDS = 86400.0  # one day: the most --max-duration allows, so no longer call can bake
_KIND_WORDS = {"string": "a string", "number": "a number", "value": "a number or true/false"}


def did_you_mean(name: str, candidates: Iterable[str], what: str) -> str:
    """A hint naming the closest candidate and listing a few.

    >>> did_you_mean("yuko", ["yuki", "ken"], "entities")
    "did you mean 'yuki'? (entities: yuki, ken)"
    """
    names = list(dict.fromkeys(candidates))
    if not names:
        return f"there are no {what}"
    import difflib  # only for a name that is not found

    close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
    listed = ", ".join(names[:8]) + (", ..." if len(names) > 8 else "")
    if close:
        return f"did you mean '{close[0]}'? ({what}: {listed})"
    return f"{what}: {listed}"


def _describe(value: object) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return "a string"
    return "a number"


def _type_ok(value: object, kind: str) -> bool:
    if kind == "string":
        return isinstance(value, str)
    if kind == "number":
        return isinstance(value, float) and not isinstance(value, bool)
    return not isinstance(value, str)


@dataclass(frozen=True)
class Names:
    """What calls may name: the document's entities and perceptions."""

    entities: dict[str, Entity]
    perceptions: tuple[str, ...]


def bind(call: Call, verb: str, params: tuple[tuple[str, str, bool], ...],
         sink: Sink) -> dict[str, Argument] | None:
    """Match arguments to parameters; arity, keyword and type errors go to `sink`."""
    ok = True
    bound: dict[str, Argument] = {}
    positional = call.positional()
    if len(positional) > len(params):
        extra = positional[len(params)]
        listed = ", ".join(p[0] for p in params)
        sink.error(codes.ARITY, f"{verb} takes at most {len(params)} argument"
                   f"{'s' * (len(params) != 1)} ({listed}); this is one too many",
                   extra.span)
        ok = False
    for param, argument in zip(params, positional):
        bound[param[0]] = argument
    names = [p[0] for p in params]
    for name, argument in call.keywords().items():
        if name not in names:
            sink.error(codes.UNKNOWN_KEYWORD, f"{verb} has no parameter '{name}'", argument.span,
                       did_you_mean(name, names, "parameters"))
            ok = False
        elif name in bound:
            sink.error(codes.ARITY, f"'{name}' is given twice", argument.span)
            ok = False
        else:
            bound[name] = argument
    for name, kind, required in params:
        found = bound.get(name)
        if found is None:
            if required:
                sink.error(codes.ARITY, f"{verb} needs {_KIND_WORDS[kind]} '{name}'",
                           call.span, hint=f"for example {_example(verb)}")
                ok = False
            continue
        argument = found
        if not _type_ok(argument.value, kind):
            sink.error(codes.ARGUMENT_TYPE, f"'{name}' of {verb} must be {_KIND_WORDS[kind]}, not "
                       f"{_describe(argument.value)}", argument.span)
            ok = False
        elif name == "seconds" and float(argument.value) < 0:
            sink.error(codes.BAD_NUMBER, f"seconds must not be negative ({argument.value:g})",
                       argument.span)
            ok = False
        elif name == "seconds" and float(argument.value) > MAX_SECONDS:
            sink.error(codes.BAD_NUMBER, f"seconds={argument.value:g} is longer than a day (the "
                       f"limit is {MAX_SECONDS:g} s)", argument.span,
                       hint="a presentation is baked for at most --max-duration seconds")
            ok = False
    return bound if ok else None


def _example(verb: str) -> str:
    return {"speak": 'yuki.speak("Hello")', "write": 'yuki.write("Hello")',
            "setStateParameter": 'yuki.setStateParameter("arousal", 0.8, 1.0)',
            "wait": "yuki.wait(1.5)", "signal": 'yuki.signal("user_waves")',
            "gesture": 'yuki.gesture("beat", 0.8)'}.get(verb, "")


def check_gesture(call: Call, entity: Entity, library: LibraryDecl | None,
                  sink: Sink) -> tuple[Gesture | None, MotionDecl | None]:
    """gesture(name, adverbs by position or keyword): the node (None on an error) and
    the motion when known."""
    positional = call.positional()
    keywords = call.keywords()
    first = positional[0] if positional else keywords.get("name")
    if first is None:
        sink.error(codes.ARITY, "gesture needs the name of a motion", call.span,
                   hint=f"for example {_example('gesture')}")
        return None, None
    if not isinstance(first.value, str):
        sink.error(codes.ARGUMENT_TYPE,
                   f"the motion name must be a string, not {_describe(first.value)}",
                   first.span)
        return None, None
    adverb_args = [a for a in positional if a is not first]
    named = {k: a for k, a in keywords.items() if a is not first}
    for argument in (*adverb_args, *named.values()):
        if not _type_ok(argument.value, "number"):
            sink.error(codes.ARGUMENT_TYPE, f"an adverb value must be a number, not "
                       f"{_describe(argument.value)}", argument.span)
            return None, None
    if not entity.animated or library is None:
        return Gesture(call.receiver, first.value), None
    motion = library.motion(first.value)
    if motion is None:
        gestures = [m.name for m in library.motions if m.kind == "gesture"]
        sink.error(codes.UNKNOWN_MOTION, f"the motion library of '{entity.name}' has no motion "
                   f"'{first.value}'", first.span, did_you_mean(first.value, gestures,
                                                                 "gestures"))
        return None, None
    if motion.kind != "gesture":
        sink.error(codes.NOT_A_GESTURE, f"'{motion.name}' is a {motion.kind} motion, not a gesture",
                   first.span, "secondary motions run by themselves; bind their adverbs "
                   "with <BindParameter type=\"secondary\">")
        return None, None
    if len(adverb_args) > len(motion.adverbs):
        extra = adverb_args[len(motion.adverbs)]
        listed = ", ".join(a.name for a in motion.adverbs) or "none"
        sink.error(codes.ARITY, f"'{motion.name}' has {len(motion.adverbs)} adverb"
                   f"{'s' * (len(motion.adverbs) != 1)} ({listed}); this value is one too "
                   "many", extra.span)
        return None, motion
    ok = True
    given = {adverb.name: argument for adverb, argument in zip(motion.adverbs, adverb_args)}
    for name, argument in named.items():
        if motion.adverb(name) is None:
            sink.error(codes.UNKNOWN_ADVERB,
                       f"'{motion.name}' has no adverb '{name}'", argument.span,
                       did_you_mean(name, [a.name for a in motion.adverbs], "adverbs"))
            ok = False
        elif name in given:
            sink.error(codes.ARITY, f"the adverb '{name}' is given twice", argument.span)
            ok = False
        else:
            given[name] = argument
    for name, argument in given.items():
        adverb = motion.adverb(name)
        value = float(argument.value)
        if adverb is not None and not adverb.min <= value <= adverb.max:
            clamped = min(max(value, adverb.min), adverb.max)
            sink.warning(codes.ADVERB_RANGE,
                         f"{name}={value:g} is outside {adverb.min:g}..{adverb.max:g}"
                         f" for '{motion.name}'; clamped to {clamped:g}", argument.span)
    if not ok:
        return None, motion
    adverbs = tuple((name, float(argument.value)) for name, argument in given.items())
    return Gesture(call.receiver, first.value, adverbs), motion


def check_call(call: Call, names: Names, libraries: dict[str, LibraryDecl | None],
               sink: Sink) -> tuple[ActionNode | None, MotionDecl | None]:
    """All checks of one call: its typed node (None when the call has an error) and the
    gesture's motion when it is known."""
    before = len(sink.diagnostics)
    node, motion = _check(call, names, libraries, sink)
    if node is not None and any(d.severity is Severity.ERROR
                                for d in sink.diagnostics[before:]):
        node = None
    return node, motion


def _check(call: Call, names: Names, libraries: dict[str, LibraryDecl | None],
           sink: Sink) -> tuple[ActionNode | None, MotionDecl | None]:
    entity = names.entities.get(call.receiver)
    if entity is None:
        sink.error(codes.UNKNOWN_ENTITY, f"unknown entity '{call.receiver}' in action call",
                   call.receiver_span, did_you_mean(call.receiver, names.entities, "entities"))
        return None, None
    if call.verb == "gesture":
        return check_gesture(call, entity, libraries.get(entity.name), sink)
    params = SIGNATURES.get(call.verb)
    if params is None:
        sink.error(codes.UNKNOWN_VERB, f"unknown verb '{call.verb}'", call.verb_span,
                   did_you_mean(call.verb, VERBS, "verbs"))
        return UnknownVerb(call.receiver, call.verb), None
    bound = bind(call, call.verb, params, sink)
    if bound is None:
        return None, None
    if call.verb == "setStateParameter":
        _check_state(call, entity, bound, sink)
    elif call.verb == "signal":
        name = str(bound["perception"].value)
        if name not in names.perceptions:
            sink.error(codes.UNKNOWN_PERCEPTION,
                       f"unknown perception '{name}'", bound["perception"].span,
                       did_you_mean(name, names.perceptions, "perceptions")
                       + "; declare it with <Perception name=\"...\"/> in <Body>")
    return _node(call, bound), None


def _number(argument: Argument | None, default: float) -> float:
    """A bound number (true/false as 1.0/0.0), or `default` when it was not given."""
    return default if argument is None else float(argument.value)


def _node(call: Call, bound: dict[str, Argument]) -> ActionNode:
    """The typed node of a call whose arguments `bind` matched and checked."""
    who = call.receiver
    if call.verb == "speak":
        seconds = bound.get("seconds")
        return Speak(who, str(bound["text"].value),
                     None if seconds is None else float(seconds.value))
    if call.verb == "write":
        return Write(who, str(bound["text"].value))
    if call.verb == "wait":
        return Wait(who, max(_number(bound["seconds"], 0.0), 0.0))
    if call.verb == "setStateParameter":
        return SetStateParameter(who, str(bound["name"].value),
                                 _number(bound["value"], 0.0),
                                 max(_number(bound.get("seconds"), 0.0), 0.0))
    assert call.verb == "signal", call.verb  # SIGNATURES has no other verb
    return Signal(who, str(bound["perception"].value))


def _check_state(call: Call, entity: Entity, bound: dict[str, Argument], sink: Sink) -> None:
    name_arg = bound["name"]
    parameter = entity.state_parameter(str(name_arg.value))
    if parameter is None:
        sink.error(codes.UNKNOWN_STATE_PARAMETER,
                   f"'{entity.name}' has no state parameter '{name_arg.value}'",
                   name_arg.span, did_you_mean(str(name_arg.value),
                                               [p.name for p in entity.state_parameters],
                                               "state parameters"))
        return
    value_arg = bound["value"]
    value = value_arg.value
    if parameter.type != "bool" and isinstance(value, bool):
        sink.error(codes.ARGUMENT_TYPE,
                   f"'{parameter.name}' is a {parameter.type} parameter; give a "
                   "number, not true/false", value_arg.span)
        return
    number = float(value)
    if not parameter.min <= number <= parameter.max:
        clamped = min(max(number, parameter.min), parameter.max)
        sink.warning(codes.STATE_VALUE_RANGE,
                     f"{number:g} is outside {parameter.min:g}..{parameter.max:g} "
                     f"for '{parameter.name}'; clamped to {clamped:g}", value_arg.span)


def word_count(text: str) -> int:
    """Words of a speak text, as the timeline counts them (white-space separated).

    >>> word_count("This box is  really big")
    5
    """
    return len(text.split())


def span_or(span: Span | None, fallback: Span) -> Span:
    return span if span is not None else fallback
