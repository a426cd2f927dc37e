"""One entity's body: gesture requests, interruptions, vital delays, transitions.

The body is a chain of pieces (rest, gesture, transition) that becomes the entity's
contiguous segments. Rules (motion.md section 4), and what mpmlc decides where the spec
is silent:

- From rest a gesture plays phase 0. A request while a gesture plays (any phase, the
  first and the last included) or while a transition runs goes by a transition from the
  current pose and velocity to the start of the new gesture's phase 1; the interrupted
  gesture's action ends (for its task) when its motion is cut.
- Vital rules: `mpmlc.motion.phases.plan_interruption`; the gesture plays on (its clock
  jumping over the skipped holds) and the transition starts when the vital run ends. A
  second request during such a delay replaces the pending target (the replaced gesture
  never plays; its action ends at the replacement).
- `C_S`: the body's own pose and velocity at the transition start, by *backward*
  differences (step `H`, 0.1 ms) of the chain so far (the motion before the junction, also
  across a hold jump). `C_E`: the target's blended pose at the start of its phase 1 by
  *forward* differences, with the target's adverbs at the transition's end time; when
  the adverbs are bound to a state that is ramping, the end time and `C_E` are solved by
  a short fixed-point iteration (at most 8 steps, to 1e-12 s).
- A request at the very instant a transition starts re-plans that transition (same
  `C_S`) towards the new target, so no zero-length transitions appear.
- A state ramp of a parameter bound to the playing gesture re-integrates its clock from
  the ramp's start; a ramp bound to a running transition's target re-plans the
  transition from the current pose (a new transition event, reason "restyle").
- A suspended task's gesture that is still in its essential part (or the target of a
  transition or a pending vital delay) is interrupted towards rest: a transition to the
  rest pose with zero velocity. A gesture already in its last phase is left to finish.
- After a gesture's last phase the body rests holding that gesture's final pose (so the
  chain stays continuous); at 0 it rests in the skeleton's rest pose.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import field
from typing import Any

import numpy as np

from mpmlc.library.types import Library, MotionData
from mpmlc.motion.blend import evaluate_blend
from mpmlc.motion.phases import plan_interruption
from mpmlc.motion.transition import (
    Junction,
    TransitionTiming,
    junction_from_poses,
    time_transition,
)
from mpmlc.records import dataclass
from mpmlc.timeline.clock import Clock
from mpmlc.timeline.poses import GestureProfile, H, PoseCache
from mpmlc.timeline.segments import (
    GestureSegment,
    RestSegment,
    TransitionSegment,
    evaluate_segments,
)
from mpmlc.timeline.state import AdverbSpec, StateStore
from mpmlc.timeline.types import Segment, TraceEvent, new_trace_event


@dataclass(eq=False)
class GestureRequest:
    """One gesture action handed to a body. `owner`: the scheduler's action (opaque)."""

    motion: MotionData
    adverbs: AdverbSpec
    owner: Any
    task_run: Any
    task: str
    label: str
    align_phase: int | None = None
    align_target: float | None = None
    ended: bool = False
    entry_start: float | None = None  # when the body began to move towards it (set by the body)


@dataclass(eq=False)
class _Rest:
    """A piece of the body at rest in one pose, from `start`."""

    start: float
    rotations: np.ndarray
    root: np.ndarray
    end: float = math.inf


@dataclass(eq=False)
class _Gesture:
    """A piece in which a gesture plays, by its clock, up to boundary `stop`."""

    start: float
    request: GestureRequest
    clock: Clock
    next_b: int
    stop: int
    skip: frozenset[int] = frozenset()
    pending: bool = False
    target: GestureRequest | None = None
    end: float = math.inf


@dataclass(eq=False)
class _Transition:
    """A piece that moves the body from a junction to a gesture's entry (or rest)."""

    start: float
    timing: TransitionTiming  # its plan (the curve) is built when first evaluated
    target: GestureRequest | None
    start_junction: Junction
    end: float = math.inf

    @property
    def duration(self) -> float:
        return self.timing.duration


_Piece = _Rest | _Gesture | _Transition


@dataclass
class Listener:
    """What the body tells the scheduler (set by the scheduler)."""

    gesture_ended: Callable[[GestureRequest, float, bool], None]
    phase_started: Callable[[GestureRequest, int, float], None]
    trace: Callable[[TraceEvent], None]


@dataclass(eq=False)
class Body:
    """One entity's motion as a chain of pieces, built as the scheduler requests gestures."""

    name: str
    library: Library
    state: StateStore
    listener: Listener
    limit: float
    pieces: list[_Piece] = field(default_factory=list)
    _outbox: list[Callable[[], None]] = field(default_factory=list)
    # entries, end poses and clock profiles (poses.py): functions of the motion and the
    # adverb values only, so the bodies that play one library share one
    cache: PoseCache = field(default_factory=PoseCache)

    def __post_init__(self) -> None:
        sk = self.library.skeleton
        self.rest_rotations = np.asarray(sk.rest_rotations, dtype=np.float64)
        self.rest_root = np.asarray(sk.rest_translations[sk.root], dtype=np.float64)
        j = self.rest_rotations.shape[0]
        # the end of every transition to rest (one object: its corner of eq. 5 is kept)
        self.rest_junction = Junction(self.rest_rotations, np.zeros((j, 3)), self.rest_root,
                                      np.zeros(3))
        self._start_list: list[float] = []
        self._start_array = np.zeros(0)
        self.pieces.append(_Rest(0.0, self.rest_rotations, self.rest_root))

    # -- evaluation ---------------------------------------------------------------------
    @property
    def current(self) -> _Piece:
        return self.pieces[-1]

    def _segment(self, p: _Piece, end: float, curves: dict[str, Any] | None = None) -> Segment:
        if isinstance(p, _Rest):
            return RestSegment(p.start, end, p.rotations, p.root)
        if isinstance(p, _Transition):
            return TransitionSegment(p.start, end, p.timing,
                                     p.target.label if p.target else "rest")
        kt, kv = p.clock.arrays()
        return GestureSegment(p.start, end, p.request.motion, p.request.adverbs,
                              curves if curves is not None else self.state.curves(),
                              kt, kv, p.request.label, p.request.task)

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The chain's pose at sorted `times` (the open piece extended as planned), by the
        one pose evaluator on the pieces that hold them."""
        times = np.asarray(times, dtype=np.float64).reshape(-1)
        starts = self._starts()
        idx = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(self.pieces) - 1)
        used = [self.pieces[i] for i in sorted(set(idx.tolist()))]  # (np.unique imports numpy.ma)
        return evaluate_segments([self._segment(p, p.end) for p in used], times,
                                 (self.rest_rotations, self.rest_root), clamp=False)

    def _end_pose(self, cur: _Gesture, t: float) -> tuple[np.ndarray, np.ndarray]:
        """``evaluate([t])`` of the gesture just closed at `t` (the last piece):
        ``(rotations (J, 4), root (3,))``, read-only: the blend at the adverb values and
        the normalised time at `t` (what its GestureSegment's blend_inputs gives), and
        these repeat (see docs/performance.md): each is blended once per body."""
        values = cur.request.adverbs.values_at(t, self.state.curves())
        return self.cache.end_pose(cur.request.motion, values,
                                   np.array([cur.clock.tn_one(t)]))

    def _starts(self) -> np.ndarray:
        """The pieces' start times (pieces are only ever appended, and keep their start),
        kept up to date instead of rebuilt on every evaluation (a long body has many)."""
        if len(self._start_list) < len(self.pieces):
            self._start_list.extend(p.start for p in self.pieces[len(self._start_list):])
            self._start_array = np.array(self._start_list)
        return self._start_array

    def segments(self, duration: float, curves: dict[str, Any]) -> tuple[Segment, ...]:
        """The final contiguous segments over [0, duration] (zero-length pieces dropped)."""
        out: list[Segment] = []
        for p in self.pieces:
            end = min(p.end, duration)
            if end > p.start or (not out and p is self.pieces[-1]):
                out.append(self._segment(p, max(end, p.start), curves))
        if not out:
            out.append(RestSegment(0.0, duration, self.rest_rotations, self.rest_root))
        return tuple(out)

    # -- helpers ------------------------------------------------------------------------
    def _trace(self, t: float, event: str, req: GestureRequest | None, **detail: Any) -> None:
        self.listener.trace(new_trace_event(t, self.name, event, req.task if req else None,
                                            req.label if req else None, detail))

    def _end_request(self, req: GestureRequest | None, t: float, interrupted: bool) -> None:
        if req is None or req.ended:
            return
        req.ended = True
        self._outbox.append(lambda: self.listener.gesture_ended(req, t, interrupted))

    def _flush(self) -> None:
        while self._outbox:
            self._outbox.pop(0)()

    def _profile(self, req: GestureRequest) -> GestureProfile:
        return self.cache.profile(req.motion, req.adverbs, self.state.curves())

    def _open_gesture(self, req: GestureRequest, t: float, first: int) -> None:
        n = req.motion.phase_count
        clock = Clock(t, n, first / n, first)
        piece = _Gesture(t, req, clock, next_b=first, stop=n)
        if first == 0 and req.entry_start is None:
            req.entry_start = t
        clock.integrate(t, self._profile(req), n, frozenset(), None, self.limit)
        self.pieces.append(piece)

    def _close(self, t: float) -> None:
        self.current.end = t

    def _junction_backward(self, t: float) -> Junction:
        ts = [t - 2 * H, t - H, t]
        times = np.array(ts)
        cur = self.current
        if isinstance(cur, _Gesture) and cur.start <= ts[0]:
            # inside the gesture that plays: its blend, as `evaluate` would call it (the
            # same inputs, the same bits), without the segments around it; while the
            # bound states hold, the three weight rows are one (from the body's cache)
            req = cur.request
            curves = self.state.curves()
            if all(curves[p].holds(ts[0], t) for p in req.adverbs.parameters):
                w = self.cache.weights(req.motion, req.adverbs.values_at(t, curves))
                w = np.repeat(w, 3, axis=0)
            else:
                w = req.motion.weights(req.adverbs.values(times, curves))
            rot, root = evaluate_blend(req.motion.tracks, req.motion.boundaries, w,
                                       np.array([cur.clock.tn_one(x) for x in ts]))
        else:
            rot, root = self.evaluate(times)
        return junction_from_poses(rot, root, H, "backward")

    def _entry(self, req: GestureRequest, t: float) -> Junction:
        """`C_E`: the gesture's pose and velocity at the start of phase 1, adverbs at t.

        A function of the motion and the adverb values only, and these repeat (literal
        adverbs, a state that holds between ramps; docs/performance.md), so each pair is
        computed once per body (read-only)."""
        values = req.adverbs.values_at(t, self.state.curves())
        return self.cache.entry(req.motion, values)

    def _timing(self, start: Junction, ts: float,
                target: GestureRequest | None) -> TransitionTiming:
        """Eq. 5 towards `target` (None: rest). A target styled by a ramping state is
        timed by a fixed point on its end time; the plan is built from the last timing
        only, when the curve is first evaluated."""
        sk = self.library.skeleton
        k = self.library.transition_rate
        if target is None:
            return time_transition(start, self.rest_junction, sk.limb_lengths, k)
        te = ts
        entry = self._entry(target, te)
        timing = time_transition(start, entry, sk.limb_lengths, k)
        for _ in range(8):
            if not target.adverbs.bound or abs(ts + timing.duration - te) < 1e-12:
                break
            te = ts + timing.duration
            again = self._entry(target, te)
            if again is not entry:  # the same C_E (the state holds): the same timing
                entry = again
                timing = time_transition(start, entry, sk.limb_lengths, k)
        return timing

    def _start_transition(self, t: float, target: GestureRequest | None,
                          reason: str = "interrupt") -> None:
        cur = self.current
        junction = self._junction_backward(t)
        self._close(t)
        if isinstance(cur, _Gesture):
            self._end_request(cur.request, t, True)
        timing = self._timing(junction, t, target)
        if target is not None and target.entry_start is None:
            target.entry_start = t
        self.pieces.append(_Transition(t, timing, target, junction))
        self._trace(t, "transition", target, duration=float(timing.duration),
                    to=target.motion.name if target else "rest", reason=reason)

    # -- requests -------------------------------------------------------------------------
    def request(self, req: GestureRequest | None, t: float) -> None:
        """A gesture (or, with None, rest) is wanted from time `t` on."""
        self._request(req, t)
        self._flush()

    def _request(self, req: GestureRequest | None, t: float) -> None:
        cur = self.current
        if isinstance(cur, _Rest):
            if req is not None:
                self._close(t)
                self._open_gesture(req, t, 0)
            return
        if isinstance(cur, _Transition):
            if req is None and cur.target is None:
                return
            if cur.start == t:  # re-plan the transition that starts now
                self._end_request(cur.target, t, True)
                cur.timing = self._timing(cur.start_junction, t, req)
                cur.target = req
                if req is not None and req.entry_start is None:
                    req.entry_start = t
                self._trace(t, "transition", req, duration=float(cur.duration),
                            to=req.motion.name if req else "rest", reason="replan")
                return
            self._trace(t, "interrupted", cur.target, during="transition",
                        by=req.label if req else "rest")
            self._end_request(cur.target, t, True)
            self._start_transition(t, req)
            return
        # a gesture plays
        if cur.pending:
            if req is None and cur.target is None:
                return
            self._trace(t, "interrupted", cur.target or cur.request, during="vital-delay",
                        by=req.label if req else "rest")
            self._end_request(cur.target, t, True)
            cur.target = req
            return
        n = cur.request.motion.phase_count
        if req is None and cur.request.ended:
            return  # already in its last phase, going to rest by itself
        tn = cur.clock.tn_one(t)
        phase = min(math.floor(tn * n + 1e-12), n - 1)
        names = [p.name for p in cur.request.motion.decl.phases]
        self._trace(t, "interrupted", cur.request, phase=names[phase], tn=tn,
                    by=req.label if req else "rest")
        plan = plan_interruption(tn, cur.request.motion.vital, cur.request.motion.hold)
        if not plan.delayed:
            self._start_transition(t, req)
            return
        stop = round(plan.start_tn * n)
        jump_now = None
        skip = set(plan.skipped)
        if phase in skip:
            jump_now = (t, phase + 1)
            skip.discard(phase)
        cur.skip = frozenset(skip)
        cur.stop = stop
        cur.pending = True
        cur.target = req
        cur.clock.integrate(t, self._profile(cur.request), stop, cur.skip, jump_now, self.limit)
        ts = cur.clock.crossings.get(stop, math.inf)
        skipped = ",".join(names[p] for p in plan.skipped)
        self._trace(t, "vital-delay", cur.request, delay=float(ts - t), until=float(ts),
                    skipped=skipped, phase=names[phase])

    def entry_duration(self, req: GestureRequest, t: float) -> float | None:
        """The transition duration if `req` were requested at the future time `t`, as the
        body is planned now; None when the body would be at rest then (phase 0 plays),
        or when it cannot be told (a vital phase, a pending delay, another target)."""
        cur = self.current
        if isinstance(cur, _Rest):
            return None
        if isinstance(cur, _Gesture):
            n = cur.request.motion.phase_count
            if cur.pending or cur.clock.crossings.get(n, math.inf) <= t:
                return None
            tn = cur.clock.tn_one(t)
            if plan_interruption(tn, cur.request.motion.vital, cur.request.motion.hold).delayed:
                return None
        elif cur.start + cur.duration <= t:
            return None
        return self._timing(self._junction_backward(t), t, req).duration

    def interrupt_task(self, task_run: Any, t: float) -> None:
        """The task that owns what the body does is suspended: go to rest."""
        cur = self.current
        mine = False
        if isinstance(cur, _Gesture):
            if cur.pending:
                mine = cur.target is not None and cur.target.task_run is task_run
            else:
                mine = cur.request.task_run is task_run and not cur.request.ended
        elif isinstance(cur, _Transition):
            mine = cur.target is not None and cur.target.task_run is task_run
        if mine:
            self.request(None, t)

    def drives(self, parameter: str, t: float) -> bool:
        """Whether `parameter` styles the motion under way at `t` (a gesture that has not
        reached its stop, or a transition into one): a step of it would move the body."""
        cur = self.current
        if isinstance(cur, _Gesture):
            return (parameter in cur.request.adverbs.parameters
                    and cur.clock.crossings.get(cur.stop, math.inf) > t)
        return (isinstance(cur, _Transition) and cur.target is not None
                and parameter in cur.target.adverbs.parameters
                and t < cur.start + cur.duration)

    def state_changed(self, parameter: str, t: float) -> None:
        """A ramp of `parameter` starts at `t`."""
        cur = self.current
        if isinstance(cur, _Gesture) and parameter in cur.request.adverbs.parameters:
            if cur.clock.crossings.get(cur.stop, math.inf) > t:
                cur.clock.integrate(t, self._profile(cur.request), cur.stop, cur.skip, None,
                                    self.limit)
        elif (isinstance(cur, _Transition) and cur.target is not None
              and parameter in cur.target.adverbs.parameters and t < cur.start + cur.duration):
            if cur.start == t:
                cur.timing = self._timing(cur.start_junction, t, cur.target)
            else:
                self._start_transition(t, cur.target, reason="restyle")
        self._flush()

    # -- marks ---------------------------------------------------------------------------
    def next_time(self) -> float:
        cur = self.current
        if isinstance(cur, _Rest):
            return math.inf
        if isinstance(cur, _Transition):
            return cur.start + cur.duration
        if cur.next_b > cur.stop:
            return math.inf
        return cur.clock.crossings.get(cur.next_b, math.inf)

    def process(self) -> float:
        """Handle the next mark (at `next_time()`); returns its time."""
        t = self.next_time()
        cur = self.current
        if isinstance(cur, _Transition):
            self._close(t)
            self._trace(t, "arrived", cur.target, to=cur.target.motion.name if cur.target
                        else "rest")
            if cur.target is None:
                self.pieces.append(_Rest(t, self.rest_rotations, self.rest_root))
            else:
                self._open_gesture(cur.target, t, 1)
        elif isinstance(cur, _Gesture):
            self._gesture_mark(cur, t)
        self._flush()
        return t

    def _gesture_mark(self, cur: _Gesture, t: float) -> None:
        req = cur.request
        n = req.motion.phase_count
        b = cur.next_b
        if b == cur.stop and cur.stop < n:
            self._start_transition(t, cur.target, reason="vital-delay")
            return
        if b == n:
            self._close(t)
            rot, root = self._end_pose(cur, t)
            self._trace(t, "rest", req)
            self.pieces.append(_Rest(t, rot, root))
            return
        if b == n - 1 and not req.ended:
            self._end_request(req, t, False)
            return  # the phase event of the last phase follows as its own mark
        cur.next_b += 1
        if b not in cur.clock.jumped:
            name = req.motion.decl.phases[b].name
            self._trace(t, "phase", req, phase=name, index=b)
            self._outbox.append(lambda: self.listener.phase_started(req, b, t))
