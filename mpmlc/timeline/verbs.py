"""What each verb does when its action begins and ends: one ``case`` per action node.

- `gesture` hands a request to the entity's body and ends with its essential part (or
  when interrupted); `speak` lasts its words (speech.py) or `seconds`, one voice per
  entity; `write` takes no time (a caption with start == end); `wait(seconds)`;
  `setStateParameter(name, value, seconds=0)` ramps the state and lasts `seconds` (a
  step without `seconds` of a parameter styling the playing gesture ramps over
  STEP_SMOOTHING instead, still taking no time; an explicit 0 warns, T309);
  `signal(p)` fires the perception and takes no time; an unknown verb (S211, reported by
  the front end) is skipped and takes no time.

Adding a verb: its node in `front/nodes.py` (bound in `front/checks.py`) and one case in
`start_action` (and in `finish` if its end leaves something behind).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, assert_never

from mpmlc.diagnostics import codes
from mpmlc.front.model import Argument
from mpmlc.front.nodes import (
    Gesture,
    SetStateParameter,
    Signal,
    Speak,
    UnknownVerb,
    Wait,
    Write,
)
from mpmlc.library.types import MotionData
from mpmlc.timeline.body import Body, GestureRequest
from mpmlc.timeline.runs import ActionRun
from mpmlc.timeline.types import Caption, Spoken

if TYPE_CHECKING:  # the scheduler calls these with itself; no import at run time
    from mpmlc.timeline.scheduler import Scheduler


def gesture_motion(s: Scheduler, a: ActionRun) -> tuple[Body | None, MotionData | None]:
    """The body of a gesture's entity and the gesture's motion (None when either lacks)."""
    body = s.bodies.get(a.receiver)
    node = a.node
    if body is None or not isinstance(node, Gesture):
        return None, None
    return body, body.library.motions.get(node.motion)


def literals(a: ActionRun) -> dict[str, float]:
    """The gesture's literal adverb values, by adverb name (bound by the front end)."""
    node = a.node
    return dict(node.adverbs) if isinstance(node, Gesture) else {}


def start_action(s: Scheduler, a: ActionRun, t: float) -> None:
    """Begin `a` at `t` (a speak waits for its entity's voice to be free)."""
    node = a.node
    r = a.run
    if node is None:  # the call did not parse or check (the document has errors)
        a.set_status("running")
        a.start = t
        finish(s, a, t)
        return
    who = node.receiver
    if isinstance(node, Speak) and s.voice_free.get(who, 0.0) > t:
        a.set_status("scheduled")
        a.token += 1
        s.push(s.voice_free[who], "action-start", a, a.token)
        return
    a.set_status("running")
    a.start = t
    match node:
        case UnknownVerb():
            s.trace(t, who, "skipped", r.task.name, a.label, verb=node.verb)
            finish(s, a, t, log=False)
        case Gesture():
            _gesture(s, a, node, t)
        case Speak():
            s.trace(t, who, "start", r.task.name, a.label, verb=node.verb)
            entity = s.doc.entity(who)
            rate = entity.speech_rate if entity is not None else 150.0
            said = s.speech.say(who, node.text, node.seconds, rate)
            timing = said.timing
            a.words, a.audio = timing.shifted(t), said.audio
            a.predicted_end = t + timing.duration
            s.voice_free[who] = a.predicted_end
            s.trace(t, who, "speak", r.task.name, a.label, text=node.text,
                    words=len(timing.words), duration=float(timing.duration))
            _end_after(s, a, t, timing.duration)
        case Write():
            s.trace(t, who, "start", r.task.name, a.label, verb=node.verb)
            s.captions.append(Caption(t, t, who, node.text, "write"))
            finish(s, a, t)
        case Wait():
            s.trace(t, who, "start", r.task.name, a.label, verb=node.verb)
            a.predicted_end = t + node.seconds
            _end_after(s, a, t, node.seconds)
        case SetStateParameter():
            s.trace(t, who, "start", r.task.name, a.label, verb=node.verb)
            _ramp(s, a, node, t)
        case Signal():
            s.trace(t, who, "start", r.task.name, a.label, verb=node.verb)
            s.fire(node.perception, t, f"{r.task.name}:{a.label}", who)
            finish(s, a, t)
        case _:  # mypy fails here when a node class has no case above
            assert_never(node)


# a setStateParameter without seconds that restyles a playing gesture ramps over this
# much (docs/language.md): a step would jump the pose in one frame
STEP_SMOOTHING = 0.25


def _end_after(s: Scheduler, a: ActionRun, t: float, seconds: float) -> None:
    """End `a` now when it takes no time, else at its predicted end."""
    if seconds <= 0:
        finish(s, a, t)
    else:
        assert a.predicted_end is not None
        s.push(a.predicted_end, "action-end", a, a.token)


def _gesture(s: Scheduler, a: ActionRun, node: Gesture, t: float) -> None:
    r, who = a.run, node.receiver
    body, motion = gesture_motion(s, a)
    entity = s.doc.entity(who)
    if body is None or motion is None or entity is None:
        s.trace(t, who, "start", r.task.name, a.label, verb=node.verb)
        finish(s, a, t)
        return
    spec = s.stores[who].adverb_spec(motion, literals(a))
    # the adverbs the gesture starts with (literal, bound or default), so that a
    # binding's effect can be read off the trace
    values = spec.values_at(t, s.stores[who].curves())[0]
    s.trace(t, who, "start", r.task.name, a.label, verb=node.verb,
            **{f"adverb:{adv.name}": float(v) for adv, v in zip(motion.decl.adverbs, values)})
    align = motion.decl.phase_index(a.action.align) if a.action.align else None
    req = GestureRequest(motion, spec, a, r, r.task.name, a.label, align, a.align_target)
    a.request = req
    body.request(req, t)


def _ramp(s: Scheduler, a: ActionRun, node: SetStateParameter, t: float) -> None:
    who, name = node.receiver, node.name
    store = s.stores.get(who)
    if store is None or store.entity.state_parameter(name) is None:
        finish(s, a, t)
        return
    seconds = ramp = node.seconds
    if seconds <= 0 and who in s.bodies and s.bodies[who].drives(name, t):
        given = _seconds_argument(a)
        if given is None:  # the default step would snap a playing gesture's pose
            ramp = STEP_SMOOTHING
        else:
            s.sink.warning(
                codes.INSTANT_RESTYLE, f"an instant step of '{name}' restyles a playing "
                "gesture in one frame: the pose jumps", given.span,
                hint=f"leave seconds out for a {STEP_SMOOTHING:g} s smoothing, or give the "
                "change a duration")
    v0, v1 = store.ramp(name, t, node.value, ramp)
    s.trace(t, who, "ramp", a.run.task.name, a.label, parameter=name, value_from=v0,
            value_to=v1, seconds=ramp)
    if who in s.bodies:
        s.bodies[who].state_changed(name, t)
    a.predicted_end = t + seconds  # the action takes what it asked, not the smoothing
    _end_after(s, a, t, seconds)


def _seconds_argument(a: ActionRun) -> Argument | None:
    """The `seconds` argument as written (keyword or third positional), or None."""
    call = a.action.call
    if call is None:
        return None
    positional = call.positional()
    return call.keywords().get("seconds") or (positional[2] if len(positional) > 2 else None)


def skip_cut(s: Scheduler, a: ActionRun, t: float) -> None:
    """`a` waits on a word its task never said (an interruption cut the speech): it
    is skipped when the task resumes, rather than started then, out of its context."""
    a.set_status("running")
    a.start = t
    ref = a.action.start
    assert ref is not None
    if a.action.call is not None:
        s.sink.note(codes.SYNC_POINT_CUT, f"'{a.label}' is skipped: word {ref.word} of "
                    f"'{ref.action_id}' was never said (an interruption cut the "
                    "speech)", a.action.call.span)
    s.trace(t, a.receiver, "skipped", a.run.task.name, a.label, verb=a.verb,
            reason="sync point cut")
    finish(s, a, t, log=False)


def finish(s: Scheduler, a: ActionRun, t: float, interrupted: bool = False,
           log: bool = True) -> None:
    """End `a` at `t` (once): a speech's said words go to the trace and the captions;
    then the task may go on."""
    if a.status == "ended":
        return
    a.set_status("ended")
    a.end = t
    if a.start is None:
        a.start = t
    if a.verb == "speak" and a.words is not None:
        w = a.words
        spoken = [i for i, st in enumerate(w.starts) if st < t or (st == t and w.ends[i] == t)]
        for i in spoken:
            s.trace(w.starts[i], a.receiver, "word", a.run.task.name, a.label,
                    index=i + 1, word=w.words[i])
        text = " ".join(w.words[i] for i in spoken)
        s.captions.append(Caption(a.start, t, a.receiver, text, "speak"))
        s.utterances.append(Spoken(a.receiver, a.start, t, a.audio, a.cut))
        if a.cut:
            interrupted = True
    if log:
        detail: dict[str, Any] = {"verb": a.verb}
        if interrupted:
            detail["interrupted"] = True
        s.trace(t, a.receiver, "end", a.run.task.name, a.label, **detail)
    s.kick(a.run, t)
