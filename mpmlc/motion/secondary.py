"""Secondary motion: additive looping layers (motion.md section 5, paper 3.3).

A layer is a looping footage applied as a delta from its own rest pose:
``q = q_primary * (q_rest^-1 * q_layer(t))^amplitude``.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpmlc.motion import quat

Array = NDArray[np.float64]


def loop_times(t: ArrayLike, start: float, end: float) -> Array:
    """Times wrapped into ``[start, end)``: ``(Q,) -> (Q,)`` (all ``start`` if ``end <= start``).

    >>> loop_times([0.5, 2.5, -0.5, 3.0], 1.0, 3.0).tolist()
    [2.5, 2.5, 1.5, 1.0]
    """
    t = np.asarray(t, dtype=np.float64)
    span = end - start
    if span <= 0.0:
        return np.full(t.shape, float(start))
    out = start + np.mod(t - start, span)
    return np.where(out >= end, start, out)  # mod can round up to span


def apply_layer(primary: ArrayLike, layer: ArrayLike, rest: ArrayLike,
                amplitude: ArrayLike = 1.0) -> Array:
    """Add a layer: ``primary (Q, J, 4), layer (Q, J, 4), rest (J, 4)`` -> ``(Q, J, 4)``.

    ``amplitude`` is a float or ``(Q,)`` (one per frame); the delta's power is taken by
    scaling its rotation vector. Joints where the layer equals its rest (either sign)
    come back unchanged, bit for bit.

    >>> p = quat.exp_map([[[0, 0, 0.5]]]); rest = quat.identity((1,))
    >>> layer = quat.exp_map([[[0, 0, 0.2]]])
    >>> np.round(quat.log_map(apply_layer(p, layer, rest, 0.5))[0, 0, 2], 12)
    np.float64(0.6)
    """
    p = np.asarray(primary, dtype=np.float64)
    lay = np.asarray(layer, dtype=np.float64)
    r = np.asarray(rest, dtype=np.float64)
    a = np.asarray(amplitude, dtype=np.float64)
    if a.ndim == 1:
        a = a[:, None, None]
    delta = quat.multiply(quat.inverse(r)[None], lay)
    scaled = quat.exp_map(quat.log_map(delta) * a)
    out = quat.multiply(p, scaled)
    # np.all over the last axis, written out (a reduction over 4 is slow in numpy)
    eq, opposite = lay == r, lay == -r
    same = (eq[..., 0] & eq[..., 1] & eq[..., 2] & eq[..., 3]) | \
        (opposite[..., 0] & opposite[..., 1] & opposite[..., 2] & opposite[..., 3])
    if same.any():
        np.copyto(out, p, where=same[..., None])
    return out
