"""Cubic Bezier curves for vectors and rotations (motion.md section 4, paper 3.2.2/3.2.5).

Vectors by De Casteljau with lerp; rotations by De Casteljau with slerp (Shoemake 1985).
Hermite-style controls turn a junction (value and velocity) into the inner control points.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpmlc.motion import quat

Array = NDArray[np.float64]


def _u_column(u: ArrayLike, ndim: int) -> Array:
    """``u`` reshaped to ``(U,) + (1,) * ndim`` for broadcasting against ``(...)``."""
    u = np.asarray(u, dtype=np.float64).reshape(-1)
    return u.reshape(u.shape + (1,) * ndim)


def bezier_points(p0: ArrayLike, p1: ArrayLike, p2: ArrayLike, p3: ArrayLike,
                  u: ArrayLike) -> Array:
    """Cubic Bezier of vectors by De Casteljau: ``p_k (..., D), u (U,) -> (U, ..., D)``.

    >>> bezier_points([0.0], [1.0], [2.0], [3.0], [0.0, 0.5, 1.0]).tolist()
    [[0.0], [1.5], [3.0]]
    """
    ps = np.broadcast_arrays(*(np.asarray(p, dtype=np.float64) for p in (p0, p1, p2, p3)))
    uu = _u_column(u, ps[0].ndim)

    def lerp(a: Array, b: Array) -> Array:
        return a + uu * (b - a)

    a, b, c = lerp(ps[0], ps[1]), lerp(ps[1], ps[2]), lerp(ps[2], ps[3])
    d, e = lerp(a, b), lerp(b, c)
    out = lerp(d, e)
    # hit the ends exactly
    out = np.where(uu == 0.0, ps[0], out)
    return np.where(uu == 1.0, ps[3], out)


def bezier_rotations(q0: ArrayLike, q1: ArrayLike, q2: ArrayLike, q3: ArrayLike,
                     u: ArrayLike, shortest: bool = True) -> Array:
    """Quaternion Bezier by De Casteljau with slerp: ``q_k (..., 4), u (U,) -> (U, ..., 4)``.

    ``shortest=False`` keeps the control points' signs (see ``quat.slerp``); transitions
    use it so that a junction velocity of more than pi/T rad/s keeps its direction.

    >>> q = [quat.exp_map([0, 0, a]) for a in (0.0, 0.1, 0.2, 0.3)]
    >>> np.round(quat.log_map(bezier_rotations(*q, [0.5]))[0], 12).tolist()
    [0.0, 0.0, 0.15]
    """
    qs = np.broadcast_arrays(*(np.asarray(q, dtype=np.float64) for q in (q0, q1, q2, q3)))
    uu = _u_column(u, qs[0].ndim - 1)
    lead = qs[0][None]

    def sl(a: Array, b: Array) -> Array:
        return quat.slerp(a, b, uu, shortest=shortest)

    a, b, c = sl(lead, qs[1][None]), sl(qs[1][None], qs[2][None]), sl(qs[2][None], qs[3][None])
    d, e = sl(a, b), sl(b, c)
    return sl(d, e)


def bezier_points_at(p0: ArrayLike, p1: ArrayLike, p2: ArrayLike, p3: ArrayLike,
                     s: ArrayLike) -> Array:
    """Cubic Bezier of vectors with a parameter per curve: ``p_k (..., D), s (...) -> (..., D)``.

    Unlike ``bezier_points`` (one parameter list for every curve), ``s`` broadcasts
    against the controls' leading dimensions (one parameter per frame and joint).

    >>> bezier_points_at([[0.0], [0.0]], [[1.0], [1.0]], [[2.0], [2.0]], [[3.0], [3.0]],
    ...                  [0.5, 1.0]).tolist()
    [[1.5], [3.0]]
    """
    ps = [np.asarray(p, dtype=np.float64) for p in (p0, p1, p2, p3)]
    ss = np.asarray(s, dtype=np.float64)[..., None]
    a, b, c = (ps[0] + ss * (ps[1] - ps[0]), ps[1] + ss * (ps[2] - ps[1]),
               ps[2] + ss * (ps[3] - ps[2]))
    d, e = a + ss * (b - a), b + ss * (c - b)
    out = d + ss * (e - d)
    out = np.where(ss == 0.0, ps[0], out)
    return np.where(ss == 1.0, ps[3], out)


def bezier_rotations_at(q0: ArrayLike, q1: ArrayLike, q2: ArrayLike, q3: ArrayLike,
                        s: ArrayLike, shortest: bool = True) -> Array:
    """Quaternion Bezier with a parameter per curve: ``q_k (..., 4), s (...) -> (..., 4)``.

    ``s`` broadcasts against the controls' leading dimensions; see ``bezier_rotations``.

    >>> q = [quat.exp_map([0, 0, a]) for a in (0.0, 0.1, 0.2, 0.3)]
    >>> np.round(quat.log_map(bezier_rotations_at(*q, 1.0)), 12).tolist()
    [0.0, 0.0, 0.3]
    """
    qs = [np.asarray(q, dtype=np.float64) for q in (q0, q1, q2, q3)]
    ss = np.asarray(s, dtype=np.float64)
    lead = np.broadcast_shapes(ss.shape, *(q.shape[:-1] for q in qs))
    p0, p1, p2, p3 = (np.broadcast_to(q, (*lead, 4)) for q in qs)
    ss = np.broadcast_to(ss, lead)
    # de Casteljau, each level's slerps in one call (slerp is per element: the bits of
    # one call a slerp, in a third of the calls)
    abc = quat.slerp(np.stack([p0, p1, p2]), np.stack([p1, p2, p3]), ss[None],
                     shortest=shortest)
    de = quat.slerp(abc[:2], abc[1:], ss[None], shortest=shortest)
    return quat.slerp(de[0], de[1], ss, shortest=shortest)


def hermite_controls_points(p0: ArrayLike, v0: ArrayLike, p1: ArrayLike, v1: ArrayLike,
                            T: float) -> tuple[Array, Array, Array, Array]:
    """Controls of the cubic from ``(p0, v0)`` to ``(p1, v1)`` over ``T`` seconds, ``(..., D)``.

    ``b1 = p0 + v0 T / 3``, ``b2 = p1 - v1 T / 3``: the curve at ``u = t / T`` has
    velocity ``v0`` at the start and ``v1`` at the end.

    >>> [b.tolist() for b in hermite_controls_points([0.0], [3.0], [1.0], [3.0], 1.0)]
    [[0.0], [1.0], [0.0], [1.0]]
    """
    b0 = np.asarray(p0, dtype=np.float64)
    b3 = np.asarray(p1, dtype=np.float64)
    b1 = b0 + np.asarray(v0, dtype=np.float64) * (T / 3.0)
    b2 = b3 - np.asarray(v1, dtype=np.float64) * (T / 3.0)
    return b0, b1, b2, b3


def hermite_controls_rotations(q0: ArrayLike, w0: ArrayLike, q1: ArrayLike, w1: ArrayLike,
                               T: float) -> tuple[Array, Array, Array, Array]:
    """Quaternion controls from ``(q0, w0)`` to ``(q1, w1)`` over ``T`` s: ``(..., 4)``.

    ``w`` are local-frame angular velocities (rad/s, ``(..., 3)``):
    ``b1 = q0 * exp_map(w0 T / 3)``, ``b2 = q1 * exp_map(-w1 T / 3)`` (motion.md's
    ``q exp(omega T / 6)`` with the quaternion exponential).

    >>> b = hermite_controls_rotations(quat.identity(), [0, 0, 3.0], quat.identity(),
    ...                                [0, 0, 0.0], 0.5)
    >>> round(float(quat.angle_between(b[0], b[1])), 12)
    0.5
    """
    b0 = np.asarray(q0, dtype=np.float64)
    b3 = np.asarray(q1, dtype=np.float64)
    b1 = quat.multiply(b0, quat.exp_map(np.asarray(w0, dtype=np.float64) * (T / 3.0)))
    b2 = quat.multiply(b3, quat.exp_map(np.asarray(w1, dtype=np.float64) * (-T / 3.0)))
    return b0, b1, b2, b3
