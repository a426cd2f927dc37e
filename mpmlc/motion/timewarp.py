"""Phases and time normalisation (motion.md section 3, paper eq. 3-4).

Phase profiles are boundary arrays ``(K, P)`` (one row per sample, ``P = n + 1`` for
``n`` contiguous phases: phase ``m`` spans ``b[m] .. b[m + 1]``). A blended profile is
``(Q, P)``: one per query (frame), because the weights change while a gesture runs.
Normalised time ``t_n`` runs over ``[0, 1]``; phase ``m`` covers ``[m/n, (m+1)/n)``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

# floor(t_n n) is taken with this slack so that t_n = (m+1)/n computed in floating point
# counts as the start of phase m+1, not as the end of phase m.
PHASE_EPS = 1e-12


def blended_boundaries(weights: ArrayLike, boundaries: ArrayLike) -> Array:
    """Blended phase profile ``s_mb, e_mb`` (eq. 3): ``(Q, K), (K, P) -> (Q, P)``.

    Each row is summed on its own, in sample order (`einsum`, not BLAS, whose order for
    one row differs from its order for many), so a query has the same bits whatever else
    is in the call.

    >>> blended_boundaries([[0.5, 0.5]], [[0.0, 1.0, 2.0], [0.0, 2.0, 3.0]]).tolist()
    [[0.0, 1.5, 2.5]]
    """
    result: Array = np.einsum("qk,kp->qp", np.asarray(weights, dtype=np.float64),
                              np.asarray(boundaries, dtype=np.float64))
    return result


def phase_of(tn: ArrayLike, n: int) -> NDArray[np.intp]:
    """Phase index ``floor(t_n n)`` in ``[0, n-1]`` (``t_n == 1 -> n - 1``): ``(Q,) int``.

    >>> phase_of([0.0, 0.34, 0.5, 0.99, 1.0], 3).tolist()
    [0, 1, 1, 2, 2]
    """
    x = np.asarray(tn, dtype=np.float64) * n
    result: NDArray[np.intp] = np.clip(np.floor(x + PHASE_EPS), 0, n - 1).astype(np.intp)
    return result


def _phase_fraction(tn: Array, n: int) -> tuple[NDArray[np.intp], Array]:
    m = phase_of(tn, n)
    f = np.clip(tn * n - m, 0.0, 1.0)
    return m, f


def normalised_from_blended(tb: ArrayLike, blended: ArrayLike) -> Array:
    """Eq. 3: blended time ``t_b (Q,)`` and profile ``(Q, P)`` to ``t_n (Q,)`` in [0, 1].

    ``t_b`` is clamped to the profile; a zero-length phase is passed at once.

    >>> normalised_from_blended([0.0, 0.5, 1.5, 3.0, 9.0], [[0.0, 1.0, 3.0]] * 5).tolist()
    [0.0, 0.25, 0.625, 1.0, 1.0]
    """
    profile = np.asarray(blended, dtype=np.float64)
    n = profile.shape[-1] - 1
    t = np.clip(np.asarray(tb, dtype=np.float64), profile[..., 0], profile[..., -1])
    m = np.clip(np.sum(profile[..., 1:-1] <= t[..., None], axis=-1), 0, n - 1)
    s = np.take_along_axis(profile, m[..., None], axis=-1)[..., 0]
    e = np.take_along_axis(profile, (m + 1)[..., None], axis=-1)[..., 0]
    span = e - s
    f = np.where(span > 0.0, (t - s) / np.where(span > 0.0, span, 1.0), 1.0)
    result: Array = np.clip((m + np.clip(f, 0.0, 1.0)) / n, 0.0, 1.0)
    return result


def blended_from_normalised(tn: ArrayLike, blended: ArrayLike) -> Array:
    """Inverse of eq. 3: ``t_n (Q,)`` and profile ``(Q, P)`` to blended time ``t_b (Q,)``.

    >>> blended_from_normalised([0.25, 0.625, 1.0], [[0.0, 1.0, 3.0]] * 3).tolist()
    [0.5, 1.5, 3.0]
    """
    blended = np.asarray(blended, dtype=np.float64)
    tn = np.asarray(tn, dtype=np.float64)
    m, f = _phase_fraction(tn, blended.shape[-1] - 1)
    s = np.take_along_axis(blended, m[..., None], axis=-1)[..., 0]
    e = np.take_along_axis(blended, (m + 1)[..., None], axis=-1)[..., 0]
    result: Array = s + f * (e - s)
    return result


def local_times(tn: ArrayLike, boundaries: ArrayLike) -> Array:
    """Eq. 4: each sample's own time ``t_i = s_mi + f (e_mi - s_mi)``: ``(Q,), (K, P) -> (Q, K)``.

    ``t_n == 1`` maps to the last boundary.

    >>> local_times([0.0, 0.75, 1.0], [[0.0, 1.0, 2.0], [0.0, 2.0, 4.0]]).tolist()
    [[0.0, 0.0], [1.5, 3.0], [2.0, 4.0]]
    """
    b = np.asarray(boundaries, dtype=np.float64)
    tn = np.asarray(tn, dtype=np.float64)
    m, f = _phase_fraction(tn, b.shape[1] - 1)
    s = b[:, m].T
    e = b[:, m + 1].T
    return s + f[:, None] * (e - s)
