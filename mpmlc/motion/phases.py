"""Interruption rules for vital and hold phases (motion.md section 4, paper 3.2.6).

A gesture of ``n >= 3`` phases is interrupted at normalised time ``t_n``. If its phase is
not vital, or it is phase 0 or the last phase, the transition starts now. In a vital
phase the gesture runs on to the end of that phase and of the vital phases right after
it (never into the last phase, which only returns to rest), jumping over the hold phases
of that run (a hold begins and ends in the same pose and velocity, so the jump is C1).
In a vital hold phase time jumps to its end at once.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpmlc.motion.timewarp import PHASE_EPS, phase_of
from mpmlc.records import dataclass

Array = NDArray[np.float64]


@dataclass(frozen=True)
class InterruptionPlan:
    """What an interruption request at ``request_tn`` does to the running gesture.

    start_tn: normalised time at which the transition really starts; skipped: indices of
    the hold phases jumped over; jumps: normalised-time intervals ``(a, b)`` jumped over,
    in order, adjacent ones merged (A's clock goes from ``a`` straight to ``b``);
    delayed: True when the vital rule applied (``start_tn != request_tn``), even if the
    wall-clock delay is 0 (a vital hold jumped over at once).
    """

    request_tn: float
    start_tn: float
    skipped: tuple[int, ...] = ()
    jumps: tuple[tuple[float, float], ...] = ()
    delayed: bool = False


def plan_interruption(tn: float, vital: ArrayLike, hold: ArrayLike) -> InterruptionPlan:
    """Apply the vital/hold rules to a request at ``tn``; ``vital, hold (n,) bool``.

    >>> v = [False, True, True, True, False, False]; h = [False, False, True, False, False, False]
    >>> p = plan_interruption(0.2, v, h)
    >>> p.start_tn == 4 / 6, p.skipped, p.delayed
    (True, (2,), True)
    >>> plan_interruption(0.7, v, h).start_tn
    0.7
    """
    vital_a = np.asarray(vital, dtype=bool).reshape(-1).tolist()
    hold_a = np.asarray(hold, dtype=bool).reshape(-1).tolist()
    n = len(vital_a)
    tn = float(tn)
    if math.isnan(tn):  # np.clip and phase_of's own handling (none is expected)
        m = int(phase_of(np.array([tn]), n)[0])
    else:
        # np.clip's max then min (a -0.0 stays -0.0, as there), then phase_of in floats
        tn = tn if tn >= 0.0 else 0.0
        tn = tn if tn <= 1.0 else 1.0
        m = min(max(math.floor(tn * n + PHASE_EPS), 0), n - 1)
    if m == 0 or m >= n - 1 or not vital_a[m]:
        return InterruptionPlan(request_tn=tn, start_tn=tn)
    skipped: list[int] = []
    jumps: list[tuple[float, float]] = []

    def jump(a: float, b: float) -> None:
        if jumps and jumps[-1][1] == a:
            jumps[-1] = (jumps[-1][0], b)
        else:
            jumps.append((a, b))

    if hold_a[m]:
        skipped.append(m)
        jump(tn, (m + 1) / n)
    last = m
    j = m + 1
    while j < n - 1 and vital_a[j]:
        if hold_a[j]:
            skipped.append(j)
            jump(j / n, (j + 1) / n)
        last = j
        j += 1
    return InterruptionPlan(request_tn=tn, start_tn=(last + 1) / n, skipped=tuple(skipped),
                            jumps=tuple(jumps), delayed=True)
