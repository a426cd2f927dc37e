"""Footage curves sampled at many times at once (motion.md section 1).

LINEAR keys: slerp for rotations, lerp for translations; times outside the footage clamp
to its ends. One ``numpy.searchsorted`` per call, no loop per frame.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpmlc.motion import quat, quat_blocks

Array = NDArray[np.float64]


def segment_positions(times: ArrayLike, t: ArrayLike) -> tuple[NDArray[np.intp], Array]:
    """Key segment index and fraction for each query: ``times (F,), t (Q,) -> ((Q,), (Q,))``.

    ``i`` in ``[0, F-2]`` (0 when ``F == 1``), ``u`` in ``[0, 1]``; ``t`` is clamped to
    ``[times[0], times[-1]]``; a zero-length segment gives ``u = 0``.

    >>> i, u = segment_positions([0.0, 1.0, 3.0], [-1.0, 0.5, 2.0, 3.0, 9.0])
    >>> i.tolist(), u.tolist()
    ([0, 0, 1, 1, 1], [0.0, 0.5, 0.5, 1.0, 1.0])
    """
    times = np.asarray(times, dtype=np.float64)
    tq: Array = np.clip(np.asarray(t, dtype=np.float64), times[0], times[-1])
    f = times.shape[0]
    if f < 2:
        return np.zeros(tq.shape, dtype=np.intp), np.zeros(tq.shape, dtype=np.float64)
    i = np.clip(np.searchsorted(times, tq, side="right") - 1, 0, f - 2)
    t0 = times[i]
    span = times[i + 1] - t0
    u = np.where(span > 0.0, (tq - t0) / np.where(span > 0.0, span, 1.0), 0.0)
    return i, np.clip(u, 0.0, 1.0)


def sample_rotations(times: ArrayLike, rotations: ArrayLike, t: ArrayLike) -> Array:
    """Piecewise slerp between keys: ``times (F,), rotations (F, J, 4), t (Q,) -> (Q, J, 4)``.

    Any trailing shape works in place of ``J`` (``(F, ..., 4) -> (Q, ..., 4)``).

    >>> r = quat.exp_map([[[0, 0, 0.0]], [[0, 0, 1.0]]])
    >>> np.round(quat.log_map(sample_rotations([0.0, 2.0], r, [1.0, 5.0]))[:, 0, 2], 12).tolist()
    [0.5, 1.0]
    """
    rotations = np.asarray(rotations, dtype=np.float64)
    i, u = segment_positions(times, t)
    if rotations.shape[0] < 2:
        return np.broadcast_to(rotations[0], u.shape + rotations.shape[1:]).copy()
    if rotations.ndim == 3:
        return sampled_slerp(rotations, i, u)
    u = u.reshape(u.shape + (1,) * (rotations.ndim - 2))
    return quat.slerp(rotations[i], rotations[i + 1], u)


def sampled_slerp(keys: Array, i: NDArray[np.intp], u: Array) -> Array:
    """``quat.slerp(keys[i], keys[i + 1], u[..., None])``: keys ``(F, J, 4)``, key
    indices and fractions ``(...)`` -> ``(..., J, 4)``. A large call gathers the keys
    block by block (`quat_blocks.slerp_keys`: the same bits, no gathered copies)."""
    if i.size * keys.shape[1] >= quat.SLERP_BLOCKS_FROM:
        return quat_blocks.slerp_keys(keys, i, u)
    return quat.slerp(keys[i], keys[i + 1], u[..., None])


def sample_translations(times: ArrayLike, values: ArrayLike, t: ArrayLike) -> Array:
    """Piecewise linear, clamped: ``times (F,), values (F, ..., 3), t (Q,) -> (Q, ..., 3)``.

    >>> sample_translations([0.0, 2.0], [[0, 0, 0.0], [2.0, 0, 0]], [1.0, -1.0]).tolist()
    [[1.0, 0.0, 0.0], [0.0, 0.0, 0.0]]
    """
    values = np.asarray(values, dtype=np.float64)
    i, u = segment_positions(times, t)
    if values.shape[0] < 2:
        return np.broadcast_to(values[0], u.shape + values.shape[1:]).copy()
    u = u.reshape(u.shape + (1,) * (values.ndim - 1))
    result: Array = (1.0 - u) * values[i] + u * values[i + 1]  # exact at both keys
    return result
