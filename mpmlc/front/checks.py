"""Checks of one parsed call: receiver, verb, arity, argument types, and, for gestures,
motion and adverb names against the entity's motion library (language.md, section 2).
"""

from __future__ import annotations

import difflib
from collections.abc import Iterable
from dataclasses import dataclass

from mpmlc.diagnostics import Sink, Span
from mpmlc.front.model import Argument, Call, Entity
from mpmlc.library.decl import LibraryDecl, MotionDecl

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


def did_you_mean(name: str, candidates: Iterable[str], what: str) -> str | None:
    """A hint naming the closest candidate and listing a few.

    >>> did_you_mean("yuko", ["yuki", "ken"], "entities")
    "did you mean 'yuki'? (entities: yuki, ken)"
    """
    names = list(dict.fromkeys(candidates))
    if not names:
        return f"there are no {what}"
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
        names = ", ".join(p[0] for p in params)
        sink.error("S212", f"{verb} takes at most {len(params)} argument"
                   f"{'s' * (len(params) != 1)} ({names}); this is one too many",
                   extra.span)
        ok = False
    for param, argument in zip(params, positional):
        bound[param[0]] = argument
    names = [p[0] for p in params]
    for name, argument in call.keywords().items():
        if name not in names:
            sink.error("S214", f"{verb} has no parameter '{name}'", argument.span,
                       did_you_mean(name, names, "parameters"))
            ok = False
        elif name in bound:
            sink.error("S212", f"'{name}' is given twice", argument.span)
            ok = False
        else:
            bound[name] = argument
    for name, kind, required in params:
        argument = bound.get(name)
        if argument is None:
            if required:
                sink.error("S212", f"{verb} needs {_KIND_WORDS[kind]} '{name}'",
                           call.span, hint=f"for example {_example(verb)}")
                ok = False
        elif not _type_ok(argument.value, kind):
            sink.error("S213", f"'{name}' of {verb} must be {_KIND_WORDS[kind]}, not "
                       f"{_describe(argument.value)}", argument.span)
            ok = False
        elif name == "seconds" and float(argument.value) < 0:
            sink.error("S216", f"seconds must not be negative ({argument.value:g})",
                       argument.span)
            ok = False
        elif name == "seconds" and float(argument.value) > MAX_SECONDS:
            sink.error("S216", f"seconds={argument.value:g} is longer than a day (the "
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
                  sink: Sink) -> MotionDecl | None:
    """gesture(name, adverbs by position or keyword); returns the motion when known."""
    positional = call.positional()
    keywords = call.keywords()
    first = positional[0] if positional else keywords.get("name")
    if first is None:
        sink.error("S212", "gesture needs the name of a motion", call.span,
                   hint=f"for example {_example('gesture')}")
        return None
    if not isinstance(first.value, str):
        sink.error("S213", f"the motion name must be a string, not {_describe(first.value)}",
                   first.span)
        return None
    adverb_args = [a for a in positional if a is not first]
    named = {k: a for k, a in keywords.items() if a is not first}
    for argument in (*adverb_args, *named.values()):
        if not _type_ok(argument.value, "number"):
            sink.error("S213", f"an adverb value must be a number, not "
                       f"{_describe(argument.value)}", argument.span)
            return None
    if not entity.animated or library is None:
        return None
    motion = library.motion(first.value)
    if motion is None:
        gestures = [m.name for m in library.motions if m.kind == "gesture"]
        sink.error("S220", f"the motion library of '{entity.name}' has no motion "
                   f"'{first.value}'", first.span, did_you_mean(first.value, gestures,
                                                                 "gestures"))
        return None
    if motion.kind != "gesture":
        sink.error("S225", f"'{motion.name}' is a {motion.kind} motion, not a gesture",
                   first.span, "secondary motions run by themselves; bind their adverbs "
                   "with <BindParameter type=\"secondary\">")
        return None
    if len(adverb_args) > len(motion.adverbs):
        extra = adverb_args[len(motion.adverbs)]
        listed = ", ".join(a.name for a in motion.adverbs) or "none"
        sink.error("S212", f"'{motion.name}' has {len(motion.adverbs)} adverb"
                   f"{'s' * (len(motion.adverbs) != 1)} ({listed}); this value is one too "
                   "many", extra.span)
        return motion
    given = {adverb.name: argument for adverb, argument in zip(motion.adverbs, adverb_args)}
    for name, argument in named.items():
        if motion.adverb(name) is None:
            sink.error("S221", f"'{motion.name}' has no adverb '{name}'", argument.span,
                       did_you_mean(name, [a.name for a in motion.adverbs], "adverbs"))
        elif name in given:
            sink.error("S212", f"the adverb '{name}' is given twice", argument.span)
        else:
            given[name] = argument
    for name, argument in given.items():
        adverb = motion.adverb(name)
        value = float(argument.value)
        if adverb is not None and not adverb.min <= value <= adverb.max:
            clamped = min(max(value, adverb.min), adverb.max)
            sink.warning("S222", f"{name}={value:g} is outside {adverb.min:g}..{adverb.max:g}"
                         f" for '{motion.name}'; clamped to {clamped:g}", argument.span)
    return motion


def check_call(call: Call, names: Names, libraries: dict[str, LibraryDecl | None],
               sink: Sink) -> MotionDecl | None:
    """All checks of one call; returns the gesture's motion when it is known."""
    entity = names.entities.get(call.receiver)
    if entity is None:
        sink.error("S201", f"unknown entity '{call.receiver}' in action call",
                   call.receiver_span, did_you_mean(call.receiver, names.entities, "entities"))
        return None
    if call.verb == "gesture":
        return check_gesture(call, entity, libraries.get(entity.name), sink)
    params = SIGNATURES.get(call.verb)
    if params is None:
        sink.error("S211", f"unknown verb '{call.verb}'", call.verb_span,
                   did_you_mean(call.verb, VERBS, "verbs"))
        return None
    bound = bind(call, call.verb, params, sink)
    if bound is None:
        return None
    if call.verb == "setStateParameter":
        _check_state(call, entity, bound, sink)
    elif call.verb == "signal":
        name = str(bound["perception"].value)
        if name not in names.perceptions:
            sink.error("S203", f"unknown perception '{name}'", bound["perception"].span,
                       did_you_mean(name, names.perceptions, "perceptions")
                       + "; declare it with <Perception name=\"...\"/> in <Body>")
    return None


def _check_state(call: Call, entity: Entity, bound: dict[str, Argument], sink: Sink) -> None:
    name_arg = bound["name"]
    parameter = entity.state_parameter(str(name_arg.value))
    if parameter is None:
        sink.error("S223", f"'{entity.name}' has no state parameter '{name_arg.value}'",
                   name_arg.span, did_you_mean(str(name_arg.value),
                                               [p.name for p in entity.state_parameters],
                                               "state parameters"))
        return
    value_arg = bound["value"]
    value = value_arg.value
    if parameter.type != "bool" and isinstance(value, bool):
        sink.error("S213", f"'{parameter.name}' is a {parameter.type} parameter; give a "
                   "number, not true/false", value_arg.span)
        return
    number = float(value)
    if not parameter.min <= number <= parameter.max:
        clamped = min(max(number, parameter.min), parameter.max)
        sink.warning("S224", f"{number:g} is outside {parameter.min:g}..{parameter.max:g} "
                     f"for '{parameter.name}'; clamped to {clamped:g}", value_arg.span)


def word_count(text: str) -> int:
    """Words of a speak text, as the timeline counts them (white-space separated).

    >>> word_count("This box is  really big")
    5
    """
    return len(text.split())


def span_or(span: Span | None, fallback: Span) -> Span:
    return span if span is not None else fallback
