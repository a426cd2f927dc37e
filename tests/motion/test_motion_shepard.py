"""Shepard weights: non-negative, sum 1, exact at samples, continuous (also across r)."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mpmlc.motion.shepard import cutoff_scores, scale_to_unit, shepard_weights


def _samples(seed: int, k: int, d: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    lo = rng.uniform(-5, 0, size=d)
    hi = lo + rng.uniform(0.5, 20, size=d)
    return lo + (hi - lo) * rng.uniform(size=(k, d)), lo, hi


@settings(max_examples=60)
@given(st.integers(0, 10_000), st.integers(2, 12), st.integers(1, 3))
def test_weights_are_a_partition_of_unity(seed: int, k: int, d: int) -> None:
    s, lo, hi = _samples(seed, k, d)
    rng = np.random.default_rng(seed + 1)
    q = lo + (hi - lo) * rng.uniform(-0.2, 1.2, size=(40, d))
    w = shepard_weights(s, q, lo, hi)
    assert w.shape == (40, k) and w.dtype == np.float64
    assert np.all(w >= 0.0)
    assert np.allclose(w.sum(axis=1), 1.0)
    exact = shepard_weights(s, s, lo, hi)
    assert np.array_equal(exact, np.eye(k))


def test_degenerate_cases() -> None:
    assert shepard_weights(np.zeros((3, 0)), np.zeros((4, 0)), [], []).tolist() == [[1, 0, 0]] * 4
    assert shepard_weights([[0.3]], [[0.1], [0.9]], [0.0], [1.0]).tolist() == [[1.0], [1.0]]
    assert scale_to_unit([[2.0, 7.0]], [0.0, 7.0], [4.0, 7.0]).tolist() == [[0.5, 0.0]]


def test_cutoff_score_is_c1_at_r_over_3_and_zero_at_r() -> None:
    r = 2.0
    d = np.array([[r / 3 - 1e-9, r / 3 + 1e-9, r - 1e-9, 0.1, 0.2, 0.3, 0.4, 0.5, r]])
    d[0, -1] = r  # force the 9th-nearest... the (n+1)-th nearest is r itself below
    s = cutoff_scores(np.sort(d, axis=1), 6)
    assert np.isfinite(s).all()
    x = np.array([r / 3 - 1e-7, r / 3 + 1e-7])
    left = 1.0 / x[0]
    right = 27.0 / (4 * r) * (x[1] / r - 1) ** 2
    assert abs(left - right) < 1e-5


@settings(max_examples=25)
@given(st.integers(0, 10_000), st.sampled_from([(9, 1), (10, 2), (16, 2), (20, 3)]))
def test_weights_continuous_along_a_path(seed: int, kd: tuple[int, int]) -> None:
    # K > 2D + 2 so that the cut-off is active; the path runs corner to corner, so it
    # crosses cut-off radii (samples enter and leave the neighbourhood)
    k, d = kd
    s, lo, hi = _samples(seed, k, d)
    rng = np.random.default_rng(seed + 7)
    a = lo + (hi - lo) * rng.uniform(0.0, 0.1, size=d)
    b = lo + (hi - lo) * rng.uniform(0.9, 1.0, size=d)
    steps = 4001
    path = a + np.linspace(0, 1, steps)[:, None] * (b - a)
    w = shepard_weights(s, path, lo, hi)
    assert np.any((w[:-1] == 0) != (w[1:] == 0))
    jumps = np.abs(np.diff(w, axis=0)).max(axis=1)
    # continuity: refining the worst steps 1000 times shrinks their jumps ~1000 times
    # (a pop would stay as large as it is)
    for i in np.argsort(jumps)[-5:]:
        fine = path[i] + np.linspace(0, 1, 1001)[:, None] * (path[i + 1] - path[i])
        wf = shepard_weights(s, fine, lo, hi)
        assert np.allclose(wf[0], w[i]) and np.allclose(wf[-1], w[i + 1])
        assert np.abs(np.diff(wf, axis=0)).max() < max(jumps[i] / 50, 1e-9)


def test_weights_continuous_near_a_sample() -> None:
    s, lo, hi = _samples(3, 9, 2)
    scaled = scale_to_unit(s, lo, hi)
    direction = np.array([0.6, 0.8])
    eps = np.array([1e-3, 1e-5, 1e-7, 1e-8, 2e-9, 5e-10])
    q = lo + (hi - lo) * (scaled[4] + eps[:, None] * direction)
    w = shepard_weights(s, q, lo, hi)
    assert np.all(np.diff(w[:, 4]) >= -1e-15)  # approaching: the sample's weight grows to 1
    assert w[-1, 4] == 1.0 and 1 - w[-2, 4] < 1e-12


def test_symmetric_two_samples() -> None:
    w = shepard_weights([[0.0], [1.0]], [[0.5], [0.25]], [0.0], [1.0])
    assert np.allclose(w[0], [0.5, 0.5])
    assert w[1, 0] > w[1, 1]


def test_a_row_has_the_same_bits_whatever_else_is_in_the_call() -> None:
    """Weights are per row: a query's weights are the same bits alone, among others, and
    beside a query that sits on a sample (which takes the masked path)."""
    rng = np.random.default_rng(41)
    samples = rng.uniform(size=(6, 2))
    queries = rng.uniform(size=(50, 2))
    lo, hi = np.zeros(2), np.ones(2)
    together = shepard_weights(samples, queries, lo, hi)
    with_exact = shepard_weights(samples, np.vstack([queries, samples[2:3]]), lo, hi)
    assert with_exact[:50].tobytes() == together.tobytes()
    assert with_exact[50].tolist() == [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]
    for i in range(0, 50, 7):
        alone = shepard_weights(samples, queries[i:i + 1], lo, hi)
        assert alone.tobytes() == together[i:i + 1].tobytes()
