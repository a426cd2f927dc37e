"""The reactive schedule: tasks, priorities, perceptions, sync references, actions.

The scheduler owns the event loop and the tasks; its rooms: runs.py (task and action
runs, their statuses), sync.py (start references), verbs.py (what each verb does),
align.py and passes.py (aligned gestures).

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
  speech stops at once (its audio faded out, speech/mixer.py), a `wait` is
  dropped, a state ramp goes on (state is not the body). Actions scheduled but not yet
  begun go back to pending. On resumption the task goes on with its next action; an
  action synced to a word the cut speech never said is skipped (note T308, trace
  `skipped`), and one whose other sync point was cut away begins at the resumption.
- An action without `start` begins when every earlier action of its task has ended.
  `start="ID:point+offset"`: `start`, `wN` and the end of a `wait`, `speak` or
  `setStateParameter` are known when that action begins; a gesture's end (its essential
  part) only when it happens. A reference to a word past the last word means the end of
  the speech. A point in the past begins the action at once.
- `align="PHASE"`: the gesture begins earlier by its lead, planned in passes (align.py,
  passes.py); a miss of more than 1e-6 s is T303.
- Each entity has one voice: a `speak` while the entity still speaks (the suspended
  task's last word) begins when the voice is free.
- Verbs: what each does is verbs.py, one `case` per action node (front/nodes.py).
- Guards: an event past `max_duration` is T300; more than 1000 firings of one
  perception is T301; start references that can never be met (a cycle) are T302,
  checked before simulating; the whole loop is bounded by an event budget.
- Ties at one time: body marks first (entities in document order), then queued events
  in the order they were queued.
"""
from __future__ import annotations

import heapq
import math
from collections.abc import Mapping
from typing import Any

from mpmlc.diagnostics import Sink, codes
from mpmlc.front.model import Document, Task
from mpmlc.library.types import Library
from mpmlc.speech.synth import Speech
from mpmlc.timeline.align import check_alignments, hint, lead_time, note_sync, realign
from mpmlc.timeline.body import Body, GestureRequest, Listener
from mpmlc.timeline.poses import PoseCache
from mpmlc.timeline.runs import NEVER, ActionKey, ActionRun, TaskRun
from mpmlc.timeline.state import StateStore
from mpmlc.timeline.sync import ref_time, waits
from mpmlc.timeline.types import Caption, Spoken, TraceEvent, new_trace_event
from mpmlc.timeline.verbs import finish, skip_cut, start_action

STORM_LIMIT = 1000
EVENT_BUDGET = 2_000_000
# Work is bounded per simulated second too, so a hostile document fails in seconds of
# wall time whatever --max-duration allows: a presentation does about 6 events and far
# less than one perception firing per simulated second (samples, tests/bench).
EVENTS_PER_SECOND, EVENT_ALLOWANCE = 200, 50_000
FIRINGS_PER_SECOND = 2  # all perceptions together, after STORM_LIMIT firings
Hints = dict[ActionKey, tuple[float, float]]  # aligned gestures' (sync point, begin time)


class Scheduler:
    def __init__(self, document: Document, libraries: Mapping[Any, Library], max_duration: float,
                 sink: Sink, hints: dict[tuple[str, int, int], tuple[float, float]] | None = None,
                 speech: Speech | None = None) -> None:
        self.doc = document
        self.speech = speech if speech is not None else Speech(None, {})
        self.utterances: list[Spoken] = []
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
        caches: dict[int, tuple[Library, PoseCache]] = {}  # one per library played
        for e in document.entities:
            # by entity name: the library retargeted onto the entity's own model
            library = libraries.get(e.name, libraries.get(e.library_path))
            if e.animated and e.library_path is not None and library is not None:
                _, cache = caches.setdefault(id(library), (library, PoseCache()))
                self.bodies[e.name] = Body(e.name, library, self.stores[e.name],
                                           listener, max_duration + 1.0, cache=cache)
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
        self.events.append(new_trace_event(t, entity, event, task, action, detail))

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
                self.sink.error(codes.MAX_DURATION,
                                f"the timeline needs more than {EVENT_BUDGET} events; "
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
                self.sink.error(codes.MAX_DURATION, f"the timeline runs past --max-duration "
                                f"({self.max_duration:g} s): something still happens at "
                                f"{t:.3f} s", hint="raise --max-duration, or check for "
                                "perceptions that keep restarting tasks")
                self.failed = True
                break
            if EVENT_BUDGET - budget > EVENT_ALLOWANCE + EVENTS_PER_SECOND * t:
                self.sink.error(codes.MAX_DURATION, f"the timeline does more than "
                                f"{EVENTS_PER_SECOND} events per simulated second "
                                f"({EVENT_BUDGET - budget} by {t:.3f} s); it does not come "
                                "to an end", hint="check for perceptions that keep "
                                "restarting tasks")
                self.failed = True
                break
            self.now = t
            ended, last = last, max(last, t)
            if body is not None and tb <= tq:
                body.process()
            else:
                _, _, kind, payload, token = heapq.heappop(self.queue)
                if kind == "fire" and payload[1] == "outside" and t > ended and self._idle():
                    self._late_event(payload[0], t, ended)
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
                self.sink.error(codes.SYNC_CYCLE, f"task '{r.task.name}' can never go on: actions "
                                f"{', '.join(pending)} wait on start references that are "
                                "never met", r.task.span)
                self.failed = True
        for c in self.captions:
            last = max(last, c.end)
        check_alignments(self)
        return last

    def _idle(self) -> bool:
        """Nothing left but outside events: every task done, every body at rest."""
        return (all(r.state == "done" for r in self.active)
                and all(b.next_time() == math.inf for b in self.bodies.values())
                and all(k == "fire" and p[1] == "outside" for _, _, k, p, _ in self.queue))

    def _late_event(self, name: str, t: float, ended: float) -> None:
        """T310: an outside event after everything has ended stretches the presentation."""
        self.sink.warning(codes.EVENT_AFTER_END, f"outside event '{name}@{t:g}' comes after "
                          f"everything has ended (at {ended:.3f} s): the presentation waits "
                          f"{t - ended:.3f} s for it", hint="--event times are seconds from "
                          "the start; fire it earlier, or check the number")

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
                later = realign(self, a, t)
                if later is not None:
                    a.token += 1
                    self.push(later, "action-start", a, a.token)
                    return
                a.set_status("pending")
                start_action(self, a, t)
                self.kick(a.run, t)
        elif kind == "action-end":
            a = payload
            if a.token == token and a.status == "running":
                finish(self, a, t)

    # -- perceptions and tasks ------------------------------------------------------------
    def fire(self, name: str, t: float, source: str, entity: str = "") -> None:
        count = self.fired.get(name, 0) + 1
        self.fired[name] = count
        self.firings += 1
        if self.firings > STORM_LIMIT + FIRINGS_PER_SECOND * t:
            self.sink.error(codes.PERCEPTION_STORM,
                            f"perceptions fired {self.firings} times by {t:.3f} s, more "
                            f"than {STORM_LIMIT} and {FIRINGS_PER_SECOND} a simulated "
                            "second: a perception storm",
                            hint="tasks that signal each other without end")
            self.failed = True
            return
        if count > STORM_LIMIT:
            self.sink.error(codes.PERCEPTION_STORM,
                            f"perception '{name}' fired more than {STORM_LIMIT} "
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
        self.run_seq += 1
        ordinal = self.activations[task.name] = self.activations.get(task.name, 0) + 1
        run = TaskRun.activate(task, self.run_seq, ordinal)
        self.runs.append(run)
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
            elif c.state == "waiting" and not c.started and not c.said_waiting:
                blocker = next(r for r in conflicts if r.priority >= c.priority)
                c.said_waiting = True
                self.trace(t, c.entity_label, "waiting", c.task.name, None,
                           behind=blocker.task.name)

    def resume_or_start(self, r: TaskRun, t: float) -> None:
        if r.state == "suspended":
            r.state = "running"
            r.mark_resumed()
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
                a.set_status("pending")
                a.token += 1
                a.mark_cut()
            elif a.status == "running" and a.verb == "speak" and a.words is not None:
                cut = t  # the audio stops here, faded (speech/mixer.py)
                a.mark_cut()
                a.token += 1
                a.predicted_end = cut
                self.voice_free[a.receiver] = cut
                if cut <= t:
                    finish(self, a, t)
                else:
                    self.push(cut, "action-end", a, a.token)
            elif a.status == "running" and a.verb == "wait":
                a.mark_cut()
                a.token += 1
                finish(self, a, t)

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
                if a.status == "pending" and not waits(a, True) and self._try_start(a, t):
                    progress = True
                elif a.hinted and a.sync_time is None:
                    note_sync(a)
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
                if a.status != "pending" or waits(a, False):
                    continue  # woken again when that changes
                if self._try_start(a, t):
                    progress = True
                else:
                    r.candidates.add(i)  # not yet, for another reason: look again
            r.pass_at = -1
            if not progress and not r.kick_again:
                break

    def _try_start(self, a: ActionRun, t: float) -> bool:
        if a.action.start is None:
            if a.run.first_open() >= a.index:  # every earlier action has ended
                start_action(self, a, t)
                return True
            return False
        planned = hint(self, a)
        if planned is not None:
            # an earlier pass found when the sync point comes: begin in time for it, even
            # before the referenced action starts (never before the task runs)
            a.hinted = True
            a.align_target, begin = planned
            note_sync(a)
            self._begin_at(a, begin, t)
            return True
        ready, when = ref_time(a)
        if not ready:
            return False
        if when == NEVER:
            skip_cut(self, a, t)
            return True
        align_target = None
        if when is None:
            when = t
        elif a.action.align and a.verb == "gesture":
            align_target = a.sync_time = when
            when = when - lead_time(self, a, when)
        a.align_target = align_target
        self._begin_at(a, when, t)
        return True

    def _begin_at(self, a: ActionRun, when: float, t: float) -> None:
        """Start `a` now if `when` has come (at `t`), else schedule it for `when`."""
        if when <= t:
            start_action(self, a, t)
        else:
            a.set_status("scheduled")
            a.token += 1
            self.push(when, "action-start", a, a.token)

    # -- body callbacks ------------------------------------------------------------------
    def _gesture_ended(self, req: GestureRequest, t: float, interrupted: bool) -> None:
        a: ActionRun = req.owner
        if a.status == "running":
            finish(self, a, t, interrupted)

    def _phase_started(self, req: GestureRequest, phase: int, t: float) -> None:
        if req.align_phase is not None and phase == req.align_phase and \
                req.align_target is not None:
            a: ActionRun = req.owner
            a.phase_time = t
            self.align_checks.append((len(self.events), len(self.sink.diagnostics), a, t))

    # -- passes ----------------------------------------------------------------------------
