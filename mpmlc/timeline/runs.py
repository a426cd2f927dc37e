"""Task and action runs: one activation of a task, and each of its actions in it.

Their state changes are explicit calls (`ActionRun.set_status`, `ActionRun.mark_cut`,
`TaskRun.mark_resumed`), because each change may let other actions begin: the run keeps
the set of actions that kick must look at again (`wake`), and the call that changes a
status is the place that says so.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import field
from typing import TYPE_CHECKING, Literal

from mpmlc.front.model import Action, Task
from mpmlc.front.nodes import ActionNode
from mpmlc.records import dataclass
from mpmlc.speech.estimate import SpeechTiming
from mpmlc.timeline.body import GestureRequest

if TYPE_CHECKING:  # speech is imported only when something speaks
    from mpmlc.speech.worker import Synthesis

ActionStatus = Literal["pending", "scheduled", "running", "ended"]
TaskState = Literal["waiting", "running", "suspended", "done"]
ActionKey = tuple[str, int, int]  # (task, its activation count, action index)

# The time of a sync point that never comes (a word of a speech cut by an interruption).
NEVER = math.inf


@dataclass(eq=False)
class ActionRun:
    """One action of one task activation: its status, times and what it left behind."""

    index: int
    action: Action
    run: TaskRun
    status: ActionStatus = "pending"  # change it with set_status
    start: float | None = None
    end: float | None = None
    predicted_end: float | None = None
    words: SpeechTiming | None = None
    audio: Synthesis | None = None  # the speech's samples and phonemes (None: estimated)
    token: int = 0
    cut: bool = False  # abandoned or truncated by a suspension (set with mark_cut)
    request: GestureRequest | None = None
    align_target: float | None = None  # the sync point an aligned gesture is timed to
    realigned: bool = False
    sync_time: float | None = None  # the sync point as resolved in this pass
    phase_time: float | None = None  # when the aligned phase began
    miss: float | None = None  # phase_time - sync point (T303 beyond 1e-6 s)
    hinted: bool = False  # begun at a time planned by an earlier pass

    def set_status(self, status: ActionStatus) -> None:
        """Change the status: this action and those that wait on it may begin now."""
        self.status = status
        self.run.touched(self)

    def mark_cut(self) -> None:
        """Abandoned or truncated by a suspension: those that wait on it may begin now."""
        if not self.cut:
            self.run.cut_actions.append(self.index)
        self.cut = True
        self.run.touched(self)

    @property
    def key(self) -> ActionKey:
        """The same action in every pass: (task, its activation count, index)."""
        return (self.run.task.name, self.run.ordinal, self.index)

    @property
    def label(self) -> str:
        return self.action.id or " ".join(self.action.text.split())

    @property
    def node(self) -> ActionNode | None:
        return self.action.node

    @property
    def verb(self) -> str:
        node = self.action.node
        return node.verb if node is not None else ""

    @property
    def receiver(self) -> str:
        return self.action.call.receiver if self.action.call else ""


@dataclass(eq=False)
class TaskRun:
    """One activation of a task: its state, its actions, and kick's bookkeeping."""

    task: Task
    seq: int
    entities: frozenset[str]
    state: TaskState = "waiting"
    actions: list[ActionRun] = field(default_factory=list)
    started: bool = False
    resumed: bool = False  # set with mark_resumed
    kicking: bool = False
    kick_again: bool = False
    said_waiting: bool = False  # the "waiting" trace event is given once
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
    cut_actions: list[int] = field(default_factory=list)  # those marked cut, in order

    @staticmethod
    def activate(task: Task, seq: int, ordinal: int) -> TaskRun:
        """A new activation with its actions, their ids and who waits on whom."""
        entities = frozenset(a.call.receiver for a in task.actions if a.call is not None)
        run = TaskRun(task, seq, entities, ordinal=ordinal)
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
        return run

    def mark_resumed(self) -> None:
        """The task runs again after a suspension. The waiting test (`sync.waits`) reads
        this only for an action that was cut, so those are made candidates (they already
        are: a cut wakes its action, and kick keeps a suspended task's candidates; what
        else changed while the task was suspended woke its actions then). Not every
        action, as before issue 20: a resumption costs O(cut actions), not O(task length)
        (the traces are the full scan's, tests/timeline/test_kick_candidates.py)."""
        self.resumed = True
        if self.watch:
            for i in self.cut_actions:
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

    def touched(self, a: ActionRun) -> None:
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
