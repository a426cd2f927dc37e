"""bezier_rotations_at evaluates each de Casteljau level's slerps in one call: bit for bit
the form with one slerp call each (kept here as the reference), both hemisphere modes,
parameters at 0 and 1, nearly equal and opposite controls, broadcast shapes; with a
negative control."""

from __future__ import annotations

import numpy as np
import pytest

from mpmlc.motion import quat
from mpmlc.motion.bezier import bezier_rotations_at


def _one_call_each(qs: list[np.ndarray], s: np.ndarray, shortest: bool) -> np.ndarray:
    def sl(a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return quat.slerp(a, b, s, shortest=shortest)

    a, b, c = sl(qs[0], qs[1]), sl(qs[1], qs[2]), sl(qs[2], qs[3])
    d, e = sl(a, b), sl(b, c)
    return sl(d, e)


@pytest.mark.parametrize("shortest", [False, True])
@pytest.mark.parametrize("count", [1, 40, 5000])  # 5000: slerp's blocked form
def test_batched_levels_are_one_call_each_bit_for_bit(shortest: bool, count: int) -> None:
    rng = np.random.default_rng(count + shortest)
    q0 = quat.normalize(rng.normal(size=(count, 4)))
    qs = [q0]
    for _ in range(3):
        step = quat.exp_map(rng.normal(scale=0.5, size=(count, 3)))
        qs.append(quat.multiply(qs[-1], step))
    qs[2][::5] = qs[1][::5]  # nearly equal neighbours: the normalised lerp
    qs[3][1::7] = -qs[2][1::7]  # opposite signs: the hemisphere choice
    s = rng.uniform(size=count)
    s[::9], s[1::11] = 0.0, 1.0
    got = bezier_rotations_at(*qs, s, shortest=shortest)
    want = _one_call_each(qs, s, shortest)
    assert got.shape == want.shape and got.tobytes() == want.tobytes()


def test_broadcast_controls_and_parameters() -> None:
    rng = np.random.default_rng(3)
    qs = [quat.normalize(rng.normal(size=4)) for _ in range(4)]
    s = np.array([0.0, 0.3, 1.0])
    got = bezier_rotations_at(*qs, s)
    want = _one_call_each(qs, s, True)
    assert got.shape == (3, 4) and got.tobytes() == want.tobytes()
    one = bezier_rotations_at(*qs, 0.25)
    want_one = _one_call_each(qs, np.float64(0.25), True)
    assert one.shape == (4,) and one.tobytes() == want_one.tobytes()


def test_the_reference_sees_a_changed_parameter() -> None:
    """Negative control: one ulp in a parameter shows in the bytes."""
    rng = np.random.default_rng(4)
    qs = [quat.normalize(rng.normal(size=(20, 4))) for _ in range(4)]
    s = rng.uniform(size=20)
    assert bezier_rotations_at(*qs, s).tobytes() != \
        _one_call_each(qs, np.nextafter(s, 2.0), True).tobytes()
