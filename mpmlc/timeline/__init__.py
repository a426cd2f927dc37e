"""The timeline stage: the reactive schedule of a document (language.md 3, motion.md 4).

`build_timeline(document, libraries, options, sink)` simulates the presentation
(scheduler.py: tasks, priorities, perceptions, sync; body.py: gestures, interruptions,
transitions; speech.py; state.py) and returns a `Timeline`: per animated entity with a
library, contiguous segments covering [0, duration] (`RestSegment`, `GestureSegment`,
`TransitionSegment`, segments.py) and the final state curves; the trace events (sorted
by time, stable) and captions. The same document and events give the same timeline to
the bit. Returns None when an error makes the timeline meaningless (T300-T302, T304).
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import partial
from pathlib import Path
from typing import TYPE_CHECKING

from mpmlc.diagnostics import Sink, codes
from mpmlc.front.model import Document
from mpmlc.library.types import Library
from mpmlc.timeline.types import (
    Caption,
    EntityTrack,
    LazySegments,
    StateCurve,
    Timeline,
    TraceEvent,
)

if TYPE_CHECKING:
    from mpmlc.timeline.options import TimelineOptions

__all__ = [
    "Caption",
    "EntityTrack",
    "StateCurve",
    "Timeline",
    "TraceEvent",
    "build_timeline",
    "check_sync_cycles",
]


def check_sync_cycles(document: Document, sink: Sink) -> bool:
    """T302 for start references that wait on each other; True when there is none."""
    ok = True
    for task in document.tasks:
        ids = {a.id: i for i, a in enumerate(task.actions) if a.id}
        deps: list[list[int]] = []
        for i, a in enumerate(task.actions):
            if a.start is None:
                deps.append(list(range(i)))
            else:
                j = ids.get(a.start.action_id)
                deps.append([j] if j is not None and j != i else [])
        state = [0] * len(deps)  # 0 new, 1 on the stack, 2 done
        for root in range(len(deps)):
            if state[root]:
                continue
            stack = [(root, 0)]
            state[root] = 1
            while stack:
                node, k = stack[-1]
                if k < len(deps[node]):
                    stack[-1] = (node, k + 1)
                    nxt = deps[node][k]
                    if state[nxt] == 1:
                        a = task.actions[node]
                        sink.error(codes.SYNC_CYCLE,
                                   f"in task '{task.name}', the start references of "
                                   "these actions wait on each other: "
                                   + ", ".join(task.actions[s].id or str(s + 1)
                                               for s, _ in stack), a.span)
                        ok = False
                        stack.clear()
                        break
                    if state[nxt] == 0:
                        state[nxt] = 1
                        stack.append((nxt, 0))
                else:
                    state[node] = 2
                    stack.pop()
            if not ok:
                break
    return ok


def build_timeline(document: Document, libraries: Mapping[Path | str, Library],
                   options: TimelineOptions, sink: Sink) -> Timeline | None:
    """Simulate `document` with the outside `options.events`; None on a timeline error.

    `libraries`: by library path, and by entity name for an entity whose library was
    retargeted onto its own model (that one wins: the model is the body)."""
    from mpmlc.speech.synth import Speech
    from mpmlc.timeline.passes import plan

    declared = {p.name for p in document.perceptions}
    bad = False
    for name, when in options.events:
        if name not in declared:
            known = ", ".join(sorted(declared)) or "none"
            sink.error(codes.BAD_EVENT,
                       f"outside event '{name}@{when:g}' names no declared perception",
                       hint=f"declared perceptions: {known}")
            bad = True
    if bad or not check_sync_cycles(document, sink):
        return None
    events = tuple(sorted(options.events, key=lambda e: e[1]))
    speech = Speech.for_document(document, sink, options.speech_library)
    try:
        scheduler, duration = plan(document, libraries, options.max_duration, sink, events,
                                   speech)
    finally:
        speech.close()
    if speech.failures:
        sink.warning(codes.NO_SYNTHESISER, f"eSpeak NG stopped answering during the bake: "
                     f"{speech.failures} utterance(s) are estimated and silent",
                     hint="run again; if it persists, report the text that stops it")
    if scheduler.failed:
        return None
    tracks = []
    for entity in document.entities:
        body = scheduler.bodies.get(entity.name)
        if body is None:
            continue
        curves = scheduler.stores[entity.name].curves()
        make = partial(body.segments, duration, curves)  # a bake asks; simulate does not
        tracks.append(EntityTrack(entity, body.library, LazySegments(make), curves))
    animated = {t.entity.name for t in tracks}
    static = tuple(e for e in document.entities if e.name not in animated)
    voices = [TraceEvent(0.0, v.entity, "voice", None, None,
                         {"voice": v.voice.name, "wpm": v.rate, "pitch": v.voice.pitch,
                          "origin": v.voice.origin, "synthesiser": speech.label})
              for v in speech.voices.values()]
    trace = tuple(voices + sorted(scheduler.events, key=lambda e: e.time))
    captions = tuple(sorted(scheduler.captions, key=lambda c: c.start))
    utterances = tuple(sorted(scheduler.utterances, key=lambda u: (u.start, u.entity)))
    return Timeline(duration, tuple(tracks), trace, captions, static, document.secrets,
                    utterances, speech.label if speech.voices else "")
