"""Blended poses of a motion's samples (motion.md section 2, the per-gesture hot path).

Per joint, the weighted average of the samples' rotations after flipping each into the
hemisphere of the highest-weight sample, normalised; root translation: weighted sum.
"""

from __future__ import annotations

import math
from collections import OrderedDict
from collections.abc import Sequence
from functools import cached_property

import numpy as np
from numpy.typing import ArrayLike, NDArray

from mpmlc.motion import blend_small, quat, timewarp
from mpmlc.motion.sampling import sample_rotations, sample_translations, sampled_slerp
from mpmlc.records import dataclass

Array = NDArray[np.float64]

_CHUNK_ELEMENTS = 1 << 20  # cap on Q*K*J per block of evaluate_blend (memory, cache)


@dataclass(frozen=True, eq=False)
class SampleTrack:
    """One sample's footage, all J joints of the skeleton.

    times (F,) float64 seconds, increasing; rotations (F, J, 4) float64 xyzw local joint
    rotations; translations (F, 3) float64 metres, the root's translation.
    """

    times: np.ndarray
    rotations: np.ndarray
    translations: np.ndarray

    @property
    def joint_count(self) -> int:
        return int(self.rotations.shape[1])


def blend_rotations(rotations: ArrayLike, weights: ArrayLike) -> Array:
    """Weighted rotation average: ``(Q, K, J, 4), (Q, K) -> (Q, J, 4)`` unit quaternions.

    >>> r = np.stack([quat.exp_map([[0, 0, 0.2]]), -quat.exp_map([[0, 0, 0.4]])])[None]
    >>> np.round(quat.log_map(blend_rotations(r, [[0.5, 0.5]]))[0, 0, 2], 12)
    np.float64(0.3)
    """
    r = np.asarray(rotations, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    ref_idx = np.argmax(w, axis=1)
    ref = r[np.arange(r.shape[0]), ref_idx][:, None]  # (Q, 1, J, 4)
    sign = np.where(quat.dot(r, ref) < 0.0, -1.0, 1.0)  # (Q, K, J)
    acc = np.einsum("qk,qkj,qkjc->qjc", w, sign, r)
    return quat.normalize(acc)


def blend_translations(translations: ArrayLike, weights: ArrayLike) -> Array:
    """Weighted sum of translations: ``(Q, K, 3), (Q, K) -> (Q, 3)``.

    >>> blend_translations([[[0, 0, 0.0], [1.0, 2.0, 0]]], [[0.75, 0.25]]).tolist()
    [[0.25, 0.5, 0.0]]
    """
    result: Array = np.einsum("qk,qkc->qc", np.asarray(weights, dtype=np.float64),
                              np.asarray(translations, dtype=np.float64))
    return result


def evaluate_blend(tracks: Sequence[SampleTrack], boundaries: ArrayLike, weights: ArrayLike,
                   tn: ArrayLike) -> tuple[Array, Array]:
    """Blended pose at normalised times: ``(rotations (Q, J, 4), root_translation (Q, 3))``.

    ``tracks``: K footages; ``boundaries (K, P)`` their phase profiles; ``weights (Q, K)``
    one row per query (rows sum to 1); ``tn (Q,)`` normalised times. Each sample is
    sampled at its own time (eq. 4); samples whose weight is zero in every query are not
    sampled at all. Processed in blocks of queries to bound memory.

    >>> tr = SampleTrack(np.array([0.0, 1.0]), quat.exp_map([[[0, 0, 0.0]], [[0, 0, 1.0]]]),
    ...                  np.zeros((2, 3)))
    >>> rot, root = evaluate_blend([tr], [[0.0, 1.0]], [[1.0]], [0.5])
    >>> np.round(quat.log_map(rot)[0, 0, 2], 12), root.shape
    (np.float64(0.5), (1, 3))
    """
    b = np.asarray(boundaries, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    tn = np.asarray(tn, dtype=np.float64).reshape(-1)
    still = _still_joints(tracks)
    if still is not None:
        # joints that no sample moves hold their one rotation: blend the others only
        mask, held, moving, moving_runs, held_runs = still
        rot_moving, root = evaluate_blend(moving, b, w, tn)
        rot = np.empty((tn.shape[0], mask.shape[0], 4), dtype=np.float64)
        # run by run of joints (a boolean mask along axis 1 is an element-wise scatter,
        # three times slower): the same values in the same places
        for (a, stop), c in zip(*moving_runs):
            rot[:, a:stop] = rot_moving[:, c:c + stop - a]
        for (a, stop), c in zip(*held_runs):
            rot[:, a:stop] = held[c:c + stop - a]
        return rot, root
    q = tn.shape[0]
    if q <= blend_small.MAX_QUERIES:
        small = _evaluate_small(tracks, b, w, tn)
        if small is not None:
            return small
    j = tracks[0].rotations.shape[1]
    used = np.flatnonzero(np.any(w > 0.0, axis=0))
    if used.size == 0:
        used = np.array([0])
    times = timewarp.local_times(tn, b[used])  # (Q, K')
    wu = w[:, used]
    rot_out = np.empty((q, j, 4), dtype=np.float64)
    root_out = np.empty((q, 3), dtype=np.float64)
    # several samples: all of them sampled in one slerp call (slerp is per element, so
    # this gives the bits of one sample_rotations call per sample)
    stacked = _stacked(tracks) if used.size > 1 else None
    block = max(1, _CHUNK_ELEMENTS // max(1, used.size * j))
    for a in range(0, q, block):
        sl = slice(a, a + block)
        if used.size == 1:
            tr = tracks[int(used[0])]
            rot_out[sl] = sample_rotations(tr.times, tr.rotations, times[sl, 0])
            root_out[sl] = sample_translations(tr.times, tr.translations, times[sl, 0])
            continue
        if stacked is None:
            chosen = [tracks[k] for k in used.tolist()]
            rots = np.stack([sample_rotations(tr.times, tr.rotations, times[sl, c])
                             for c, tr in enumerate(chosen)], axis=1)
            roots = np.stack([sample_translations(tr.times, tr.translations, times[sl, c])
                              for c, tr in enumerate(chosen)],
                             axis=1)
        else:
            rots, roots = stacked.sample(used, times[sl])
        rot_out[sl] = blend_rotations(rots, wu[sl])
        root_out[sl] = blend_translations(roots, wu[sl])
    return rot_out, root_out


def _evaluate_small(tracks: Sequence[SampleTrack], b: Array, w: Array,
                    tn: Array) -> tuple[Array, Array] | None:
    """A few queries in the floats-and-one-gather form (`blend_small`); None where that
    form does not apply (footage that may change or has one key, a time not finite)."""
    stacked = _stacked(tracks)
    times = tn.tolist()
    if stacked is None or not all(math.isfinite(x) for x in times):
        return None
    columns = np.any(w > 0.0, axis=0).tolist()
    used = [k for k, on in enumerate(columns) if on] or [0]
    rots, roots = blend_small.sample(stacked, used, times, b.tolist())
    if len(used) == 1:
        return rots[:, 0], roots[:, 0]
    wu = w[:, used]
    return blend_rotations(rots, wu), blend_translations(roots, wu)


def runs_of(mask: np.ndarray) -> tuple[list[tuple[int, int]], list[int]]:
    """The runs ``[a, stop)`` of True in ``mask (J,)``, and where each starts among the
    True entries.

    >>> runs_of(np.array([True, True, False, True]))
    ([(0, 2), (3, 4)], [0, 2])
    """
    edges = np.diff(np.concatenate(([0], mask.astype(np.int8), [0])))
    runs = list(zip(np.flatnonzero(edges == 1).tolist(), np.flatnonzero(edges == -1).tolist()))
    starts = np.cumsum([0] + [stop - a for a, stop in runs[:-1]]).tolist()
    return runs, starts


class _Stacked:
    """A motion's K footages end to end, to sample several of them in one call.

    times (N,), rotations (N, J, 4), translations (N, 3) with N = sum of the F_k;
    ``offset (K,)`` the first key of each footage, ``first``/``last (K,)`` its first and
    last key time, ``top (K,)`` its last segment index F_k - 2. Every footage has F_k >= 2.
    """

    def __init__(self, tracks: Sequence[SampleTrack]) -> None:
        self.each_times = [np.asarray(tr.times, dtype=np.float64) for tr in tracks]
        counts = np.array([tr.times.shape[0] for tr in tracks])
        self.offset = np.concatenate(([0], np.cumsum(counts)[:-1]))
        self.top = counts - 2
        self.first = np.array([tr.times[0] for tr in tracks], dtype=np.float64)
        self.last = np.array([tr.times[-1] for tr in tracks], dtype=np.float64)
        self.times = np.concatenate(self.each_times).astype(np.float64)
        self.rotations = np.concatenate([tr.rotations for tr in tracks]).astype(np.float64)
        self.translations = np.concatenate([tr.translations for tr in tracks]).astype(np.float64)
        # for blend_small: each footage's key times, and where its keys begin, in Python numbers
        self.times_lists = [t.tolist() for t in self.each_times]
        self.offsets = self.offset.tolist()

    @cached_property
    def key_table(self) -> blend_small.KeyTable:
        return blend_small.KeyTable(self.rotations)

    def sample(self, used: np.ndarray, t: np.ndarray) -> tuple[Array, Array]:
        """Footages ``used (K',)`` at their times ``t (Q, K')``: ``rotations (Q, K', J, 4),
        translations (Q, K', 3)``, bit for bit ``sample_rotations``/``sample_translations``
        of each footage (the same element-wise operations as ``segment_positions``)."""
        t = np.clip(t, self.first[used], self.last[used])
        i = np.empty(t.shape, dtype=np.intp)
        for c, k in enumerate(used):  # one searchsorted per footage (K' <= a few)
            i[:, c] = np.searchsorted(self.each_times[k], t[:, c], side="right")
        i = np.clip(i - 1, 0, self.top[used]) + self.offset[used]
        t0 = self.times[i]
        span = self.times[i + 1] - t0
        u = np.clip(np.where(span > 0.0, (t - t0) / np.where(span > 0.0, span, 1.0), 0.0), 0.0, 1.0)
        rot = sampled_slerp(self.rotations, i, u)
        uu = u[..., None]
        root = (1.0 - uu) * self.translations[i] + uu * self.translations[i + 1]
        return rot, root


_STACKED_CACHE: OrderedDict[tuple[int, ...], tuple[list[np.ndarray], _Stacked | None]] = \
    OrderedDict()


def _stacked(tracks: Sequence[SampleTrack]) -> _Stacked | None:
    """The tracks end to end, for read-only footage (the library's; cached like
    ``_still_joints``); None when the arrays may change, or a footage has fewer than two
    keys: the caller then samples each footage on its own (the same bits)."""
    arrays = [a for tr in tracks for a in (tr.times, tr.rotations, tr.translations)]
    if any(not isinstance(a, np.ndarray) or a.flags.writeable for a in arrays) \
            or any(tr.times.shape[0] < 2 for tr in tracks):
        return None
    key = tuple(id(a) for a in arrays)
    hit = _STACKED_CACHE.get(key)
    if hit is not None and all(x is a for x, a in zip(hit[0], arrays)):
        return hit[1]
    result = _Stacked(tracks)
    _STACKED_CACHE[key] = (arrays, result)
    while len(_STACKED_CACHE) > _STILL_CACHE_SIZE:
        _STACKED_CACHE.popitem(last=False)
    return result


_Runs = tuple[list[tuple[int, int]], list[int]]
_Still = tuple[np.ndarray, np.ndarray, list[SampleTrack], _Runs, _Runs]
# keyed by the arrays' ids; each entry holds its arrays, so an id cannot be reused while
# it is cached (a handful of libraries per process: a small bound is plenty)
_STILL_CACHE: OrderedDict[tuple[int, ...], tuple[list[np.ndarray], _Still | None]] = OrderedDict()
_STILL_CACHE_SIZE = 256


def _still_joints(tracks: Sequence[SampleTrack]) -> _Still | None:
    """For a motion's read-only footage (the library's), the joints whose rotation is the
    same in every frame of every sample: ``(mask (J,), their rotation (S, 4), the tracks
    on the other joints, the runs of moving and of still joints)``; None when there are
    none, or the arrays may change. Found once per set of arrays (the body blends three
    poses at every junction: the runs are not recomputed for each)."""
    arrays = [tr.rotations for tr in tracks]
    if any(not isinstance(a, np.ndarray) or a.flags.writeable or a.ndim != 3 for a in arrays):
        return None
    key = tuple(id(a) for a in arrays)
    hit = _STILL_CACHE.get(key)
    if hit is not None and all(x is a for x, a in zip(hit[0], arrays)):
        return hit[1]
    first = arrays[0][0]
    mask = np.ones(first.shape[0], dtype=bool)
    for a in arrays:
        mask &= np.all(a == first, axis=(0, 2))
    result: _Still | None = None
    if mask.any() and not mask.all():
        moving = [SampleTrack(tr.times,
                              _read_only(np.ascontiguousarray(tr.rotations[:, ~mask])),
                              tr.translations) for tr in tracks]
        result = (mask, first[mask].copy(), moving, runs_of(~mask), runs_of(mask))
    _STILL_CACHE[key] = (arrays, result)
    while len(_STILL_CACHE) > _STILL_CACHE_SIZE:
        _STILL_CACHE.popitem(last=False)
    return result


def _read_only(a: np.ndarray) -> np.ndarray:
    """``a`` (a private copy) marked read-only, so that ``_stacked`` may cache it."""
    a.setflags(write=False)
    return a
