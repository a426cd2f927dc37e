"""Sample weights in expression space (motion.md section 2, paper eq. 1-2).

Inverse-distance weights with shadowing and Shepard's (1968) smooth local cut-off, after
scaling every adverb to [0, 1] by its min..max. Vectorised over query points (frames).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

Array = NDArray[np.float64]

EXACT_DISTANCE = 1e-9
_CHUNK_ELEMENTS = 1 << 21  # cap on Q*K*K per block of the shadowing computation


def scale_to_unit(points: ArrayLike, lo: ArrayLike, hi: ArrayLike) -> Array:
    """``(p - lo) / (hi - lo)`` per adverb: ``(..., D), (D,), (D,) -> (..., D)``.

    A dimension with ``hi == lo`` maps to 0.

    >>> scale_to_unit([[5.0, 1.0]], [0.0, 1.0], [10.0, 1.0]).tolist()
    [[0.5, 0.0]]
    """
    p = np.asarray(points, dtype=np.float64)
    lo = np.asarray(lo, dtype=np.float64)
    span = np.asarray(hi, dtype=np.float64) - lo
    ok = span != 0.0
    return np.where(ok, (p - lo) / np.where(ok, span, 1.0), 0.0)


def cutoff_scores(d: Array, n: int) -> Array:
    """Shepard's local scores ``s_i`` from distances ``d (Q, K) > 0`` with ``n`` neighbours.

    ``r`` is the distance to the ``(n+1)``-th nearest sample; ``s = 1/d`` for
    ``d <= r/3``, ``27/(4r) (d/r - 1)^2`` up to ``r``, 0 beyond (C1 in ``d``). With
    ``K <= n + 1`` every sample gets ``1/d``.

    >>> cutoff_scores(np.array([[1.0, 2.0, 3.0, 6.0]]), 2).round(6).tolist()
    [[1.0, 0.25, 0.0, 0.0]]
    """
    k = d.shape[-1]
    if k <= n + 1:
        return 1.0 / d
    r = np.partition(d, n, axis=-1)[..., n : n + 1]
    x = d / r
    return np.where(x <= 1.0 / 3.0, 1.0 / d,
                    np.where(x <= 1.0, 27.0 / (4.0 * r) * (x - 1.0) ** 2, 0.0))


def _weights_block(diff: Array, d: Array, n: int) -> Array:
    s = cutoff_scores(d, n)  # (Q, K)
    unit = diff / d[..., None]
    cos = np.einsum("qid,qjd->qij", unit, unit)  # cos of angle D_i P D_j
    k = d.shape[1]
    other = 1.0 - np.eye(k)
    num = np.einsum("qj,qij->qi", s, (1.0 - cos) * other)
    den = np.einsum("qj,ij->qi", s, other)  # sum over j != i (zero scores drop out)
    t = np.where(den > 0.0, num / np.where(den > 0.0, den, 1.0), 0.0)
    w = s * s * (1.0 + t)
    total: Array = np.sum(w, axis=1, keepdims=True)
    return w / total


def shepard_weights(samples: ArrayLike, queries: ArrayLike, lo: ArrayLike,
                    hi: ArrayLike) -> Array:
    """Blend weights of ``K`` samples at ``Q`` query points: ``(K, D), (Q, D) -> (Q, K)``.

    Rows are non-negative and sum to 1; a query within 1e-9 (scaled) of a sample gives
    that sample weight 1 exactly; continuous in the query. ``D == 0`` or ``K == 1``:
    weight 1 on sample 0. Distances after ``scale_to_unit(..., lo, hi)``.

    >>> S = [[0.0], [1.0]]
    >>> shepard_weights(S, [[0.0], [0.5], [0.75]], [0.0], [1.0]).round(6).tolist()
    [[1.0, 0.0], [0.5, 0.5], [0.1, 0.9]]
    """
    samples = np.asarray(samples, dtype=np.float64)
    queries = np.asarray(queries, dtype=np.float64)
    k = samples.shape[0]
    q = queries.shape[0]
    dim = samples.shape[1] if samples.ndim == 2 else 0
    out = np.zeros((q, k), dtype=np.float64)
    if dim == 0 or k == 1:
        out[:, 0] = 1.0
        return out
    sp = scale_to_unit(samples, lo, hi)
    qp = scale_to_unit(queries.reshape(q, dim), lo, hi)
    n = min(k - 1, 2 * dim + 1)
    block = max(1, _CHUNK_ELEMENTS // (k * k))
    for a in range(0, q, block):
        diff = sp[None, :, :] - qp[a : a + block, None, :]  # (B, K, D)
        d = np.linalg.norm(diff, axis=-1)
        nearest = np.argmin(d, axis=1)
        exact = d[np.arange(d.shape[0]), nearest] < EXACT_DISTANCE
        if not exact.any():  # the usual case: every row blended, no rows picked out
            out[a : a + block] = _weights_block(diff, d, n)
            continue
        w = np.zeros_like(d)
        if np.any(~exact):
            w[~exact] = _weights_block(diff[~exact], d[~exact], n)
        w[exact, nearest[exact]] = 1.0
        out[a : a + block] = w
    return out
