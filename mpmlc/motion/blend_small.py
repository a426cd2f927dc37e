"""`evaluate_blend` for a few queries: the timeline's junctions and entries (3 poses).

A junction blends three poses of 27 to 52 joints, and numpy's cost per call, not the
arithmetic, is what it pays: `evaluate_blend` made about 60 array calls of a few
hundred numbers each. Here the per-query arithmetic (eq. 4's local times, each key
segment and fraction) is done in Python floats, and the per-joint arithmetic in one
gather and a dozen array calls, with the slerp's per-segment constants (the key pair's
angle, ``1 / sin``, the hemisphere sign) taken from a table made once per footage.
Every number comes from the same IEEE operations, in the same order, as in
`evaluate_blend`, `timewarp.local_times`, `sampling.segment_positions` and
`quat.slerp`: the same bits (tests/motion/test_blend_small.py holds it to them).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from mpmlc.motion import quat
from mpmlc.motion.timewarp import PHASE_EPS

if TYPE_CHECKING:
    from mpmlc.motion.blend import _Stacked

Array = NDArray[np.float64]

MAX_QUERIES = 8  # above, the array form's calls are shared by enough numbers to pay


class KeyTable:
    """Each key segment of stacked footage ``(N, J, 4)``, for the slerp at any fraction:
    ``pairs (N - 1, J, 13)`` holds the two keys (8 numbers), the angle between them,
    ``1 / sin`` of it, that times the hemisphere sign, the sign, and 1.0 where the keys
    are nearly equal (``sin theta < 1e-6``: a normalised lerp), else 0.0
    (``quat._slerp_small``'s ``theta``, ``inv``, ``sign`` and ``near``, computed once);
    ``near (N - 1,)`` the segments with such a joint."""

    def __init__(self, keys: Array) -> None:
        a, b = keys[:-1], keys[1:]
        d = quat._dot4(a, b)
        sign = np.where(d < 0.0, -1.0, 1.0)
        d = np.clip(np.abs(d), -1.0, 1.0)
        sin_theta = np.sqrt(1.0 - d * d)
        near = sin_theta < 1e-6
        inv = 1.0 / np.where(near, 1.0, sin_theta)
        # one gather a query: the keys, the constants, the sign, and 1.0 where near
        self.pairs = np.concatenate([a, b, np.arccos(d), inv, inv * sign, sign,
                                     near.astype(np.float64)], axis=-1)
        self.near: list[bool] = np.any(near, axis=(1, 2)).tolist()


def local_times(tn: list[float], rows: list[list[float]]) -> list[list[float]]:
    """`timewarp.local_times` in floats: ``tn (Q,)``, boundaries ``(K', P)`` -> ``(Q, K')``."""
    n = len(rows[0]) - 1
    out = []
    for t in tn:
        x = t * n
        m = min(max(math.floor(x + PHASE_EPS), 0), n - 1)
        f = min(max(x - m, 0.0), 1.0)
        out.append([r[m] + f * (r[m + 1] - r[m]) for r in rows])
    return out


def segment(times: list[float], t: float) -> tuple[int, float]:
    """`sampling.segment_positions` of one time in floats (a footage of >= 2 keys)."""
    tq = min(max(t, times[0]), times[-1])
    i = min(max(bisect_right(times, tq) - 1, 0), len(times) - 2)
    t0 = times[i]
    span = times[i + 1] - t0
    u = (tq - t0) / span if span > 0.0 else 0.0
    return i, min(max(u, 0.0), 1.0)


def sample(stacked: _Stacked, used: list[int], tn: list[float],
           boundaries: list[list[float]]) -> tuple[Array, Array]:
    """The used footages at eq. 4's times: ``rotations (Q, K', J, 4), translations
    (Q, K', 3)``, bit for bit `_Stacked.sample` and `quat.slerp` of the keys around
    each time."""
    times = local_times(tn, [boundaries[k] for k in used])
    index: list[list[int]] = []
    fraction: list[list[float]] = []
    for row in times:
        ir, ur = [], []
        for c, k in enumerate(used):
            key, at = segment(stacked.times_lists[k], row[c])
            ir.append(key + stacked.offsets[k])
            ur.append(at)
        index.append(ir)
        fraction.append(ur)
    table = stacked.key_table
    rows = np.array(index, dtype=np.intp)
    u = np.array(fraction)[..., None, None]  # (Q, K', 1, 1)
    g = table.pairs[rows]  # (Q, K', J, 13)
    a, b = g[..., 0:4], g[..., 4:8]
    theta, inv, inv_signed, sign = g[..., 8:9], g[..., 9:10], g[..., 10:11], g[..., 11:12]
    flat = [x for r in index for x in r]
    if any(table.near[x] for x in flat):
        near = g[..., 12:13] == 1.0
        rest = 1.0 - u
        wa = np.where(near, rest, np.sin(rest * theta) * inv)
        wb = np.where(near, u * sign, np.sin(u * theta) * inv_signed)
        out = wa * a + wb * b
        norm = np.sqrt(quat._dot4(out, out))
        out = out / norm  # shortest=True: an aligned lerp of unit keys is never zero
    else:
        wb = np.sin(u * theta) * inv_signed
        out = (np.sin((1.0 - u) * theta) * inv) * a + wb * b
        out = out / np.sqrt(quat._dot4(out, out))
    flat_u = [x for r in fraction for x in r]
    if 0.0 in flat_u or 1.0 in flat_u:
        at0 = u == 0.0
        out = np.where(at0, a, out)
        at1 = u == 1.0
        out = np.where(at1, b * sign, out)
    uu = u[..., 0]  # (Q, K', 1)
    tr = stacked.translations
    root = (1.0 - uu) * tr[rows] + uu * tr[rows + 1]
    return out, root
