"""glTF samplers: CUBICSPLINE per the spec's Hermite form, STEP, LINEAR; skeletons."""

from __future__ import annotations

import numpy as np

from mpmlc.library.gltf_resample import evaluate_sampler as _evaluate
from mpmlc.library.skeleton import limb_lengths, rest_positions
from mpmlc.motion import quat


def test_cubicspline_matches_the_hermite_closed_form() -> None:
    times = np.array([0.0, 1.0, 3.0])
    v = np.array([[0.0, 0, 0], [1.0, 2, 0], [0.0, 0, 1]])
    a = np.array([[0.0, 0, 0], [0.5, 0, 0], [0.0, 1, 0]])  # in-tangents
    b = np.array([[1.0, 0, 0], [0.0, 0, 2], [0.0, 0, 0]])  # out-tangents
    keys = np.stack([a, v, b], 1).reshape(-1, 3)
    t = np.array([0.0, 0.25, 1.0, 2.0, 3.0, 5.0])
    got = _evaluate(times, keys, "CUBICSPLINE", t, rotation=False)
    # segment 1..3 at t=2: s=0.5, td=2
    s, td = 0.5, 2.0
    expect = ((2 * s**3 - 3 * s**2 + 1) * v[1] + (s**3 - 2 * s**2 + s) * td * b[1]
              + (-2 * s**3 + 3 * s**2) * v[2] + (s**3 - s**2) * td * a[2])
    assert np.allclose(got[3], expect)
    assert np.allclose(got[[0, 2, 4, 5]], v[[0, 1, 2, 2]])  # keys hit, clamped after


def test_cubicspline_rotations_are_normalised() -> None:
    times = np.array([0.0, 1.0])
    q0, q1 = quat.exp_map([0, 0, 0.0]), quat.exp_map([0, 0, 1.0])
    zero = np.zeros(4)
    keys = np.stack([zero, q0, zero, zero, q1, zero])
    got = _evaluate(times, keys, "CUBICSPLINE", np.linspace(0, 1, 11), rotation=True)
    assert np.allclose(np.linalg.norm(got, axis=-1), 1.0)


def test_step_holds_the_previous_key() -> None:
    times = np.array([0.0, 1.0, 2.0])
    keys = np.array([[0.0, 0, 0], [1.0, 1, 1], [2.0, 2, 2]])
    got = _evaluate(times, keys, "STEP", np.array([-1.0, 0.5, 0.999, 1.0, 9.0]), False)
    assert got[:, 0].tolist() == [0.0, 0.0, 0.0, 1.0, 2.0]


def test_linear_rotation_is_slerp() -> None:
    times = np.array([0.0, 2.0])
    keys = quat.exp_map(np.array([[0, 0, 0.0], [0, 0, 1.0]]))
    got = _evaluate(times, keys, "LINEAR", np.array([1.0]), True)
    assert np.allclose(quat.log_map(got)[0], [0, 0, 0.5])


def test_limb_lengths_reach_the_farthest_descendant() -> None:
    parents = np.array([-1, 0, 1, 0])
    translations = np.array([[0, 1.0, 0], [0, 0.5, 0], [0, 0.5, 0], [0.2, 0, 0]])
    rotations = np.tile([0, 0, 0, 1.0], (4, 1))
    positions = rest_positions(parents, translations, rotations)
    lengths = limb_lengths(parents, positions)
    assert np.allclose(lengths, [1.0, 0.5, 0.5, 0.2])
    zero_leaf = limb_lengths(np.array([-1, 0]), np.zeros((2, 3)))
    assert np.allclose(zero_leaf, [0.05, 0.05])
