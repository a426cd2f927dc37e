"""The reactive schedule: tasks, priorities, perceptions, sync references, actions.

A deterministic discrete-event simulation: a heap of (time, sequence number) events
plus each body's next mark (phase crossings, transition ends). No wall clock, no
randomness, no iteration over unordered sets. Rules, and mpmlc's choices where the
language spec is silent:

- Tasks start from `startImmediately` (at 0, in the order listed), from a perception
  (fired by `signal(...)` or from outside, `options.events`), every task whose `startOn`
  names it, in document order. A perception that would start a task already active
  (running, waiting or suspended) does not start it again (trace `ignored`).
- A task's entities are the receivers of its actions. Whenever tasks start or end, the
  running set is re-decided: candidates (waiting and suspended tasks) in order of
  priority (higher first), then of activation; a candidate runs when every running task
  that shares an entity with it has a strictly lower priority, and those are suspended.
  A running task is never suspended by one of equal priority; a suspended task resumes
  as soon as nothing of equal or higher priority that shares an entity runs.
- Suspension: the task's gestures in their essential part go to rest (body.py), its
  speech stops at the end of the word being said (at once in a pause), a `wait` is
  dropped, a state ramp goes on (state is not the body). Actions scheduled but not yet
  begun go back to pending. On resumption the task goes on with its next action; an
  action synced to a word the cut speech never said is skipped (note T308, trace
  `skipped`), and one whose other sync point was cut away begins at the resumption.
- An action without `start` begins when every earlier action of its task has ended.
  `start="ID:point+offset"`: `start`, `wN` and the end of a `wait`, `speak` or
  `setStateParameter` are known when that action begins; a gesture's end (its essential
  part) only when it happens. A reference to a word past the last word means the end of
  the speech. A point in the past begins the action at once.
- `align="PHASE"`: the gesture begins earlier by its lead: the blended duration of its
  phases before PHASE from rest, or its transition and phases 1 .. PHASE-1 when it
  enters by one (a running gesture is simply interrupted). The simulation is
  deterministic, so the sync point is known ahead: `plan` simulates in passes; each pass
  begins every aligned gesture at the time the previous one found (sync point less lead,
  a secant step across passes, never before 0 nor before its task runs), even before
  the referenced action starts, and an aligned gesture about to enter by a transition
  solves its exact begin on the body's plan (`_realign`). Passes stop at a fixed point
  (1e-9 s) or after MAX_PASSES (the best pass is kept). An aligned phase that begins more
  than 1e-6 s off the sync point (as resolved in that pass) is T303 with the miss in
  seconds: before the presentation or the task starts, or while a vital phase holds
  the body.
- Each entity has one voice: a `speak` while the entity still speaks (the suspended
  task's last word) begins when the voice is free.
- Verbs: `gesture` ends with its essential part (or when interrupted); `speak` lasts
  its words (speech.py) or `seconds`; `write` takes no time (a caption with
  start == end); `wait(seconds)`; `setStateParameter(name, value, seconds=0)` lasts
  `seconds` (the ramp runs while the task goes on only when later actions use `start`);
  `signal(p)` takes no time and starts its tasks after the current event; an unknown
  verb is T307 and takes no time.
- Guards: an event past `max_duration` is T300; more than 1000 firings of one
  perception is T301; start references that can never be met (a cycle) are T302,
  checked before simulating; the whole loop is bounded by an event budget.
- Ties at one time: body marks first (entities in document order), then queued events
  in the order they were queued.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mpmlc.diagnostics import Sink
from mpmlc.front.model import Action, Document, Task
from mpmlc.library.types import Library
from mpmlc.motion.shepard import shepard_weights
from mpmlc.timeline.body import Body, GestureRequest, Listener
from mpmlc.timeline.speech import SpeechTiming, word_timings
from mpmlc.timeline.state import StateStore, adverb_spec
from mpmlc.timeline.types import Caption, TraceEvent

STORM_LIMIT = 1000
EVENT_BUDGET = 2_000_000
# Work is bounded per simulated second too, so a hostile document fails in seconds of
# wall time whatever --max-duration allows: a presentation does about 6 events and far
# less than one perception firing per simulated second (samples, tests/bench).
EVENTS_PER_SECOND, EVENT_ALLOWANCE = 200, 50_000
FIRINGS_PER_SECOND = 2  # all perceptions together, after STORM_LIMIT firings
REALIGN_STEPS = 60  # bounded root finding for an aligned begin time
KNOWN_VERBS = ("gesture", "speak", "write", "setStateParameter", "wait", "signal")


@dataclass(eq=False)
class ActionRun:
    index: int
    action: Action
    run: "TaskRun"
    status: str = "pending"  # pending | scheduled | running | ended
    start: float | None = None
    end: float | None = None
    predicted_end: float | None = None
    words: SpeechTiming | None = None
    token: int = 0
    cut: bool = False  # abandoned or truncated by a suspension
    request: GestureRequest | None = None
    align_target: float | None = None  # the sync point an aligned gesture is timed to
    realigned: bool = False
    sync_time: float | None = None  # the sync point as resolved in this pass
    phase_time: float | None = None  # when the aligned phase began
    miss: float | None = None  # phase_time - sync point (T303 beyond 1e-6 s)
    hinted: bool = False  # begun at a time planned by an earlier pass

    def __setattr__(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)
        if name == "status" or name == "cut":  # what kick's "still waits" test reads
            run = self.__dict__.get("run")
            if run is not None:
                run.touched(self)

    @property
    def key(self) -> tuple[str, int, int]:
        """The same action in every pass: (task, its activation count, index)."""
        return (self.run.task.name, self.run.ordinal, self.index)

    @property
    def label(self) -> str:
        return self.action.id or " ".join(self.action.text.split())

    @property
    def verb(self) -> str:
        return self.action.call.verb if self.action.call else ""

    @property
    def receiver(self) -> str:
        return self.action.call.receiver if self.action.call else ""


@dataclass(eq=False)
class TaskRun:
    task: Task
    seq: int
    entities: frozenset[str]
    state: str = "waiting"  # waiting | running | suspended | done
    actions: list[ActionRun] = field(default_factory=list)
    started: bool = False
    resumed: bool = False
    kicking: bool = False
    kick_again: bool = False
    ordinal: int = 0  # the how-manyth activation of this task
    by_id: dict[str, ActionRun] = field(default_factory=dict)  # first action of each id
    open_from: int = 0  # no action before this index is still to end ("ended" is final)
    _quiet: int = 0  # see quiet_from
    # kick's candidates (see Scheduler._kick_candidates): the actions that may begin; one
    # that still waits for its start reference leaves them until that action changes
    watch: bool = False
    dependents: dict[int, list[int]] = field(default_factory=dict)  # target -> waiters
    candidates: set[int] = field(default_factory=set)  # for the next pass
    pass_heap: list[int] = field(default_factory=list)  # still to visit in this pass
    pass_at: int = -1  # the index being visited in this pass (-1: none)

    def __setattr__(self, name: str, value: Any) -> None:
        object.__setattr__(self, name, value)
        if name == "resumed" and self.__dict__.get("watch"):
            for i in range(len(self.actions)):  # a waiting test reads it: look at all
                self.wake(i)

    def wake(self, i: int) -> None:
        """Action `i` may have become able to begin: visit it in this pass if kick has not
        passed it yet, else in the next one."""
        if not self.watch or i >= len(self.actions):
            return
        if self.pass_at >= 0 and i > self.pass_at:
            heapq.heappush(self.pass_heap, i)
        else:
            self.candidates.add(i)

    def touched(self, a: "ActionRun") -> None:
        """`a`'s status or cut changed: it, and the actions whose start references it,
        are candidates again; an end may let the next action without a start begin."""
        if not self.watch:
            return
        self.wake(a.index)
        for d in self.dependents.get(a.index, ()):
            self.wake(d)
        if a.status == "ended":
            self.wake(self.first_open())

    def quiet_from(self) -> int:
        """The first action that kick still has to look at: every one before it has ended
        and needs no sync note (both final: an ended action never changes status, and a
        sync time once noted stays)."""
        actions = self.actions
        i = self._quiet
        while i < len(actions) and actions[i].status == "ended" and \
                not (actions[i].hinted and actions[i].sync_time is None):
            i += 1
        self._quiet = i
        return i

    def first_open(self) -> int:
        """The index of the first action that has not ended (len(actions) if none)."""
        while self.open_from < len(self.actions) and \
                self.actions[self.open_from].status == "ended":
            self.open_from += 1
        return self.open_from

    @property
    def priority(self) -> int:
        return self.task.priority

    @property
    def entity_label(self) -> str:
        return ",".join(sorted(self.entities))


# The time of a sync point that never comes (a word of a speech cut by an interruption).
NEVER = math.inf


def _arg(action: Action, name: str, position: int) -> Any:
    call = action.call
    assert call is not None
    kw = call.keywords()
    if name in kw:
        return kw[name].value
    pos = call.positional()
    return pos[position].value if position < len(pos) else None


def _number(value: Any, default: float) -> float:
    if isinstance(value, bool):
        return 1.0 if value else 0.0
    if isinstance(value, (int, float)) and math.isfinite(value):
        return float(value)
    return default


class Scheduler:
    def __init__(self, document: Document, libraries: dict[Any, Library], max_duration: float,
                 sink: Sink, hints: dict[tuple[str, int, int], tuple[float, float]] | None = None
                 ) -> None:
        self.doc = document
        # aligned gestures' (sync point, begin time) from an earlier pass (`plan`)
        self.hints = hints or {}
        self.activations: dict[str, int] = {}
        self.runs: list[TaskRun] = []
        self.align_checks: list[tuple[int, int, ActionRun, float]] = []
        self.sink = sink
        self.max_duration = max_duration
        self.now = 0.0
        self.failed = False
        self.events: list[TraceEvent] = []
        self.captions: list[Caption] = []
        self.queue: list[tuple[float, int, str, Any, int]] = []
        self.seq = 0
        self.run_seq = 0
        self.active: list[TaskRun] = []
        self.dirty = False
        self.fired: dict[str, int] = {}
        self.firings = 0  # of all perceptions together
        self.voice_free: dict[str, float] = {}
        self.stores = {e.name: StateStore(e) for e in document.entities}
        self.bodies: dict[str, Body] = {}
        listener = Listener(self._gesture_ended, self._phase_started, self.events.append)
        for e in document.entities:
            if e.animated and e.library_path is not None and e.library_path in libraries:
                self.bodies[e.name] = Body(e.name, libraries[e.library_path], self.stores[e.name],
                                           listener, max_duration + 1.0)
        self.tasks_by_perception: dict[str, list[Task]] = {}
        for task in document.tasks:
            for p in task.start_on:
                self.tasks_by_perception.setdefault(p, []).append(task)

    # -- queue ----------------------------------------------------------------------------
    def push(self, t: float, kind: str, payload: Any, token: int = 0) -> None:
        self.seq += 1
        heapq.heappush(self.queue, (t, self.seq, kind, payload, token))

    def trace(self, t: float, entity: str, event: str, task: str | None = None,
              action: str | None = None, **detail: Any) -> None:
        self.events.append(TraceEvent(t, entity, event, task, action, detail))

    # -- main loop ------------------------------------------------------------------------
    def run(self, events: tuple[tuple[str, float], ...]) -> float:
        for name in self.doc.start_immediately:
            task = self.doc.task(name)
            if task is not None:
                self.push(0.0, "activate", (task, "startImmediately"))
        for name, when in events:
            self.push(float(when), "fire", (name, "outside"))
        last = 0.0
        budget = EVENT_BUDGET
        bodies = list(self.bodies.values())
        while not self.failed:
            budget -= 1
            if budget < 0:
                self.sink.error("T300", f"the timeline needs more than {EVENT_BUDGET} events; "
                                "it does not come to an end")
                self.failed = True
                break
            tq = self.queue[0][0] if self.queue else math.inf
            tb, body = math.inf, None
            for b in bodies:
                bt = b.next_time()
                if bt < tb:
                    tb, body = bt, b
            t = min(tq, tb)
            if t == math.inf:
                break
            if t > self.max_duration:
                self.sink.error("T300", f"the timeline runs past --max-duration "
                                f"({self.max_duration:g} s): something still happens at "
                                f"{t:.3f} s", hint="raise --max-duration, or check for "
                                "perceptions that keep restarting tasks")
                self.failed = True
                break
            if EVENT_BUDGET - budget > EVENT_ALLOWANCE + EVENTS_PER_SECOND * t:
                self.sink.error("T300", f"the timeline does more than {EVENTS_PER_SECOND} "
                                f"events per simulated second ({EVENT_BUDGET - budget} by "
                                f"{t:.3f} s); it does not come to an end",
                                hint="check for perceptions that keep restarting tasks")
                self.failed = True
                break
            self.now = t
            last = max(last, t)
            if body is not None and tb <= tq:
                body.process()
            else:
                _, _, kind, payload, token = heapq.heappop(self.queue)
                self.handle(t, kind, payload, token)
            guard = 0
            while self.dirty and not self.failed and guard < 10_000:
                guard += 1
                self.dirty = False
                self.rebalance(t)
        if not self.failed:
            stuck = [r for r in self.active if r.state != "done"]
            for r in stuck:
                pending = [a.label for a in r.actions if a.status != "ended"]
                self.sink.error("T302", f"task '{r.task.name}' can never go on: actions "
                                f"{', '.join(pending)} wait on start references that are "
                                "never met", r.task.span)
                self.failed = True
        for c in self.captions:
            last = max(last, c.end)
        self._check_alignments()
        return last

    def handle(self, t: float, kind: str, payload: Any, token: int) -> None:
        if kind == "activate":
            task, reason = payload
            self.activate(task, t, reason)
        elif kind == "fire":
            name, source = payload
            self.fire(name, t, source)
        elif kind == "action-start":
            a: ActionRun = payload
            if a.token == token and a.status == "scheduled":
                later = self._realign(a, t)
                if later is not None:
                    a.token += 1
                    self.push(later, "action-start", a, a.token)
                    return
                a.status = "pending"
                self.start_action(a, t)
                self.kick(a.run, t)
        elif kind == "action-end":
            a = payload
            if a.token == token and a.status == "running":
                self.end_action(a, t)

    # -- perceptions and tasks ------------------------------------------------------------
    def fire(self, name: str, t: float, source: str, entity: str = "") -> None:
        count = self.fired.get(name, 0) + 1
        self.fired[name] = count
        self.firings += 1
        if self.firings > STORM_LIMIT + FIRINGS_PER_SECOND * t:
            self.sink.error("T301", f"perceptions fired {self.firings} times by {t:.3f} s, "
                            f"more than {STORM_LIMIT} and {FIRINGS_PER_SECOND} a simulated "
                            "second: a perception storm",
                            hint="tasks that signal each other without end")
            self.failed = True
            return
        if count > STORM_LIMIT:
            self.sink.error("T301", f"perception '{name}' fired more than {STORM_LIMIT} "
                            f"times (at {t:.3f} s): a perception storm",
                            hint="tasks that signal each other without end")
            self.failed = True
            return
        self.trace(t, entity, "perception", None, None, perception=name, source=source,
                   count=count)
        for task in self.tasks_by_perception.get(name, []):
            self.push(t, "activate", (task, name))

    def activate(self, task: Task, t: float, reason: str) -> None:
        for r in self.active:
            if r.task is task and r.state != "done":
                self.trace(t, r.entity_label, "ignored", task.name, None, reason=reason,
                           state=r.state)
                return
        entities = frozenset(a.call.receiver for a in task.actions if a.call is not None)
        self.run_seq += 1
        run = TaskRun(task, self.run_seq, entities)
        run.ordinal = self.activations[task.name] = self.activations.get(task.name, 0) + 1
        self.runs.append(run)
        run.actions = [ActionRun(i, a, run) for i, a in enumerate(task.actions)]
        for ar in run.actions:
            if ar.action.id is not None:
                run.by_id.setdefault(ar.action.id, ar)
        for ar in run.actions:
            ref = ar.action.start
            target = run.by_id.get(ref.action_id) if ref is not None else None
            if target is not None:
                run.dependents.setdefault(target.index, []).append(ar.index)
        run.candidates = set(range(len(run.actions)))
        run.watch = True
        self.active.append(run)
        self.trace(t, run.entity_label, "activated", task.name, None, reason=reason,
                   priority=task.priority)
        self.dirty = True

    def rebalance(self, t: float) -> None:
        running = [r for r in self.active if r.state == "running"]
        candidates = sorted((r for r in self.active if r.state in ("waiting", "suspended")),
                            key=lambda r: (-r.priority, r.seq))
        for c in candidates:
            conflicts = [r for r in running if r.entities & c.entities]
            if all(r.priority < c.priority for r in conflicts):
                for r in conflicts:
                    self.suspend(r, t, c)
                    running.remove(r)
                running.append(c)
                self.resume_or_start(c, t)
            elif c.state == "waiting" and not c.started and not getattr(c, "said_waiting", False):
                blocker = next(r for r in conflicts if r.priority >= c.priority)
                c.said_waiting = True  # type: ignore[attr-defined]
                self.trace(t, c.entity_label, "waiting", c.task.name, None,
                           behind=blocker.task.name)

    def resume_or_start(self, r: TaskRun, t: float) -> None:
        if r.state == "suspended":
            r.state = "running"
            r.resumed = True
            self.trace(t, r.entity_label, "resumed", r.task.name, None)
        else:
            r.state = "running"
            r.started = True
            self.trace(t, r.entity_label, "start", r.task.name, None, priority=r.priority)
        self.kick(r, t)

    def suspend(self, r: TaskRun, t: float, by: TaskRun) -> None:
        r.state = "suspended"
        self.trace(t, r.entity_label, "suspended", r.task.name, None, by=by.task.name)
        for name in sorted(r.entities):
            if name in self.bodies:
                self.bodies[name].interrupt_task(r, t)
        for a in r.actions:
            if a.status == "scheduled":
                a.status = "pending"
                a.token += 1
                a.cut = True
            elif a.status == "running" and a.verb == "speak" and a.words is not None:
                cut = self._word_boundary(a.words, t, a.predicted_end or t)
                a.cut = True
                a.token += 1
                a.predicted_end = cut
                self.voice_free[a.receiver] = cut
                if cut <= t:
                    self.end_action(a, t)
                else:
                    self.push(cut, "action-end", a, a.token)
            elif a.status == "running" and a.verb == "wait":
                a.cut = True
                a.token += 1
                self.end_action(a, t)

    @staticmethod
    def _word_boundary(words: SpeechTiming, t: float, end: float) -> float:
        for s, e in zip(words.starts, words.ends):
            if s <= t < e:
                return e
        return t if t < end else end

    def finish_if_done(self, r: TaskRun, t: float) -> None:
        if r.state != "done" and r.first_open() == len(r.actions):
            r.state = "done"
            self.active.remove(r)
            self.trace(t, r.entity_label, "end", r.task.name, None)
            self.dirty = True

    # -- actions ----------------------------------------------------------------------------
    def kick(self, r: TaskRun, t: float) -> None:
        """Begin every action of `r` whose time has come."""
        if r.kicking:
            r.kick_again = True
            return
        r.kicking = True
        try:
            if not self.hints:
                self._kick_candidates(r, t)
            else:
                self._kick_all(r, t)
        finally:
            r.kicking = False
        self.finish_if_done(r, t)

    def _kick_all(self, r: TaskRun, t: float) -> None:
        """kick's passes with hints: every action of the task, in order, in each pass."""
        for _ in range(len(r.actions) * 4 + 4):
            r.kick_again = False
            if r.state != "running":
                break
            progress = False
            actions = r.actions
            for i in range(r.quiet_from(), len(actions)):
                a = actions[i]
                if a.status == "pending" and not self._waits(a) and self._try_start(a, t):
                    progress = True
                elif a.hinted and a.sync_time is None:
                    self._note_sync(a)
            if not progress and not r.kick_again:
                break

    def _kick_candidates(self, r: TaskRun, t: float) -> None:
        """kick's passes without hints, visiting only the candidates, in index order.

        The same as looking at every pending action of the task in each pass (what kick
        does with hints): an action that still waits (`_waits`) would do nothing there,
        and it becomes a candidate again as soon as what it waits on changes (its start
        reference's status or cut, its own cut, the task's resumption, or, for an action
        without start, the end of the actions before it). An action woken ahead of the
        one being visited is visited in this pass, as the full scan would."""
        actions = r.actions
        for _ in range(len(actions) * 4 + 4):
            r.kick_again = False
            if r.state != "running":
                break
            progress = False
            r.pass_heap = sorted(r.candidates)
            r.candidates = set()
            last = -1
            while r.pass_heap:
                i = heapq.heappop(r.pass_heap)
                if i <= last:
                    continue  # woken twice
                last = r.pass_at = i
                a = actions[i]
                if a.status != "pending" or self._waits(a):
                    continue  # woken again when that changes
                if self._try_start(a, t):
                    progress = True
                else:
                    r.candidates.add(i)  # not yet, for another reason: look again
            r.pass_at = -1
            if not progress and not r.kick_again:
                break

    def _waits(self, a: ActionRun) -> bool:
        """True when `_try_start(a)` would certainly return False, doing nothing: `a`'s
        start references an action that has not begun. A cheap test, because kick asks it
        of every pending action of the task each time (a long task has hundreds)."""
        ref = a.action.start
        if ref is None:
            return a.run.first_open() < a.index  # an earlier action has not ended
        if self.hints and a.action.align and not a.hinted and not a.cut:
            return False
        target = a.run.by_id.get(ref.action_id)
        return (target is not None and target is not a
                and (target.status == "pending" or target.status == "scheduled")
                and not target.cut and not (a.cut and a.run.resumed))

    def _ref_time(self, a: ActionRun) -> tuple[bool, float | None]:
        """(ready, time): when `a` may begin, if it can be known now."""
        ref = a.action.start
        assert ref is not None
        target = a.run.by_id.get(ref.action_id)  # a dict, not a scan: kick is hot
        if target is None or target is a:
            return True, None
        if target.status in ("pending", "scheduled"):
            if target.cut or (a.cut and a.run.resumed):
                return True, None
            return False, None
        assert target.start is not None
        if ref.point == "start":
            return True, target.start + ref.offset
        if ref.point == "word":
            if target.words is None:
                point = target.predicted_end if target.status == "running" else target.end
                if point is None:
                    return False, None
                return True, point + ref.offset
            index = ref.word or 1
            w = target.words.word_start(index) if index <= len(target.words.words) else None
            if w is None:
                w = target.predicted_end or target.end or target.start
            if target.cut and target.predicted_end is not None and w >= target.predicted_end:
                # the word was never said: the speech was cut by an interruption
                return (True, NEVER) if a.run.resumed else (False, None)
            return True, w + ref.offset
        # end
        if target.status == "ended":
            assert target.end is not None
            return True, target.end + ref.offset
        if target.verb in ("wait", "speak", "setStateParameter") and not target.cut \
                and target.predicted_end is not None:
            return True, target.predicted_end + ref.offset
        return False, None

    def _try_start(self, a: ActionRun, t: float) -> bool:
        if a.action.start is None:
            if a.run.first_open() >= a.index:  # every earlier action has ended
                self.start_action(a, t)
                return True
            return False
        hint = self._hint(a)
        if hint is not None:
            # an earlier pass found when the sync point comes: begin in time for it, even
            # before the referenced action starts (never before the task runs)
            a.hinted = True
            a.align_target, begin = hint
            self._note_sync(a)
            self._begin_at(a, begin, t)
            return True
        ready, when = self._ref_time(a)
        if not ready:
            return False
        if when == NEVER:
            self._skip_cut(a, t)
            return True
        align_target = None
        if when is None:
            when = t
        elif a.action.align and a.verb == "gesture":
            align_target = a.sync_time = when
            when = when - self._lead_time(a, when)
        a.align_target = align_target
        self._begin_at(a, when, t)
        return True

    def _begin_at(self, a: ActionRun, when: float, t: float) -> None:
        """Start `a` now if `when` has come (at `t`), else schedule it for `when`."""
        if when <= t:
            self.start_action(a, t)
        else:
            a.status = "scheduled"
            a.token += 1
            self.push(when, "action-start", a, a.token)

    def _skip_cut(self, a: ActionRun, t: float) -> None:
        """`a` waits on a word its task never said (an interruption cut the speech): it
        is skipped when the task resumes, rather than started then, out of its context."""
        a.status, a.start = "running", t
        ref = a.action.start
        assert ref is not None
        if a.action.call is not None:
            self.sink.note("T308", f"'{a.label}' is skipped: word {ref.word} of "
                           f"'{ref.action_id}' was never said (an interruption cut the "
                           "speech)", a.action.call.span)
        self.trace(t, a.receiver, "skipped", a.run.task.name, a.label, verb=a.verb,
                   reason="sync point cut")
        self.end_action(a, t, log=False)

    def _hint(self, a: ActionRun) -> tuple[float, float] | None:
        """(sync point, begin time) planned for an aligned gesture by an earlier pass."""
        if not self.hints or a.hinted or a.cut or not a.action.align or a.verb != "gesture":
            return None
        return self.hints.get(a.key)

    def _note_sync(self, a: ActionRun) -> None:
        """Record the sync point of a hinted action once it can be known in this pass."""
        ready, when = self._ref_time(a)
        if ready and when is not None:
            a.sync_time = when

    def _realign(self, a: ActionRun, t: float) -> float | None:
        """An aligned gesture about to begin while the body is busy enters by a
        transition, not by phase 0: find the later begin time `b` with
        `b + transition(b) + phases 1..k-1 == sync point` (secant steps on the body's
        current plan), once per action. None: begin now."""
        target = a.align_target
        if target is None or a.realigned or a.verb != "gesture":
            return None
        a.realigned = True
        body, motion = self._motion(a)
        k = motion.decl.phase_index(a.action.align) if motion is not None else None
        if body is None or motion is None or not k:
            return None
        spec = adverb_spec(self.doc.entity(a.receiver), motion, self._literals(a, motion))
        probe = GestureRequest(motion, spec, None, None, "", "")

        def miss(b: float) -> float | None:
            d = body.entry_duration(probe, b)
            if d is None:
                return None
            w = shepard_weights(motion.positions, spec.values(np.array([b]), body.state.curves()),
                                motion.lo, motion.hi)
            prof = (w @ motion.boundaries)[0]
            return b + d + float(prof[k] - prof[1]) - target

        f0 = miss(t)
        if f0 is None or f0 >= 0.0:
            return None
        # the miss grows with b but has kinks (the longest DOF of the transition changes):
        # secant steps (slope at least 1/4) until the root is bracketed, then Illinois
        lo, flo = t, f0
        hi, fhi = math.inf, math.inf
        b, side = t - f0, 0
        for _ in range(REALIGN_STEPS):
            f = miss(b)
            if f is None:
                return None
            if f < 0.0:
                if hi == math.inf:
                    slope = max((f - flo) / (b - lo), 0.25) if b != lo else 1.0
                    lo, flo = b, f
                    b = b - f / slope
                    continue
                lo, flo = b, f
                if side < 0:
                    fhi /= 2.0
                side = -1
            else:
                hi, fhi = b, f
                if side > 0:
                    flo /= 2.0
                side = 1
            if abs(f) < 1e-12 or hi - lo < 1e-12:
                break
            b = (flo * hi - fhi * lo) / (flo - fhi)
        return b if b > t else None

    def _motion(self, a: ActionRun) -> Any:
        body = self.bodies.get(a.receiver)
        name = _arg(a.action, "name", 0)
        if body is None or not isinstance(name, str):
            return None, None
        return body, body.library.motions.get(name)

    def _literals(self, a: ActionRun, motion: Any) -> dict[str, float]:
        call = a.action.call
        assert call is not None
        names = [ad.name for ad in motion.decl.adverbs]
        out: dict[str, float] = {}
        for i, arg in enumerate(call.positional()[1:]):
            if i < len(names):
                out[names[i]] = _number(arg.value, float(motion.default[i]))
        for key, arg in call.keywords().items():
            if key in names:
                out[key] = _number(arg.value, float(motion.default[names.index(key)]))
        return out

    def _lead_time(self, a: ActionRun, at: float) -> float:
        body, motion = self._motion(a)
        if motion is None or a.action.align is None:
            return 0.0
        k = motion.decl.phase_index(a.action.align)
        if k is None:
            return 0.0
        spec = adverb_spec(self.doc.entity(a.receiver), motion, self._literals(a, motion))
        w = shepard_weights(motion.positions, spec.values(np.array([at]), body.state.curves()),
                            motion.lo, motion.hi)
        prof = (w @ motion.boundaries)[0]
        lead = float(prof[k] - prof[0])
        if k == 0:
            return lead
        # the body may still be busy then: the gesture would enter by a transition
        probe = GestureRequest(motion, spec, None, None, "", "")
        begin = at - lead
        for _ in range(3):
            if begin < self.now:
                break
            duration = body.entry_duration(probe, begin)
            if duration is None:
                break
            new = at - duration - float(prof[k] - prof[1])
            if abs(new - begin) < 1e-9:
                break
            begin = new
        return at - begin

    def start_action(self, a: ActionRun, t: float) -> None:
        call = a.action.call
        r = a.run
        if call is None:
            a.status, a.start = "running", t
            self.end_action(a, t)
            return
        verb, who = call.verb, call.receiver
        if verb == "speak" and self.voice_free.get(who, 0.0) > t:
            a.status = "scheduled"
            a.token += 1
            self.push(self.voice_free[who], "action-start", a, a.token)
            return
        a.status, a.start = "running", t
        if verb not in KNOWN_VERBS:
            self.sink.warning("T307", f"'{verb}' is not a verb mpmlc knows; the action is "
                              "skipped", call.verb_span)
            self.trace(t, who, "skipped", r.task.name, a.label, verb=verb)
            self.end_action(a, t, log=False)
            return
        if verb != "gesture":
            self.trace(t, who, "start", r.task.name, a.label, verb=verb)
        if verb == "gesture":
            body, motion = self._motion(a)
            entity = self.doc.entity(who)
            if body is None or motion is None or entity is None:
                self.trace(t, who, "start", r.task.name, a.label, verb=verb)
                self.end_action(a, t)
                return
            spec = adverb_spec(entity, motion, self._literals(a, motion))
            # the adverbs the gesture starts with (literal, bound or default), so that a
            # binding's effect can be read off the trace
            values = spec.values(np.array([t]), self.stores[who].curves())[0]
            self.trace(t, who, "start", r.task.name, a.label, verb=verb,
                       **{f"adverb:{adv.name}": float(v)
                          for adv, v in zip(motion.decl.adverbs, values)})
            align = motion.decl.phase_index(a.action.align) if a.action.align else None
            req = GestureRequest(motion, spec, a, r, r.task.name, a.label, align,
                                 a.align_target)
            a.request = req
            body.request(req, t)
        elif verb == "speak":
            entity = self.doc.entity(who)
            rate = entity.speech_rate if entity is not None else 150.0
            text = _arg(a.action, "text", 0)
            text = text if isinstance(text, str) else ""
            seconds = _arg(a.action, "seconds", 1)
            sec = _number(seconds, -1.0) if seconds is not None else None
            timing = word_timings(text, rate, sec if sec is not None and sec >= 0 else None)
            a.words = timing.shifted(t)
            a.predicted_end = t + timing.duration
            self.voice_free[who] = a.predicted_end
            self.trace(t, who, "speak", r.task.name, a.label, text=text,
                       words=len(timing.words), duration=float(timing.duration))
            if timing.duration <= 0:
                self.end_action(a, t)
            else:
                self.push(a.predicted_end, "action-end", a, a.token)
        elif verb == "write":
            text = _arg(a.action, "text", 0)
            self.captions.append(Caption(t, t, who, text if isinstance(text, str) else "",
                                         "write"))
            self.end_action(a, t)
        elif verb == "wait":
            seconds = max(_number(_arg(a.action, "seconds", 0), 0.0), 0.0)
            a.predicted_end = t + seconds
            if seconds <= 0:
                self.end_action(a, t)
            else:
                self.push(a.predicted_end, "action-end", a, a.token)
        elif verb == "setStateParameter":
            self._ramp(a, t)
        elif verb == "signal":
            name = _arg(a.action, "perception", 0)
            if isinstance(name, str):
                self.fire(name, t, f"{r.task.name}:{a.label}", who)
            self.end_action(a, t)

    def _ramp(self, a: ActionRun, t: float) -> None:
        who = a.receiver
        name = _arg(a.action, "name", 0)
        store = self.stores.get(who)
        if store is None or not isinstance(name, str) or store.entity.state_parameter(name) is None:
            self.end_action(a, t)
            return
        value = _number(_arg(a.action, "value", 1), store.value(name, t))
        seconds = max(_number(_arg(a.action, "seconds", 2), 0.0), 0.0)
        v0, v1 = store.ramp(name, t, value, seconds)
        self.trace(t, who, "ramp", a.run.task.name, a.label, parameter=name, value_from=v0,
                   value_to=v1, seconds=seconds)
        if who in self.bodies:
            self.bodies[who].state_changed(name, t)
        a.predicted_end = t + seconds
        if seconds <= 0:
            self.end_action(a, t)
        else:
            self.push(a.predicted_end, "action-end", a, a.token)

    def end_action(self, a: ActionRun, t: float, interrupted: bool = False,
                   log: bool = True) -> None:
        if a.status == "ended":
            return
        a.status, a.end = "ended", t
        if a.start is None:
            a.start = t
        if a.verb == "speak" and a.words is not None:
            w = a.words
            spoken = [i for i, s in enumerate(w.starts) if s < t or (s == t and w.ends[i] == t)]
            for i in spoken:
                self.trace(w.starts[i], a.receiver, "word", a.run.task.name, a.label,
                           index=i + 1, word=w.words[i])
            text = " ".join(w.words[i] for i in spoken)
            self.captions.append(Caption(a.start, t, a.receiver, text, "speak"))
            if a.cut:
                interrupted = True
        if log:
            detail: dict[str, Any] = {"verb": a.verb}
            if interrupted:
                detail["interrupted"] = True
            self.trace(t, a.receiver, "end", a.run.task.name, a.label, **detail)
        self.kick(a.run, t)

    # -- body callbacks ------------------------------------------------------------------
    def _gesture_ended(self, req: GestureRequest, t: float, interrupted: bool) -> None:
        a: ActionRun = req.owner
        if a.status == "running":
            self.end_action(a, t, interrupted)

    def _phase_started(self, req: GestureRequest, phase: int, t: float) -> None:
        if req.align_phase is not None and phase == req.align_phase and \
                req.align_target is not None:
            a: ActionRun = req.owner
            a.phase_time = t
            self.align_checks.append((len(self.events), len(self.sink.diagnostics), a, t))

    def _check_alignments(self) -> None:
        """T303 for each aligned phase that did not begin at its sync point as resolved in
        this pass (a hinted gesture may begin before it is known), put where the phase
        began, in the trace and among the diagnostics."""
        for at_event, at_diag, a, t in reversed(self.align_checks):
            target = a.sync_time if a.sync_time is not None else a.align_target
            assert target is not None
            a.miss = miss = t - target
            if abs(miss) <= 1e-6:
                continue
            when = "late" if miss > 0 else "early"
            motion = a.request.motion.name if a.request is not None else ""
            self.sink.warning(
                "T303", f"gesture '{motion}' could not align phase "
                f"'{a.action.align}' to {target:.3f} s: it begins at {t:.3f} s, "
                f"{abs(miss):.3f} s {when}", a.action.span,
                hint="give the gesture more room before its sync point")
            self.sink.diagnostics.insert(at_diag, self.sink.diagnostics.pop())
            self.events.insert(at_event, TraceEvent(t, a.receiver, "align-missed",
                                                    a.run.task.name, a.label, {"miss": miss}))

    # -- passes ----------------------------------------------------------------------------
    def alignment_error(self) -> float:
        """The sum of the aligned phases' misses, seconds."""
        return sum(abs(a.miss) for _, _, a, _ in self.align_checks if a.miss is not None)

    def alignments(self) -> dict[tuple[str, int, int], tuple[float, float, float]]:
        """Each aligned gesture whose phase began: (sync point, entry, miss), `entry` the
        time the body began moving towards it (phase 0 from rest, or its transition, after
        any vital delay)."""
        out: dict[tuple[str, int, int], tuple[float, float, float]] = {}
        for _, _, a, _ in self.align_checks:
            req = a.request
            if a.sync_time is not None and a.miss is not None and req is not None \
                    and req.entry_start is not None:
                out[a.key] = (a.sync_time, req.entry_start, a.miss)
        return out


MAX_PASSES = 8
CONVERGED = 1e-9
Hints = dict[tuple[str, int, int], tuple[float, float]]


def _next_hints(found: dict[tuple[str, int, int], tuple[float, float, float]], old: Hints,
                before: dict[tuple[str, int, int], tuple[float, float, float]]) -> Hints:
    """(sync point, begin) for the next pass. The begin time is the entry less the miss
    (the sync point less the lead: phase 0, or the transition and phases up to the aligned
    one), refined by a secant step on the previous pass's (entry, miss) when the miss
    grows with the entry at a sane rate (a transition's duration depends on where it
    starts); never before 0. A gesture whose phase did not begin keeps its old hint."""
    out: Hints = {}
    for key, (sync, entry, miss) in found.items():
        begin = entry - miss
        if key in before:
            _, entry0, miss0 = before[key]
            if entry != entry0:
                slope = (miss - miss0) / (entry - entry0)
                if 0.01 <= slope <= 100.0:
                    begin = entry - miss / slope
        out[key] = (sync, max(begin, 0.0))
    for key, hint in old.items():
        out.setdefault(key, hint)
    return out


def _same_hints(a: dict[Any, tuple[float, float]], b: dict[Any, tuple[float, float]]) -> bool:
    return a.keys() == b.keys() and all(
        abs(a[k][0] - b[k][0]) <= CONVERGED and abs(a[k][1] - b[k][1]) <= CONVERGED for k in a)


def plan(document: Document, libraries: dict[Any, Library], max_duration: float, sink: Sink,
         events: tuple[tuple[str, float], ...]) -> tuple[Scheduler, float]:
    """Simulate in passes (at most MAX_PASSES) so that aligned gestures can begin before
    their sync point is known: each pass begins them at the times the previous pass
    found (`next_hints`), until those times are a fixed point (to CONVERGED s) or every
    aligned phase lands. The best pass (least total miss, the earliest on a tie) is kept;
    its diagnostics go to `sink`. Deterministic: every pass is."""
    hints: Hints = {}
    before: dict[tuple[str, int, int], tuple[float, float, float]] = {}
    best: tuple[Scheduler, float, Sink] | None = None
    best_error = math.inf
    for _ in range(MAX_PASSES):
        own = Sink(redact=sink.redact)
        scheduler = Scheduler(document, libraries, max_duration, own, hints)
        duration = scheduler.run(events)
        if scheduler.failed:
            if best is None:
                best = (scheduler, duration, own)
            break
        error = scheduler.alignment_error()
        if error < best_error:
            best, best_error = (scheduler, duration, own), error
        found = scheduler.alignments()
        new = _next_hints(found, hints, before)
        if error <= CONVERGED or _same_hints(new, hints):
            break
        hints, before = new, found
    assert best is not None
    sink.extend(best[2].diagnostics)
    return best[0], best[1]
