"""junction_from_poses leaves out the terms of the pose relative to itself (zero) where
that changes no bit: its junctions are those of the form with every term (kept here as
the reference), on random poses, still poses (zeros of either sign) and every scheme."""

from __future__ import annotations

import numpy as np
import pytest

from mpmlc.motion import quat
from mpmlc.motion.transition import Junction, junction_from_poses


def _every_term(r: np.ndarray, p: np.ndarray, h: float, scheme: str) -> Junction:
    c = {"central": 1, "backward": 2, "forward": 0}[scheme]
    q = r[c]
    others = [k for k in range(3) if k != c]
    rel_others = quat.log_map(quat.multiply(quat.inverse(q)[None], r[others]))
    rel = [np.zeros(rel_others.shape[1:])] * 3
    rel[others[0]], rel[others[1]] = rel_others[0], rel_others[1]
    if c == 1:
        w, v = (rel[2] - rel[0]) / (2.0 * h), (p[2] - p[0]) / (2.0 * h)
    elif c == 2:
        w = (3.0 * rel[2] - 4.0 * rel[1] + rel[0]) / (2.0 * h)
        v = (3.0 * p[2] - 4.0 * p[1] + p[0]) / (2.0 * h)
    else:
        w = (-3.0 * rel[0] + 4.0 * rel[1] - rel[2]) / (2.0 * h)
        v = (-3.0 * p[0] + 4.0 * p[1] - p[2]) / (2.0 * h)
    return Junction(q.copy(), w, p[c].copy(), v)


def _poses(rng: np.random.Generator, joints: int, still: bool) -> tuple[np.ndarray, np.ndarray]:
    base = quat.exp_map(rng.normal(size=(joints, 3)))
    steps = [quat.exp_map(rng.normal(scale=0.0 if still else 0.01, size=(joints, 3)))
             for _ in range(3)]
    r = np.stack([quat.multiply(base, s) for s in steps])
    if still:
        r[:, ::2] = r[0, ::2]  # the same rotation at all three times: rel is +-0
        r[:, 1::4] = -r[:, 1::4]
    return r, rng.normal(size=(3, 3))


@pytest.mark.parametrize("scheme", ["central", "backward", "forward"])
def test_junction_is_the_every_term_form_bit_for_bit(scheme: str) -> None:
    rng = np.random.default_rng(11)
    for joints in (1, 5, 52):
        for still in (False, True):
            for _ in range(10):
                r, p = _poses(rng, joints, still)
                got = junction_from_poses(r, p, 1e-4, scheme)
                want = _every_term(r, p, 1e-4, scheme)
                for name in ("rotations", "angular_velocity", "translation", "velocity"):
                    a, b = getattr(got, name), getattr(want, name)
                    assert a.shape == b.shape and a.tobytes() == b.tobytes(), (name, scheme)


def test_the_reference_sees_a_changed_sign_of_zero() -> None:
    """Negative control: the byte comparison tells +0.0 from -0.0."""
    assert np.array([0.0]).tobytes() != np.array([-0.0]).tobytes()
    r, p = _poses(np.random.default_rng(2), 4, True)
    want = _every_term(r, p, 1e-4, "backward")
    assert want.angular_velocity.tobytes() != (-want.angular_velocity).tobytes()
