"""Large quaternion calls in cache-sized blocks, with the operations of `quat` per element.

A slerp of a million quaternions through whole-array numpy calls makes a dozen temporaries
of 8 to 32 MB each, and its operations between ``(n, 1)`` weights and ``(n, 4)``
quaternions run numpy's inner loop four elements at a time. Here the work goes block by
block (16,384 quaternions: every temporary stays in the cache) with the components as
contiguous planes. Every element gets exactly the float operations of `quat`'s
whole-array form, in the same order (the dot product ``((x x' + y y') + z z') + w w'``,
the weights, the renormalisation), so the bits are the same
(`tests/motion/test_quat_blocks.py` holds the two forms to each other).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

Array = NDArray[np.float64]

_SMALL = 1e-12  # quat._SMALL: a norm at most this is zero
_NEAR = 1e-6  # sin theta below this: a normalised lerp (quat.slerp)
BLOCK = 16384  # quaternions per block: a (BLOCK, 4) float64 array is 512 KB
_IDENTITY = np.array([0.0, 0.0, 0.0, 1.0])


def _dot(a: Array, b: Array, tmp: Array) -> Array:
    """``quat._dot4`` of ``(n, 4)`` views (any strides) as a contiguous ``(n,)``."""
    d: Array = np.multiply(a[:, 0], b[:, 0])
    for k in (1, 2, 3):
        np.multiply(a[:, k], b[:, k], out=tmp)
        d += tmp
    return d


def _slerp_block(a: Array, b: Array, t: Array, shortest: bool, out: Array) -> None:
    """``quat.slerp`` of ``a, b (n, 4)`` at ``t (n,)`` into ``out (n, 4)``."""
    n = out.shape[0]
    tmp = np.empty(n)
    d = _dot(a, b, tmp)
    negative = None
    if shortest:
        negative = d < 0.0
        if negative.any():
            np.abs(d, out=d)  # the flip is folded into b's weight (multiplying by -1)
        else:
            negative = None
    np.clip(d, -1.0, 1.0, out=d)
    sin_theta = np.multiply(d, d)
    np.subtract(1.0, sin_theta, out=sin_theta)
    np.sqrt(sin_theta, out=sin_theta)
    near = sin_theta < _NEAR
    any_near = bool(near.any())
    theta = np.arccos(d, out=d)
    if any_near:
        sin_theta[near] = 1.0
    inv = np.divide(1.0, sin_theta, out=sin_theta)
    wb = np.multiply(t, theta)
    np.sin(wb, out=wb)
    wb *= inv
    wa = np.subtract(1.0, t)
    wa *= theta
    np.sin(wa, out=wa)
    wa *= inv
    if any_near:  # nearly equal pairs: a lerp, normalised below like the others
        np.copyto(wa, 1.0 - t, where=near)
        np.copyto(wb, t, where=near)
    if negative is not None:
        np.negative(wb, out=wb, where=negative)
    planes = np.empty((4, n))
    for k in range(4):
        np.multiply(wa, a[:, k], out=planes[k])
        np.multiply(wb, b[:, k], out=tmp)
        planes[k] += tmp
    norm = np.multiply(planes[0], planes[0])
    for k in (1, 2, 3):
        np.multiply(planes[k], planes[k], out=tmp)
        norm += tmp
    np.sqrt(norm, out=norm)
    zero = None
    if any_near:  # a zero lerp (opposite inputs, shortest=False) is the identity
        zero = near & (norm <= _SMALL)
        if zero.any():
            norm[zero] = 1.0
        else:
            zero = None
    for k in range(4):
        np.divide(planes[k], norm, out=out[:, k])
    if zero is not None:
        out[zero] = _IDENTITY
    start = t == 0.0
    if start.any():
        out[start] = a[start]
    end = t == 1.0
    if end.any():
        out[end] = b[end] if negative is None else \
            np.where(negative[end][:, None], -b[end], b[end])


def slerp_blocks(a: Array, b: Array, t: Array, shortest: bool,
                 shape: tuple[int, ...]) -> Array:
    """``quat.slerp(a, b, t[..., 0], shortest)`` for ``a, b`` broadcasting to ``shape``
    ``(..., 4)`` and ``t (..., 1)``, block by block."""
    out = np.empty(shape, dtype=np.float64)
    n = out.size // 4
    flat_a = np.broadcast_to(a, shape).reshape(n, 4)  # a view, or a copy when broadcast
    flat_b = np.broadcast_to(b, shape).reshape(n, 4)
    flat_t = np.broadcast_to(t, (*shape[:-1], 1)).reshape(n)
    flat_out = out.reshape(n, 4)
    for s in range(0, n, BLOCK):
        part = slice(s, s + BLOCK)
        _slerp_block(flat_a[part], flat_b[part], flat_t[part], shortest, flat_out[part])
    return out


def _rows(q: Array) -> Array:
    """``q (..., 4)`` as ``(n, 4)`` rows (a view of a contiguous array)."""
    return q.reshape(-1, 4)


def dot_blocks(a: Array, b: Array) -> Array:
    """``quat._dot4(a, b)[..., 0]`` of two ``(..., 4)`` arrays of one shape, block by
    block: ``(...)``."""
    flat_a, flat_b = _rows(a), _rows(b)
    n = flat_a.shape[0]
    out = np.empty(n)
    tmp = np.empty(min(n, BLOCK))
    for s in range(0, n, BLOCK):
        part = slice(s, s + BLOCK)
        out[part] = _dot(flat_a[part], flat_b[part], tmp[:flat_a[part].shape[0]])
    return out.reshape(a.shape[:-1])


def normalize_blocks(q: Array, out: Array) -> Array:
    """``quat.normalize(q)`` into ``out`` (``q`` itself allowed), block by block: each
    quaternion divided by the square root of its ``_dot4``; a norm at most 1e-12 gives
    the identity."""
    flat_q, flat_out = _rows(q), _rows(out)
    n = flat_q.shape[0]
    tmp = np.empty(min(n, BLOCK))
    for s in range(0, n, BLOCK):
        part = slice(s, s + BLOCK)
        block, target = flat_q[part], flat_out[part]
        norm = _dot(block, block, tmp[:block.shape[0]])
        np.sqrt(norm, out=norm)
        bad = norm <= _SMALL
        if bad.any():
            norm[bad] = 1.0
        for k in range(4):
            np.divide(block[:, k], norm, out=target[:, k])
        if bad.any():
            target[bad] = _IDENTITY
    return out


def slerp_keys(keys: Array, i: np.ndarray, u: Array, shortest: bool = True) -> Array:
    """``quat.slerp(keys[i], keys[i + 1], u[..., None])`` for footage ``keys (N, J, 4)``,
    key indices ``i (...)`` and fractions ``u (...)``: ``(..., J, 4)``, block by block,
    each block's two keys gathered just before its slerp (no gathered copies of the
    whole call's keys)."""
    j = keys.shape[1]
    lead = i.shape
    flat_i, flat_u = i.reshape(-1), u.reshape(-1)
    out = np.empty((flat_i.shape[0] * j, 4), dtype=np.float64)
    step = max(1, BLOCK // max(j, 1))
    for s in range(0, flat_i.shape[0], step):
        rows = flat_i[s:s + step]
        a = keys[rows].reshape(-1, 4)
        b = keys[rows + 1].reshape(-1, 4)
        t = np.repeat(flat_u[s:s + step], j)
        _slerp_block(a, b, t, shortest, out[s * j:s * j + a.shape[0]])
    return out.reshape(*lead, j, 4)
