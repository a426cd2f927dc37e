"""Quaternion algebra, vectorised over leading dimensions ``...``.

Quaternions are ``(..., 4)`` float64 arrays in ``(x, y, z, w)`` order (glTF's).
Rotation vectors (``log_map``/``exp_map``, angular velocities) are ``(..., 3)`` and carry
the full rotation angle (``|v|`` radians about ``v / |v|``).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpmlc.motion import quat_blocks

Array = NDArray[np.float64]

_SMALL = 1e-12
# from this many quaternions on, slerp works in cache-sized blocks (quat_blocks.py)
SLERP_BLOCKS_FROM = 4096


def _f(x: ArrayLike) -> Array:
    return np.asarray(x, dtype=np.float64)


def _dot4(a: Array, b: Array) -> Array:
    """``np.sum(a * b, axis=-1, keepdims=True)`` bit for bit (the same additions in the
    same order), without numpy's slow reduction over an axis of length 4."""
    p = a * b  # the four products in one call, then added one after the other
    d = p[..., 0:1] + p[..., 1:2]
    d += p[..., 2:3]
    d += p[..., 3:4]
    return d


def identity(shape: int | tuple[int, ...] = ()) -> Array:
    """Identity quaternions of leading shape ``shape``: ``shape + (4,)`` float64.

    >>> identity((2,)).tolist()
    [[0.0, 0.0, 0.0, 1.0], [0.0, 0.0, 0.0, 1.0]]
    """
    lead = (shape,) if isinstance(shape, int) else tuple(shape)
    out = np.zeros((*lead, 4), dtype=np.float64)
    out[..., 3] = 1.0
    return out


# the Hamilton product's four terms of each output component, in the order written in
# `multiply`: term k multiplies a[_TERM_A[k]] by b[_TERM_B[k, c]] with sign _TERM_SIGN[k, c]
_TERM_A = np.array([3, 0, 1, 2])
_TERM_B = np.array([[0, 1, 2, 3], [3, 2, 1, 0], [2, 3, 0, 1], [1, 0, 3, 2]])
_TERM_SIGN = np.array([[1.0, 1.0, 1.0, 1.0], [1.0, -1.0, 1.0, -1.0],
                       [1.0, 1.0, -1.0, -1.0], [-1.0, 1.0, 1.0, -1.0]])
_SMALL_PRODUCT = 4096  # elements of both inputs: above, the (..., 4, 4) terms cost memory


def multiply(a: ArrayLike, b: ArrayLike) -> Array:
    """Hamilton product ``a * b`` (apply ``b`` first, then ``a``); broadcasting ``(..., 4)``.

    >>> i = np.array([1.0, 0, 0, 0]); j = np.array([0, 1.0, 0, 0])
    >>> multiply(i, j).tolist()  # i j = k
    [0.0, 0.0, 1.0, 0.0]
    """
    a = _f(a)
    b = _f(b)
    if a.size + b.size <= _SMALL_PRODUCT:
        # the timeline's junctions and transitions: four terms at once instead of 16
        # products and 12 sums on strided slices. The same bits: a product of the same
        # two numbers (times +-1, exact), summed left to right as below (x - y is x + -y)
        p = a[..., _TERM_A, None] * (b[..., _TERM_B] * _TERM_SIGN)  # (..., term, out)
        result: Array = ((p[..., 0, :] + p[..., 1, :]) + p[..., 2, :]) + p[..., 3, :]
        return result
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=np.float64)
    out[..., 0] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 1] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 2] = aw * bz + ax * by - ay * bx + az * bw
    out[..., 3] = aw * bw - ax * bx - ay * by - az * bz
    return out


_CONJUGATE = np.array([-1.0, -1.0, -1.0, 1.0])


def inverse(q: ArrayLike) -> Array:
    """Inverse of unit quaternions (the conjugate), ``(..., 4)``.

    >>> inverse([0.0, 0.0, 0.6, 0.8]).tolist()
    [-0.0, -0.0, -0.6, 0.8]
    """
    result: Array = _f(q) * _CONJUGATE
    return result


def normalize(q: ArrayLike, in_place: bool = False) -> Array:
    """Scale quaternions to unit norm, ``(..., 4)``; a zero quaternion becomes identity.
    ``in_place``: the caller gives ``q`` (a float64 array) up, and it is overwritten.

    >>> normalize([0.0, 0.0, 3.0, 4.0]).tolist()
    [0.0, 0.0, 0.6, 0.8]
    """
    q = _f(q)
    if q.size >= 4 * SLERP_BLOCKS_FROM and q.ndim >= 2:
        return quat_blocks.normalize_blocks(
            q, q if in_place and q.flags.c_contiguous and q.flags.writeable
            else np.empty(q.shape))
    norm = np.sqrt(_dot4(q, q))
    bad = norm <= _SMALL
    if not bad.any():
        return q / norm
    return np.where(bad, identity(q.shape[:-1]), q / np.where(bad, 1.0, norm))


def dot(a: ArrayLike, b: ArrayLike) -> Array:
    """4D dot product of quaternions, ``(..., 4), (..., 4) -> (...)``.

    >>> float(dot([0, 0, 0, 1.0], [0, 0, 0, -1.0]))
    -1.0
    """
    result: Array = _dot4(_f(a), _f(b))[..., 0]
    return result


def align_hemisphere(q: ArrayLike, ref: ArrayLike) -> Array:
    """``q`` with sign flipped where ``dot(q, ref) < 0`` (same rotations), ``(..., 4)``.

    >>> align_hemisphere([0, 0, 0, -1.0], [0, 0, 0, 1.0]).tolist()
    [-0.0, -0.0, -0.0, 1.0]
    """
    q = _f(q)
    d = dot(q, ref)
    return np.where((d < 0.0)[..., None], -q, q)


def make_continuous(q: ArrayLike, axis: int = 0, in_place: bool = False) -> Array:
    """Flip signs along ``axis`` so that neighbours have ``dot >= 0`` (glTF output).

    The first element along ``axis`` keeps its sign. Shape ``(..., 4)`` unchanged.
    ``in_place``: the caller gives ``q`` (a float64 array) up, and it is overwritten.

    >>> q = np.array([[0, 0, 0, 1.0], [0, 0, 0.1, -0.99], [0, 0, -0.2, 0.98]])
    >>> make_continuous(q)[:, 3].tolist()
    [1.0, 0.99, 0.98]
    """
    q = _f(q)
    in_place = in_place and q.flags.writeable
    ax = axis % (q.ndim - 1) if q.ndim > 1 else 0
    moved = np.moveaxis(q, ax, 0)
    if moved.shape[0] < 2:
        return q if in_place else q.copy()
    if moved[1:].size >= 4 * SLERP_BLOCKS_FROM:
        d = quat_blocks.dot_blocks(moved[1:], moved[:-1])
    else:
        d = _dot4(moved[1:], moved[:-1])[..., 0]
    # an element is flipped when an odd number of flips precede it: the parity by an xor
    # scan (cheaper than counting); negating is exactly multiplying by -1, bit for bit
    flipped = np.empty(moved.shape[:-1], dtype=bool)
    flipped[0] = False
    np.logical_xor.accumulate(d < 0.0, axis=0, out=flipped[1:])
    out = moved if in_place else moved.copy()
    np.negative(out, out=out, where=flipped[..., None])
    return np.moveaxis(out, 0, ax)


def exp_map(v: ArrayLike) -> Array:
    """Unit quaternion rotating by ``|v|`` radians about ``v / |v|``: ``(..., 3) -> (..., 4)``.

    Robust near 0 (series for ``sin(x/2)/x``).

    >>> np.round(exp_map([0.0, 0.0, np.pi]), 12).tolist()
    [0.0, 0.0, 1.0, 0.0]
    """
    v = _f(v)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    angle = np.sqrt(x * x + y * y + z * z)  # np.linalg.norm's sum, written out (same bits)
    half = 0.5 * angle
    small = angle < 1e-6
    # sin(x/2)/x, with its Taylor series near 0
    if small.any():
        k = np.where(small, 0.5 - angle * angle / 48.0,
                     np.sin(half) / np.where(small, 1.0, angle))
    else:
        k = np.sin(half) / angle
    out = np.empty((*v.shape[:-1], 4), dtype=np.float64)
    np.multiply(v, k[..., None], out=out[..., :3])
    np.cos(half, out=out[..., 3])
    return out


def log_map(q: ArrayLike) -> Array:
    """Rotation vector ``axis * angle`` with angle in ``[0, pi]``: ``(..., 4) -> (..., 3)``.

    Sign-insensitive (``q`` and ``-q`` give the same vector); inverse of ``exp_map``
    for angles up to pi.

    >>> np.round(log_map(exp_map([0.3, -0.2, 0.1])), 12).tolist()
    [0.3, -0.2, 0.1]
    """
    q = _f(q)
    flip = q[..., 3] < 0.0
    if flip.any():
        q = np.where(flip[..., None], -q, q)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    s = np.sqrt(x * x + y * y + z * z)  # np.linalg.norm's sum, written out (same bits)
    angle = 2.0 * np.arctan2(s, w)
    small = s < 1e-9
    # angle / s, with its limit 2 / w (w ~ 1) near the identity
    if small.any():
        k = np.where(small, 2.0 / np.where(w > _SMALL, w, 1.0),
                     angle / np.where(small, 1.0, s))
    else:
        k = angle / s
    result: Array = q[..., :3] * k[..., None]
    return result


def slerp(a: ArrayLike, b: ArrayLike, t: ArrayLike, shortest: bool = True) -> Array:
    """Spherical linear interpolation, broadcasting ``a, b (..., 4)`` with ``t (...)``.

    ``shortest`` (default) takes the short way (``b`` is flipped into ``a``'s hemisphere,
    so ``t = 1`` gives that aligned ``b``); ``shortest=False`` interpolates the given
    signs (a rotation of up to 2 pi), used by transitions whose control points carry a
    meaningful sign. Ends are hit exactly; nearly equal inputs (``sin theta < 1e-6``) fall
    back to a normalised lerp. The choice is made per element: each result depends only on
    its own ``a, b, t``, never on the other elements of the call.

    >>> q = slerp([0, 0, 0, 1.0], exp_map([0, 0, 1.0]), 0.5)
    >>> np.round(log_map(q), 12).tolist()
    [0.0, 0.0, 0.5]
    """
    a = _f(a)
    b = _f(b)
    t = _f(t)[..., None]
    # the largest input's count decides (cheap: the junctions make hundreds of tiny calls;
    # both forms give the same bits)
    if max(a.size >> 2, b.size >> 2, t.size) < SLERP_BLOCKS_FROM:
        return _slerp_small(a, b, t, shortest)
    return quat_blocks.slerp_blocks(a, b, t, shortest,
                                    np.broadcast_shapes(a.shape, b.shape, t.shape))


def _slerp_small(a: Array, b: Array, t: Array, shortest: bool) -> Array:
    """``slerp`` of a few elements (``t`` with its trailing axis), with few numpy calls;
    `quat_blocks.slerp_blocks` does the same operations per element for large calls."""
    # The dot product written out: the same additions in the same order as np.sum over
    # the last axis (bit for bit), without a reduction over an axis of 4 (the hot path
    # of every bake). A flip into a's hemisphere is folded into b's weight: multiplying
    # by -1 is exact, so (w * -1) * b == w * (-b).
    d = _dot4(a, b)
    sign = None
    if shortest:
        negative = d < 0.0
        if negative.any():
            sign = np.where(negative, -1.0, 1.0)
            d = np.abs(d)
    d = np.clip(d, -1.0, 1.0)
    sin_theta = np.sqrt(1.0 - d * d)
    near = sin_theta < 1e-6
    theta = np.arccos(d)
    if near.any():
        # The formula is chosen per element, so that an element's result does not depend
        # on what else is in the call (batching queries together gives the same bits):
        # nearly equal pairs get a normalised lerp; every other element gets exactly the
        # operations of the branch below (weights times 1 / sin_theta, renormalised).
        inv = 1.0 / np.where(near, 1.0, sin_theta)
        wa = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) * inv)
        wb = np.where(near, t, np.sin(t * theta) * inv)
        out = wa * a + (wb if sign is None else wb * sign) * b
        # normalize() for the lerps, the renormalisation for the others: both divide by
        # the same norm, so one division serves all, except that normalize() makes a zero
        # lerp (of opposite inputs, shortest=False) the identity
        norm = np.sqrt(_dot4(out, out))
        zero = near & (norm <= _SMALL)
        if zero.any():
            out = np.where(zero, identity(out.shape[:-1]), out / np.where(zero, 1.0, norm))
        else:
            out = out / norm
    else:
        inv = 1.0 / sin_theta
        wb = np.sin(t * theta) * inv
        out = (np.sin((1.0 - t) * theta) * inv) * a + (wb if sign is None else wb * sign) * b
        # sqrt(1 - d^2) loses digits for nearly equal inputs (1e-11 off unit norm at
        # theta = 2e-3); one renormalisation gives the norm back to the last bit
        out = out / np.sqrt(_dot4(out, out))
    if (t == 0.0).any():
        out = np.where(t == 0.0, a, out)
    if (t == 1.0).any():
        out = np.where(t == 1.0, b if sign is None else b * sign, out)
    return out


def angle_between(a: ArrayLike, b: ArrayLike) -> Array:
    """Rotation angle from ``a`` to ``b`` in ``[0, pi]`` (sign-insensitive), ``(...)``.

    >>> round(float(angle_between([0, 0, 0, 1.0], exp_map([0, 0.5, 0]))), 12)
    0.5
    """
    rel = multiply(inverse(a), b)
    x, y, z = rel[..., 0], rel[..., 1], rel[..., 2]
    s = np.sqrt(x * x + y * y + z * z)  # np.linalg.norm's sum, written out (same bits)
    return 2.0 * np.arctan2(s, np.abs(rel[..., 3]))


def rotate(q: ArrayLike, v: ArrayLike) -> Array:
    """Rotate vectors ``v (..., 3)`` by unit quaternions ``q (..., 4)``: ``(..., 3)``.

    >>> np.round(rotate(exp_map([0, 0, np.pi / 2]), [1.0, 0, 0]), 12).tolist()
    [0.0, 1.0, 0.0]
    """
    q = _f(q)
    v = _f(v)
    u = q[..., :3]
    w = q[..., 3:4]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def angular_velocity(q: ArrayLike, dt: float) -> Array:
    """Local-frame angular velocity of a sampled rotation curve: ``(F, ..., 4) -> (F, ..., 3)``.

    ``q' = q * (omega / 2)``; rad/s. With ``r_i(s) = log_map(q_i^-1 q_{i+s})``, central
    differences inside, second-order one-sided differences at the ends (first order when
    ``F == 2``, zeros when ``F == 1``).

    >>> t = np.arange(5) * 0.1
    >>> q = exp_map(np.outer(t, [0.0, 0.0, 2.0]))
    >>> np.round(angular_velocity(q, 0.1)[:, 2], 9).tolist()
    [2.0, 2.0, 2.0, 2.0, 2.0]
    """
    q = _f(q)
    n = q.shape[0]
    out = np.zeros((*q.shape[:-1], 3), dtype=np.float64)
    if n < 2:
        return out
    if n == 2:
        w = log_map(multiply(inverse(q[0]), q[1])) / dt
        out[0] = w
        out[1] = log_map(multiply(inverse(q[0]), q[1])) / dt
        return out
    inv = inverse(q)
    fwd = log_map(multiply(inv[1:-1], q[2:]))
    bwd = log_map(multiply(inv[1:-1], q[:-2]))
    out[1:-1] = (fwd - bwd) / (2.0 * dt)
    r1 = log_map(multiply(inv[0], q[1]))
    r2 = log_map(multiply(inv[0], q[2]))
    out[0] = (4.0 * r1 - r2) / (2.0 * dt)
    r1 = log_map(multiply(inv[-1], q[-2]))
    r2 = log_map(multiply(inv[-1], q[-3]))
    out[-1] = -(4.0 * r1 - r2) / (2.0 * dt)
    return out


def _axis_angle(axis: str, angle: Array) -> Array:
    idx = "XYZ".index(axis.upper())
    half = 0.5 * angle
    out = np.zeros((*angle.shape, 4), dtype=np.float64)
    out[..., idx] = np.sin(half)
    out[..., 3] = np.cos(half)
    return out


def from_euler(angles: ArrayLike, order: str, degrees: bool = True) -> Array:
    """BVH-style Euler angles to quaternions: ``(..., 3) -> (..., 4)``.

    ``angles[..., k]`` is about axis ``order[k]``; channels apply in the listed order as
    intrinsic rotations: ``q = R(order[0], a0) * R(order[1], a1) * R(order[2], a2)``.

    >>> np.round(from_euler([90.0, 0.0, 0.0], "ZXY"), 12).tolist()
    [0.0, 0.0, 0.707106781187, 0.707106781187]
    """
    a = _f(angles)
    if len(order) != 3 or set(order.upper()) - set("XYZ"):
        raise ValueError(f"bad Euler order {order!r}")
    if degrees:
        a = np.deg2rad(a)
    q = _axis_angle(order[0], a[..., 0])
    q = multiply(q, _axis_angle(order[1], a[..., 1]))
    return multiply(q, _axis_angle(order[2], a[..., 2]))


def to_matrix(q: ArrayLike) -> Array:
    """Rotation matrices of unit quaternions: ``(..., 4) -> (..., 3, 3)`` (acting on columns).

    >>> np.round(to_matrix(exp_map([0, 0, np.pi / 2])), 12).tolist()[0]
    [0.0, -1.0, 0.0]
    """
    q = _f(q)
    x, y, z, w = q[..., 0], q[..., 1], q[..., 2], q[..., 3]
    return np.stack(
        (
            np.stack((1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)), -1),
            np.stack((2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)), -1),
            np.stack((2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)), -1),
        ),
        axis=-2,
    )


def from_matrix(m: ArrayLike) -> Array:
    """Unit quaternions (``w >= 0``) of rotation matrices: ``(..., 3, 3) -> (..., 4)``.

    Shepperd's method: the largest of the four diagonal combinations is the pivot.

    >>> np.round(from_matrix(to_matrix(exp_map([0.1, 0.2, 0.3]))), 12).tolist() == \\
    ...     np.round(exp_map([0.1, 0.2, 0.3]), 12).tolist()
    True
    """
    m = _f(m)
    m00, m11, m22 = m[..., 0, 0], m[..., 1, 1], m[..., 2, 2]
    tr = m00 + m11 + m22
    cand = np.stack(
        (
            # pivot x
            np.stack((1 + m00 - m11 - m22, m[..., 0, 1] + m[..., 1, 0],
                      m[..., 0, 2] + m[..., 2, 0], m[..., 2, 1] - m[..., 1, 2]), -1),
            # pivot y
            np.stack((m[..., 0, 1] + m[..., 1, 0], 1 - m00 + m11 - m22,
                      m[..., 1, 2] + m[..., 2, 1], m[..., 0, 2] - m[..., 2, 0]), -1),
            # pivot z
            np.stack((m[..., 0, 2] + m[..., 2, 0], m[..., 1, 2] + m[..., 2, 1],
                      1 - m00 - m11 + m22, m[..., 1, 0] - m[..., 0, 1]), -1),
            # pivot w
            np.stack((m[..., 2, 1] - m[..., 1, 2], m[..., 0, 2] - m[..., 2, 0],
                      m[..., 1, 0] - m[..., 0, 1], 1 + tr), -1),
        ),
        axis=-2,
    )
    pivot = np.argmax(np.stack((m00, m11, m22, tr), -1), axis=-1)
    q = np.take_along_axis(cand, pivot[..., None, None], axis=-2)[..., 0, :]
    q = normalize(q)
    return np.where((q[..., 3] < 0.0)[..., None], -q, q)
