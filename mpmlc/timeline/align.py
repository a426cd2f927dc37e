"""`align="PHASE"`: an aligned gesture begins early enough for PHASE to meet its sync
point (language.md section 3).

The gesture begins earlier by its lead: the blended duration of its phases before PHASE
from rest, or its transition and phases 1 .. PHASE-1 when it enters by one (a running
gesture is simply interrupted). The simulation is deterministic, so the sync point is
known ahead: `passes.plan` simulates in passes; each pass begins every aligned gesture
at the time the previous one found (`hint`), even before the referenced action starts,
and an aligned gesture about to enter by a transition solves its exact begin on the
body's plan (`realign`). An aligned phase that begins more than 1e-6 s off the sync
point (as resolved in that pass) is T303 with the miss in seconds (`check_alignments`).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from mpmlc.diagnostics import codes
from mpmlc.timeline.body import GestureRequest
from mpmlc.timeline.runs import ActionKey, ActionRun
from mpmlc.timeline.sync import ref_time
from mpmlc.timeline.types import TraceEvent
from mpmlc.timeline.verbs import gesture_motion, literals

if TYPE_CHECKING:  # the scheduler calls these with itself; no import at run time
    from mpmlc.timeline.scheduler import Scheduler

REALIGN_STEPS = 60  # bounded root finding for an aligned begin time


def hint(s: Scheduler, a: ActionRun) -> tuple[float, float] | None:
    """(sync point, begin time) planned for an aligned gesture by an earlier pass."""
    if not s.hints or a.hinted or a.cut or not a.action.align or a.verb != "gesture":
        return None
    return s.hints.get(a.key)


def note_sync(a: ActionRun) -> None:
    """Record the sync point of a hinted action once it can be known in this pass."""
    ready, when = ref_time(a)
    if ready and when is not None:
        a.sync_time = when


def realign(s: Scheduler, a: ActionRun, t: float) -> float | None:
    """An aligned gesture about to begin while the body is busy enters by a
    transition, not by phase 0: find the later begin time `b` with
    `b + transition(b) + phases 1..k-1 == sync point` (secant steps on the body's
    current plan), once per action. None: begin now."""
    target = a.align_target
    if target is None or a.realigned or a.verb != "gesture":
        return None
    a.realigned = True
    body, motion = gesture_motion(s, a)
    k = motion.decl.phase_index(a.action.align) if motion is not None and a.action.align \
        else None
    entity = s.doc.entity(a.receiver)
    if body is None or motion is None or entity is None or not k:
        return None
    spec = body.state.adverb_spec(motion, literals(a))
    probe = GestureRequest(motion, spec, None, None, "", "")

    def miss(b: float) -> float | None:
        d = body.entry_duration(probe, b)
        if d is None:
            return None
        prof = motion.blended_boundaries(spec.values_at(b, body.state.curves()))[0]
        return float(b + d + float(prof[k] - prof[1]) - target)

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


def lead_time(s: Scheduler, a: ActionRun, at: float) -> float:
    """How long before the sync point `at` the aligned gesture `a` must begin."""
    body, motion = gesture_motion(s, a)
    entity = s.doc.entity(a.receiver)
    if body is None or motion is None or entity is None or a.action.align is None:
        return 0.0
    k = motion.decl.phase_index(a.action.align)
    if k is None:
        return 0.0
    spec = body.state.adverb_spec(motion, literals(a))
    prof = motion.blended_boundaries(spec.values_at(at, body.state.curves()))[0]
    lead = float(prof[k] - prof[0])
    if k == 0:
        return lead
    # the body may still be busy then: the gesture would enter by a transition
    probe = GestureRequest(motion, spec, None, None, "", "")
    begin = at - lead
    for _ in range(3):
        if begin < s.now:
            break
        duration = body.entry_duration(probe, begin)
        if duration is None:
            break
        new = at - duration - float(prof[k] - prof[1])
        if abs(new - begin) < 1e-9:
            break
        begin = new
    return at - begin


def check_alignments(s: Scheduler) -> None:
    """T303 for each aligned phase that did not begin at its sync point as resolved in
    this pass (a hinted gesture may begin before it is known), put where the phase
    began, in the trace and among the diagnostics."""
    for at_event, at_diag, a, t in reversed(s.align_checks):
        target = a.sync_time if a.sync_time is not None else a.align_target
        assert target is not None
        a.miss = miss = t - target
        if abs(miss) <= 1e-6:
            continue
        when = "late" if miss > 0 else "early"
        motion = a.request.motion.name if a.request is not None else ""
        s.sink.warning(
            codes.ALIGNMENT_MISSED, f"gesture '{motion}' could not align phase "
            f"'{a.action.align}' to {target:.3f} s: it begins at {t:.3f} s, "
            f"{abs(miss):.3f} s {when}", a.action.span,
            hint="give the gesture more room before its sync point")
        s.sink.diagnostics.insert(at_diag, s.sink.diagnostics.pop())
        s.events.insert(at_event, TraceEvent(t, a.receiver, "align-missed",
                                             a.run.task.name, a.label, {"miss": miss}))


def alignment_error(s: Scheduler) -> float:
    """The sum of the aligned phases' misses, seconds."""
    return sum(abs(a.miss) for _, _, a, _ in s.align_checks if a.miss is not None)


def alignments(s: Scheduler) -> dict[ActionKey, tuple[float, float, float]]:
    """Each aligned gesture whose phase began: (sync point, entry, miss), `entry` the
    time the body began moving towards it (phase 0 from rest, or its transition, after
    any vital delay)."""
    out: dict[ActionKey, tuple[float, float, float]] = {}
    for _, _, a, _ in s.align_checks:
        req = a.request
        if a.sync_time is not None and a.miss is not None and req is not None \
                and req.entry_start is not None:
            out[a.key] = (a.sync_time, req.entry_start, a.miss)
    return out
