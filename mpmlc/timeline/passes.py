"""Simulation in passes, so that aligned gestures can begin before their sync point is
known (align.py): each pass begins them where the previous pass found they should.

Passes stop at a fixed point (1e-9 s) or after MAX_PASSES; the best pass is kept.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

from mpmlc.diagnostics import Sink
from mpmlc.front.model import Document
from mpmlc.library.types import Library
from mpmlc.timeline.align import alignment_error, alignments
from mpmlc.timeline.runs import ActionKey
from mpmlc.timeline.scheduler import Hints, Scheduler

MAX_PASSES = 8
CONVERGED = 1e-9
Found = dict[ActionKey, tuple[float, float, float]]  # (sync point, entry, miss)


def _next_hints(found: Found, old: Hints, before: Found) -> Hints:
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


def _same_hints(a: Hints, b: Hints) -> bool:
    return a.keys() == b.keys() and all(
        abs(a[k][0] - b[k][0]) <= CONVERGED and abs(a[k][1] - b[k][1]) <= CONVERGED for k in a)


def plan(document: Document, libraries: Mapping[Path | str, Library], max_duration: float,
         sink: Sink, events: tuple[tuple[str, float], ...]) -> tuple[Scheduler, float]:
    """Simulate in passes (at most MAX_PASSES) so that aligned gestures can begin before
    their sync point is known: each pass begins them at the times the previous pass
    found (`next_hints`), until those times are a fixed point (to CONVERGED s) or every
    aligned phase lands. The best pass (least total miss, the earliest on a tie) is kept;
    its diagnostics go to `sink`. Deterministic: every pass is."""
    hints: Hints = {}
    before: Found = {}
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
        error = alignment_error(scheduler)
        if error < best_error:
            best, best_error = (scheduler, duration, own), error
        found = alignments(scheduler)
        new = _next_hints(found, hints, before)
        if error <= CONVERGED or _same_hints(new, hints):
            break
        hints, before = new, found
    assert best is not None
    sink.extend(best[2].diagnostics)
    return best[0], best[1]
