"""Key reduction for ``--tolerance`` (motion.md section 6), like glTF Transform's resample.

A key is dropped when the interpolation between the keys kept around it (slerp for
rotations, lerp for translations) reproduces every original frame in between within the
tolerance: an angle in radians for rotations, and for the root translation that angle
times the root's limb length (the distance a joint of that size would move). The first
and last key always stay.

The search is vectorised over frames: each pass tries to drop every other kept interior
key at once (their spans do not overlap, so the decisions are independent) and checks the
error at every original frame in each widened span. Passes alternate parity and stop when
two in a row drop nothing, so a run of ``m`` redundant keys goes in about ``log2 m``
passes. Only the loop over channels is in Python.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from mpmlc.motion import quat

Interp = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


def _slerp(a: np.ndarray, b: np.ndarray, u: np.ndarray) -> np.ndarray:
    return quat.slerp(a, b, u)


def _lerp(a: np.ndarray, b: np.ndarray, u: np.ndarray) -> np.ndarray:
    result: np.ndarray = a + u[:, None] * (b - a)
    return result


def _rotation_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return quat.angle_between(a, b)


def _translation_error(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    result: np.ndarray = np.linalg.norm(a - b, axis=-1)
    return result


def _reduce(times: np.ndarray, values: np.ndarray, tolerance: float, interp: Interp,
            error: Callable[[np.ndarray, np.ndarray], np.ndarray]) -> np.ndarray:
    """Indices of the keys to keep: ``times (F,), values (F, C) -> (K,)`` sorted."""
    count = times.shape[0]
    keep = np.ones(count, dtype=bool)
    if count <= 2 or tolerance <= 0.0:
        return np.arange(count)
    frames = np.arange(count)
    idle = 0
    parity = 1
    while idle < 2:
        kept = np.flatnonzero(keep)
        # every other interior kept key is a candidate; its neighbours stay
        rank = np.arange(kept.size)
        candidate = (rank % 2 == parity) & (rank > 0) & (rank < kept.size - 1)
        if not candidate.any():
            idle += 1
            parity ^= 1
            continue
        anchors = kept[~candidate]  # kept keys that bound the widened spans
        left_slot = np.clip(np.searchsorted(anchors, frames, side="right") - 1,
                            0, anchors.size - 2)
        left = anchors[left_slot]
        right = anchors[left_slot + 1]
        u = (times - times[left]) / (times[right] - times[left])
        err = error(interp(values[left], values[right], u), values)
        # the worst error inside each candidate's span (left anchor .. right anchor)
        worst = np.zeros(anchors.size - 1)
        np.maximum.at(worst, left_slot, err)
        spans_ok = worst <= tolerance
        drop = kept[candidate]
        slot_of_drop = np.searchsorted(anchors, drop) - 1
        removable = drop[spans_ok[slot_of_drop]]
        keep[removable] = False
        idle = 0 if removable.size else idle + 1
        parity ^= 1
    return np.flatnonzero(keep)


def reduce_rotation_keys(times: np.ndarray, rotations: np.ndarray,
                         tolerance: float) -> np.ndarray:
    """Keys to keep for one joint: ``times (F,), rotations (F, 4), rad -> (K,)`` indices.

    >>> t = np.linspace(0.0, 1.0, 11)
    >>> q = quat.exp_map(np.outer(t, [0.0, 0.0, 1.0]))   # a constant angular velocity
    >>> reduce_rotation_keys(t, q, 1e-6).tolist()
    [0, 10]
    """
    return _reduce(times, rotations, tolerance, _slerp, _rotation_error)


def reduce_translation_keys(times: np.ndarray, translations: np.ndarray,
                            tolerance: float) -> np.ndarray:
    """Keys to keep: ``times (F,), translations (F, 3), metres -> (K,)`` indices.

    >>> t = np.array([0.0, 1.0, 2.0, 3.0])
    >>> reduce_translation_keys(t, np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 0, 0.0]]),
    ...                         1e-6).tolist()
    [0, 2, 3]
    """
    return _reduce(times, translations, tolerance, _lerp, _translation_error)
