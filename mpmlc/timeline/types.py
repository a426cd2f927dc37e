"""The timeline: what each body does when. The currency between timeline and bake.

A `Timeline` holds, per animated entity, contiguous `Segment`s covering
[0, duration] (rest, gesture, transition), state-parameter curves, and the trace events
and captions. A segment evaluates poses at any times inside it, vectorised:
`evaluate(times (Q,) float64) -> (rotations (Q, J, 4) xyzw, root_translation (Q, 3))`,
local joint rotations of the entity's library skeleton. Evaluation depends only on the
times asked for, never on the frame rate, so every client sees the same motion.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Callable, Iterator, Sequence
from dataclasses import field
from functools import cached_property
from typing import TYPE_CHECKING, Any, Protocol, overload

import numpy as np

from mpmlc.front.model import Entity
from mpmlc.library.types import Library
from mpmlc.records import dataclass

if TYPE_CHECKING:  # speech is imported only when something speaks
    from mpmlc.speech.worker import Synthesis


class Segment(Protocol):
    """A stretch of one body's motion, [start, end) in seconds of the presentation."""

    @property
    def start(self) -> float: ...
    @property
    def end(self) -> float: ...
    @property
    def kind(self) -> str:  # "rest" | "gesture" | "transition"
        ...

    def evaluate(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Poses at `times` (Q,) inside [start, end]: ((Q, J, 4), (Q, 3))."""
        ...


@dataclass(frozen=True)
class StateCurve:
    """A state parameter over time: `default` until the first ramp, then smoothstep ramps.

    ramps: (t0, t1, v0, v1) in time order; between ramps the value holds.
    """

    name: str
    default: float
    ramps: tuple[tuple[float, float, float, float], ...] = ()

    @cached_property
    def _starts(self) -> tuple[np.ndarray, bool]:
        """The ramps' start times (R,) and whether they are in order (once per curve)."""
        starts = np.array([r[0] for r in self.ramps])
        starts.flags.writeable = False  # shared by every call
        return starts, bool(np.all(starts[1:] >= starts[:-1]))

    def holds(self, first: float, last: float) -> bool:
        """Whether `values` gives one value, bit for bit, at every time in [first, last]:
        they fall between the end of one ramp (or before the first) and the start of the
        next. (A finished ramp's smoothstep is exactly 1 from its end on; ramps out of
        order are not looked at.)

        >>> c = StateCurve("arousal", 0.0, ((1.0, 3.0, 0.0, 1.0), (5.0, 5.0, 1.0, 0.5)))
        >>> [c.holds(0.0, 0.9), c.holds(0.5, 1.0), c.holds(3.0, 4.9), c.holds(4.0, 5.0),
        ...  c.holds(5.0, 9.0)]
        [True, False, True, False, True]
        """
        if not self.ramps:
            return True
        if not self._starts[1]:  # out of order: not looked at
            return False
        i = bisect.bisect_right(self._start_list, first) - 1
        if i != bisect.bisect_right(self._start_list, last) - 1:
            return False  # a ramp starts in between
        if i < 0:
            return True  # the default, before every ramp
        t0, t1 = self.ramps[i][0], self.ramps[i][1]
        return t1 <= t0 or first >= t1

    def hold_span(self, t: float) -> tuple[bool, float]:
        """Whether the curve holds from `t` on, and until when: ``(True, the next ramp's
        start after t, or inf)``, else ``(False, the end of the ramp under way)`` (ramps
        out of order: ``(False, inf)``, never looked at). What the gesture clock asks to
        integrate a held stretch in closed form.

        >>> c = StateCurve("arousal", 0.0, ((1.0, 3.0, 0.0, 1.0), (5.0, 5.0, 1.0, 0.5)))
        >>> [c.hold_span(t) for t in (0.0, 1.0, 2.0, 3.0, 5.0)]
        [(True, 1.0), (False, 3.0), (False, 3.0), (True, 5.0), (True, inf)]
        """
        if not self.ramps:
            return True, math.inf
        if not self._starts[1]:
            return False, math.inf
        after = bisect.bisect_right(self._start_list, t)
        until = self._start_list[after] if after < len(self.ramps) else math.inf
        if after == 0:
            return True, until
        t0, t1 = self.ramps[after - 1][0], self.ramps[after - 1][1]
        if t1 <= t0 or t >= t1:
            return True, until
        return False, t1

    @cached_property
    def _start_list(self) -> list[float]:
        return [r[0] for r in self.ramps]

    def value_at(self, t: float) -> float:
        """`values` at one time, in Python floats: the same IEEE operations in the same
        order, so the same bits (the timeline asks at one time at every junction, gesture
        start and end; a numpy call costs more than the arithmetic).

        >>> c = StateCurve("arousal", 0.0, ((1.0, 3.0, 0.0, 1.0), (4.0, 4.0, 1.0, 0.5)))
        >>> [c.value_at(t) for t in (0.0, 2.0, 3.5, 4.0)]
        [0.0, 0.5, 1.0, 0.5]
        """
        ramp = None
        if self.ramps and self._starts[1]:
            i = bisect.bisect_right(self._start_list, t) - 1
            ramp = self.ramps[i] if i >= 0 else None
        else:  # out of order: the last ramp in the list begun by t wins, as in `values`
            for r in self.ramps:
                if t >= r[0]:
                    ramp = r
        if ramp is None:
            return self.default
        t0, t1, v0, v1 = ramp
        if t1 <= t0:
            return v1
        u = (t - t0) / (t1 - t0)
        u = 0.0 if u < 0.0 else (1.0 if u > 1.0 else u)  # np.clip's max, then min
        s = u * u * (3.0 - 2.0 * u)
        if math.isfinite(v1 - v0):
            return v0 + (v1 - v0) * s
        return (1.0 - s) * v0 + s * v1

    def values(self, times: np.ndarray) -> np.ndarray:
        """The value at each time, (Q,) float64, vectorised.

        >>> c = StateCurve("arousal", 0.0, ((1.0, 3.0, 0.0, 1.0),))
        >>> c.values(np.array([0.0, 2.0, 5.0])).tolist()
        [0.0, 0.5, 1.0]
        """
        times = np.asarray(times, dtype=np.float64)
        if times.size == 1:  # one time: `value_at`, the same operations on one float
            return np.full(times.shape, self.value_at(float(times.reshape(-1)[0])))
        out = np.full(times.shape, self.default, dtype=np.float64)
        if len(self.ramps) > 1:
            starts, ordered = self._starts
            if ordered:
                # the last ramp begun by each time wins (what the loop below gives): only
                # the ramps that some time falls in are computed, not every ramp at every
                # time (a long presentation has hundreds)
                which = np.searchsorted(starts, times, side="right") - 1
                for i in sorted(set(which[which >= 0].tolist())):  # not np.unique: numpy.ma
                    t0, t1, v0, v1 = self.ramps[i]
                    mask = which == i
                    tm = times[mask]
                    if t1 > t0:
                        u = np.clip((tm - t0) / (t1 - t0), 0.0, 1.0)
                        out[mask] = _between(v0, v1, u * u * (3.0 - 2.0 * u))
                    else:
                        out[mask] = v1
                return out
        for t0, t1, v0, v1 in self.ramps:
            if t1 > t0:
                u = np.clip((times - t0) / (t1 - t0), 0.0, 1.0)
                ramp = _between(v0, v1, u * u * (3.0 - 2.0 * u))
            else:
                ramp = np.full(times.shape, v1)
            out = np.where(times >= t0, ramp, out)
        return out


def _between(v0: float, v1: float, s: np.ndarray) -> np.ndarray:
    """v0 + (v1 - v0) * s; when v1 - v0 overflows (a ramp from -1e308 to 1e308) the same
    value as (1 - s) * v0 + s * v1, which stays finite.

    >>> _between(-1e308, 1e308, np.array([0.0, 0.5, 1.0])).tolist()
    [-1e+308, 0.0, 1e+308]
    """
    if math.isfinite(v1 - v0):
        return v0 + (v1 - v0) * s
    return (1.0 - s) * v0 + s * v1


@dataclass(frozen=True)
class TraceEvent:
    """One line of the trace: JSON-ready (`detail` holds only str/int/float/bool)."""

    time: float
    entity: str
    event: str  # start, end, phase, interrupted, transition, vital-delay, suspended, resumed, ...
    task: str | None = None
    action: str | None = None  # the action's id, else its call text
    detail: dict[str, Any] = field(default_factory=dict)

    def to_json(self) -> dict[str, Any]:
        return {"time": round(self.time, 6), "entity": self.entity, "task": self.task,
                "action": self.action, "event": self.event, **self.detail}


_new = object.__new__


def new_trace_event(time: float, entity: str, event: str, task: str | None,
                    action: str | None, detail: dict[str, Any]) -> TraceEvent:
    """`TraceEvent(...)` with every field, without the frozen dataclass's `__init__`
    (its six object.__setattr__ calls cost three times filling the `__dict__`; a
    10-minute timeline makes 4,934 events). Equal to the ordinary one (test_types)."""
    e = _new(TraceEvent)
    d = e.__dict__
    d["time"], d["entity"], d["event"] = time, entity, event
    d["task"], d["action"], d["detail"] = task, action, detail
    return e


@dataclass(frozen=True)
class Caption:
    """A caption: what `entity` says or writes from `start` to `end`."""

    start: float
    end: float
    entity: str
    text: str
    kind: str  # "speak" | "write"


@dataclass(frozen=True)
class Spoken:
    """One utterance as it was said: by `entity` from `start` to `end` (seconds of the
    presentation; `end` before `start + audio.duration` when an interruption cut it), its
    audio and phonemes (`audio` None when speech was estimated)."""

    entity: str
    start: float
    end: float
    audio: Synthesis | None
    cut: bool = False


class LazySegments(Sequence[Segment]):
    """A body's segments, made when first asked for: `simulate` prints the trace and
    never asks (a 10-minute body has about 600 gestures, each a segment with its clock's
    knots); a bake asks once. A read-only sequence, as the tuple it stands for."""

    def __init__(self, make: Callable[[], tuple[Segment, ...]]) -> None:
        self._make: Callable[[], tuple[Segment, ...]] | None = make
        self._made: tuple[Segment, ...] = ()

    def _all(self) -> tuple[Segment, ...]:
        if self._make is not None:
            self._made, self._make = self._make(), None
        return self._made

    @overload
    def __getitem__(self, i: int) -> Segment: ...
    @overload
    def __getitem__(self, i: slice) -> tuple[Segment, ...]: ...

    def __getitem__(self, i: int | slice) -> Segment | tuple[Segment, ...]:
        return self._all()[i]

    def __len__(self) -> int:
        return len(self._all())

    def __iter__(self) -> Iterator[Segment]:
        return iter(self._all())

    def __repr__(self) -> str:
        return repr(self._all())


@dataclass(frozen=True, eq=False)
class EntityTrack:
    """Everything bake needs for one animated entity (`segments` in time order: a tuple,
    or the body's, made on first use)."""

    entity: Entity
    library: Library
    segments: Sequence[Segment]
    state: dict[str, StateCurve]


@dataclass(frozen=True)
class Timeline:
    """What the timeline stage returns: every animated track, the trace, captions and
    utterances."""

    duration: float
    tracks: tuple[EntityTrack, ...]
    events: tuple[TraceEvent, ...]
    captions: tuple[Caption, ...]
    static_entities: tuple[Entity, ...] = ()
    secrets: frozenset[str] = frozenset()  # the document's: masked in every output
    utterances: tuple[Spoken, ...] = ()  # in time order
    synthesiser: str = ""  # "eSpeak NG 1.51", "estimate", or "" when nobody speaks

    def trace_json(self) -> list[dict[str, Any]]:
        return [e.to_json() for e in self.events]
