"""A gesture's normalised time `t_n` over presentation time (motion.md section 3).

`t_n` is integrated from the gesture's start on a fixed internal grid of `GRID_STEP`
(1/240 s) that is anchored at the gesture's start and independent of the bake fps:
within step `k` (from `anchor + k h` to `anchor + (k + 1) h`) the phase rates
`1 / (n (e_mb - s_mb))` are those of the blended profile at the step's *start*, so a
state ramp that begins at `t` never changes a step that began before `t` (what was
already emitted stays true). Every grid point, every phase crossing (found exactly
inside its step) and every jump (a skipped hold) is a knot; between knots `t_n` is
linear, which is exact for piecewise-constant rates. Evaluating `t_n` interpolates the
knots, so the phase times in the trace, the body's schedule and the baked poses agree
to the bit, whatever the fps. A jump is two knots at the same time; at that time the
value after the jump is taken.

Where the profile holds (no adverb bound to a state, or every bound state between its
ramps: `Profile.held`), every step has the same rates, so `t_n` is linear within each
phase and the stretch is integrated in closed form: a knot at each crossing and one
where the stretch ends (the first grid point at or after the next ramp's start, from
which the grid takes over). This is the grid's result without its rounding (which adds
each step's increment, about 1e-16 per step), and needs a few Python floats per phase
instead of a knot per step.
"""

from __future__ import annotations

import bisect
import math
from typing import Protocol

import numpy as np

GRID_STEP = 1.0 / 240.0
_CHUNK = 1024  # at most this many grid steps' profiles are computed at once


class Profile(Protocol):
    """A gesture's blended phase boundaries over time (timeline/poses.GestureProfile)."""

    def __call__(self, grid: np.ndarray) -> np.ndarray:
        """Grid times (S,) -> blended boundaries (S, P)."""
        ...

    def held(self, t: float) -> tuple[list[float] | None, float]:
        """``(phase lengths (n,), until)`` when the profile is one from `t` until
        `until`; ``(None, when)`` when it changes at `t`, until at least `when`."""
        ...

    def longest(self, first: int, stop: int) -> float:
        """An upper bound on the time from boundary `first` to boundary `stop` under any
        weights (the longest sample's: a blend's boundaries are a convex combination)."""
        ...


def interpolate_knots(kt: np.ndarray, kv: np.ndarray, times: np.ndarray) -> np.ndarray:
    """Piecewise-linear `t_n` through knots `(kt, kv)` at `times (Q,)`; at a jump (two
    knots at one time) the value after it; clamped outside the knots.

    >>> interpolate_knots(np.array([0.0, 1.0, 1.0, 2.0]), np.array([0.0, 0.2, 0.6, 1.0]),
    ...                   np.array([-1.0, 0.5, 1.0, 1.5, 3.0])).tolist()
    [0.0, 0.1, 0.6, 0.8, 1.0]
    """
    times = np.asarray(times, dtype=np.float64).reshape(-1)
    if kt.shape[0] == 1:
        return np.full(times.shape, kv[0])
    i = np.clip(np.searchsorted(kt, times, side="right") - 1, 0, kt.shape[0] - 2)
    t0, t1 = kt[i], kt[i + 1]
    dt = t1 - t0
    f = np.where(dt > 0.0, (times - t0) / np.where(dt > 0.0, dt, 1.0), 1.0)
    out = kv[i] + np.clip(f, 0.0, 1.0) * (kv[i + 1] - kv[i])
    out = np.where(times >= kt[-1], kv[-1], out)
    result: np.ndarray = np.where(times < kt[0], kv[0], out)
    return result


class Clock:
    """Knots `(time, t_n)` of one gesture, with the time at which each boundary is crossed.

    `crossings[b]` is the time phase `b` begins (`b == n`: the gesture's end);
    `jumped` holds the phases skipped by a jump (their `phase` event is not emitted).
    """

    def __init__(self, anchor: float, n: int, tn0: float, first_boundary: int) -> None:
        self.anchor = anchor
        self.n = n
        self.times: list[float] = [anchor]
        self.tns: list[float] = [tn0]
        self.phases: list[int] = [first_boundary]  # the phase in which each knot lies
        self.crossings: dict[int, float] = {first_boundary: anchor}
        self.jumped: set[int] = set()
        self._arrays: tuple[np.ndarray, np.ndarray] | None = None

    # -- evaluation -------------------------------------------------------------------
    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The knots as arrays, read-only (made anew after the knots change, so a
        segment may keep them as they are)."""
        if self._arrays is None:
            kt = np.array(self.times, dtype=np.float64)
            kv = np.array(self.tns, dtype=np.float64)
            kt.setflags(write=False)
            kv.setflags(write=False)
            self._arrays = (kt, kv)
        return self._arrays

    def tn_one(self, t: float) -> float:
        """`t_n` at one time: `interpolate_knots`' operations in Python floats on the knot
        lists, so the same bits (the body asks at one time at every interruption and
        gesture end)."""
        kt, kv = self.times, self.tns
        if len(kt) == 1 or t >= kt[-1]:
            return kv[-1]
        if t < kt[0]:
            return kv[0]
        i = min(max(bisect.bisect_right(kt, t) - 1, 0), len(kt) - 2)
        t0, t1 = kt[i], kt[i + 1]
        dt = t1 - t0
        f = (t - t0) / dt if dt > 0.0 else 1.0
        f = 0.0 if f < 0.0 else (1.0 if f > 1.0 else f)
        return kv[i] + f * (kv[i + 1] - kv[i])

    # -- integration ------------------------------------------------------------------
    def _truncate(self, t: float) -> None:
        """Keep the knots at or before `t` (and the crossings they imply)."""
        # the knots' times never decrease: bisect_right is searchsorted(side="right"),
        # without making an array of the list (hundreds of knots during a ramp)
        keep = max(bisect.bisect_right(self.times, t), 1)
        del self.times[keep:], self.tns[keep:], self.phases[keep:]
        last = self.times[-1]
        self.crossings = {b: c for b, c in self.crossings.items() if c <= last}
        self.jumped = {p for p in self.jumped if self.crossings.get(p + 1, math.inf) <= last}
        self._arrays = None

    def _enter(self, t: float, m: int) -> float:
        """Phase `m` begins at `t`: its knot and its crossing time; returns its t_n."""
        tn = m / self.n
        self._knot(t, tn, m)
        self.crossings[m] = t
        return tn

    def _knot(self, t: float, tn: float, m: int) -> None:
        self.times.append(t)
        self.tns.append(tn)
        self.phases.append(m)

    def _advance(self, lengths: np.ndarray, g_next: np.ndarray, t: float, tn: float, m: int,
                 jump_now: tuple[float, int] | None, limit: float) -> int:
        """The plain steps from step `k` on, at once: each ends on its grid point in phase
        `m` (no crossing, no forced jump, not past `limit`), with exactly the arithmetic
        of the step-by-step loop in `integrate` (the same operations in the same order:
        `np.cumsum` adds one after the other). `lengths`: phase `m`'s blended length in
        the steps from `k` to the end of the cached chunk, `g_next` the ends of those
        steps (`anchor + (k + 1) h`, ...). Appends their knots and returns how many steps
        were taken (0: the next step needs the loop)."""
        n = self.n
        count = lengths.shape[0]
        positive = lengths > 0.0
        if count < 2 or not positive.all():
            count = int(np.argmin(positive)) if count >= 2 else 0
            if count < 2:
                return 0
            lengths = lengths[:count]
        g_next = g_next[:count]
        starts = np.empty(count)
        starts[0] = t
        starts[1:] = g_next[:-1]
        tns = np.empty(count + 1)
        tns[0] = tn
        np.divide(g_next - starts, n * lengths, out=tns[1:])  # each step's increment
        np.cumsum(tns, out=tns)
        plain = starts + ((m + 1) / n - tns[:-1]) * n * lengths > g_next  # no crossing
        if jump_now is not None:
            plain &= ~(jump_now[0] < g_next)
        if starts[-1] > limit:  # (starts increase)
            plain &= starts <= limit
        ahead = count if plain.all() else int(plain.argmin())
        if ahead == 0:
            return 0
        self.times.extend(g_next[:ahead].tolist())
        self.tns.extend(tns[1:ahead + 1].tolist())
        self.phases.extend([m] * ahead)
        return ahead

    def _held_run(self, lengths: list[float], end: float, t: float, tn: float, m: int,
                  stop: int, skip: frozenset[int], jump_now: tuple[float, int] | None,
                  limit: float) -> tuple[float, float, int, tuple[float, int] | None]:
        """From `(t, tn, m)` with the same phase `lengths` in every step up to the grid
        point `end`: each crossing (skipping, forced jumps) as the step loop of
        `integrate` takes it within a step, then a knot at `end` if it is reached.
        Returns the new `(t, tn, m, jump_now)`."""
        n = self.n
        while m < stop and t <= limit:
            length = lengths[m]
            need = ((m + 1) / n - tn) * n * length if length > 0.0 else 0.0
            forced = jump_now is not None and jump_now[0] < end
            bound = max(jump_now[0], t) if forced and jump_now is not None else end
            if t + need <= bound:
                t = t + need
                m += 1
                tn = self._enter(t, m)
                if m < stop and m in skip:
                    self.jumped.add(m)
                    m += 1
                    tn = self._enter(t, m)
                continue
            tn = tn + (bound - t) / (n * length)
            t = bound
            self._knot(t, tn, m)
            if not forced or jump_now is None:
                break  # at `end`: the grid goes on from here
            for p in range(m, jump_now[1]):
                self.jumped.add(p)
            m = jump_now[1]
            tn = self._enter(t, m)
            jump_now = None
        return t, tn, m, jump_now

    def _grid_point_from(self, t: float) -> tuple[int, float]:
        """The first grid point at or after `t`: its index and time."""
        h = GRID_STEP
        k = math.floor((t - self.anchor) / h)
        while self.anchor + k * h < t:
            k += 1
        while k > 0 and self.anchor + (k - 1) * h >= t:
            k -= 1
        return k, self.anchor + k * h

    def integrate(self, since: float, profile: Profile, stop: int, skip: frozenset[int],
                  jump_now: tuple[float, int] | None, limit: float) -> None:
        """(Re)compute the knots after `since` up to boundary `stop`.

        `skip`: hold phases that are jumped over when reached (a crossing into phase `p`
        in `skip` goes straight to phase `p + 1`); `jump_now = (time, boundary)`: a
        forced jump at `time` (an interruption inside a vital hold); `limit`: stop
        integrating past this time (the caller refuses such a timeline).
        """
        self._truncate(since)
        n, h = self.n, GRID_STEP
        t, tn, m = self.times[-1], self.tns[-1], self.phases[-1]
        k = math.floor((t - self.anchor) / h + 1e-7)
        cache_k = -1
        cache: np.ndarray | None = None
        ends = np.zeros(0)
        ramp_until = -math.inf  # the profile changes (a ramp) until at least this time
        while m < stop and t <= limit:
            g_next = self.anchor + (k + 1) * h
            if g_next <= t:
                k += 1
                continue
            g = self.anchor + k * h
            if g >= ramp_until:
                lengths, until = profile.held(g)
                if lengths is None:
                    ramp_until = until
                else:
                    end_k, end = ((0, math.inf) if until == math.inf
                                  else self._grid_point_from(until))
                    t, tn, m, jump_now = self._held_run(lengths, end, t, tn, m, stop, skip,
                                                        jump_now, limit)
                    if t == end:  # the grid goes on from `end` (what held() then says)
                        k = end_k
                    continue
            if cache is None or not (cache_k <= k < cache_k + cache.shape[1]):
                cache_k = k
                # the steps that begin before the ramp's end (from there the profile may
                # hold: held() decides) and that the gesture can still need before `stop`
                size = _CHUNK
                if ramp_until < math.inf:
                    size = min(size, math.ceil((ramp_until - g) / h))
                size = max(1, min(size, math.ceil((profile.longest(m, stop) + t - g) / h) + 1))
                steps = k + np.arange(size + 1, dtype=np.float64)
                grid = self.anchor + steps[:-1] * h
                # (n, CHUNK): each phase's blended lengths contiguous, for _advance
                cache = np.ascontiguousarray(np.diff(profile(grid), axis=1).T)
                ends = self.anchor + steps[1:] * h  # each step's end, anchor + (k + 1) h
            ahead = self._advance(cache[m, k - cache_k:], ends[k - cache_k:], t, tn, m,
                                  jump_now, limit)
            if ahead:
                k += ahead
                t, tn = self.times[-1], self.tns[-1]
                continue
            span = cache[:, k - cache_k]
            while True:
                limit_t = g_next
                forced = jump_now is not None and jump_now[0] < g_next
                if forced:
                    assert jump_now is not None
                    limit_t = max(jump_now[0], t)
                length = float(span[m])
                need = ((m + 1) / n - tn) * n * length if length > 0.0 else 0.0
                if t + need <= limit_t:
                    t = t + need
                    m += 1
                    tn = self._enter(t, m)
                    if m >= stop:
                        break
                    if m in skip:
                        self.jumped.add(m)
                        m += 1
                        tn = self._enter(t, m)
                        if m >= stop:
                            break
                    continue
                tn = tn + (limit_t - t) / (n * length)
                t = limit_t
                self._knot(t, tn, m)
                if forced:
                    assert jump_now is not None
                    for p in range(m, jump_now[1]):
                        self.jumped.add(p)
                    m = jump_now[1]
                    tn = self._enter(t, m)
                    jump_now = None
                    if m >= stop:
                        break
                    continue
                break
            k += 1
        self._arrays = None
