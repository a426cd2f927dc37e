"""plan_interruption reads its phase in Python floats: the same plan as its array form
(np.clip, then timewarp.phase_of; kept here as the reference), on random times, phase
boundaries m/n and times one ulp and about phase_of's 1e-12 slack off them, the ends,
-0.0 and times outside [0, 1], for several vital and hold patterns."""

from __future__ import annotations

import numpy as np

from mpmlc.motion.phases import InterruptionPlan, plan_interruption
from mpmlc.motion.timewarp import phase_of


def _array_form(tn: float, vital: list[bool], hold: list[bool]) -> InterruptionPlan:
    n = len(vital)
    tn = float(np.clip(tn, 0.0, 1.0))
    m = int(phase_of(np.array([tn]), n)[0])
    if m == 0 or m >= n - 1 or not vital[m]:
        return InterruptionPlan(request_tn=tn, start_tn=tn)
    skipped, jumps = [], []
    if hold[m]:
        skipped.append(m)
        jumps.append((tn, (m + 1) / n))
    last, j = m, m + 1
    while j < n - 1 and vital[j]:
        if hold[j]:
            skipped.append(j)
            if jumps and jumps[-1][1] == j / n:
                jumps[-1] = (jumps[-1][0], (j + 1) / n)
            else:
                jumps.append((j / n, (j + 1) / n))
        last, j = j, j + 1
    return InterruptionPlan(tn, (last + 1) / n, tuple(skipped), tuple(jumps), True)


PATTERNS = [
    ([False, True, True, True, False, False], [False, False, True, False, False, False]),
    ([False, True, False, True, False], [False, True, False, False, False]),
    ([True, True, True], [False, True, False]),
    ([False, True, True, True, True, True, True, False], [False, True, False, True, True,
                                                           False, True, False]),
]


def _times(n: int, rng: np.random.Generator) -> list[float]:
    times = [float(x) for x in rng.uniform(-0.2, 1.2, 200)] + [-0.0, 0.0, 1.0, -1.0, 2.0]
    for m in range(n + 1):
        b = m / n
        times += [b, float(np.nextafter(b, 0.0)), float(np.nextafter(b, 1.0)),
                  b - 1e-12 / n, b - 2e-12 / n]
    return times


def test_the_phase_in_floats_gives_the_array_form_plan() -> None:
    rng = np.random.default_rng(7)
    checked = 0
    for vital, hold in PATTERNS:
        for tn in _times(len(vital), rng):
            plan = plan_interruption(tn, vital, hold)
            want = _array_form(tn, vital, hold)
            assert plan == want, (tn, vital)
            assert str(plan.request_tn) == str(want.request_tn)  # a zero's sign too
            checked += 1
    assert checked == sum(205 + 5 * (len(v) + 1) for v, _ in PATTERNS)


def test_the_reference_sees_another_phase() -> None:
    """Negative control: beyond the slack below a boundary is the phase before, whose
    plan differs (phase 1 is vital, phase 0 is not)."""
    vital, hold = PATTERNS[0]
    inside = plan_interruption(1 / 6 - 1e-9, vital, hold)
    assert not inside.delayed and _array_form(1 / 6, vital, hold).delayed
