"""Time normalisation (eq. 3-4). The gesture clock's integration (timeline/clock.py) is checked
through the timeline: phase events where the baked clock crosses each phase."""

from __future__ import annotations

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mpmlc.motion import timewarp as tw


def _profiles(seed: int, k: int, n: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return np.cumsum(np.concatenate([rng.uniform(0, 0.5, (k, 1)),
                                     rng.uniform(0.1, 1.0, (k, n))], axis=1), axis=1)


@settings(max_examples=40)
@given(st.integers(0, 10_000), st.integers(1, 4), st.integers(3, 7))
def test_normalised_and_blended_time_are_inverse(seed: int, k: int, n: int) -> None:
    """Eq. 3 and its inverse, on each sample's own profile (weights one-hot)."""
    b = _profiles(seed, k, n)
    for s in range(k):
        w = np.zeros((1, k))
        w[0, s] = 1.0
        blended = np.repeat(tw.blended_boundaries(w, b), 50, axis=0)
        tn = np.linspace(0.0, 1.0, 50)
        tb = tw.blended_from_normalised(tn, blended)
        assert np.allclose(tw.normalised_from_blended(tb, blended), tn, atol=1e-12)
        # each phase boundary of the sample is where t_n crosses m / n
        assert np.allclose(tw.blended_from_normalised(np.arange(n + 1) / n,
                                                      np.repeat(b[s:s + 1], n + 1, 0)), b[s])


def test_local_times_and_phase_of() -> None:
    b = np.array([[0.0, 1.0, 2.0, 3.0], [0.0, 2.0, 4.0, 6.0]])
    n = 3
    tn = np.array([0.0, 1 / 3, 2 / 3, 0.5, 1.0])
    assert tw.phase_of(tn, n).tolist() == [0, 1, 2, 1, 2]
    assert tw.local_times(tn, b).tolist() == [[0.0, 0.0], [1.0, 2.0], [2.0, 4.0],
                                              [1.5, 3.0], [3.0, 6.0]]
    # every (m+1)/n computed in floating point is the start of phase m+1
    for nn in range(3, 40):
        m = np.arange(1, nn)
        assert tw.phase_of(m / nn, nn).tolist() == m.tolist()
