"""blend_small (a few queries: per-query arithmetic in floats, per-joint arithmetic from a
table of each key segment's slerp constants) gives bit for bit what evaluate_blend's
array form gives. The reference is evaluate_blend with the small form turned off
(MAX_QUERIES = 0); footage is read-only, as the library's is. A negative control shows
the comparison sees a last-bit change."""

from __future__ import annotations

import numpy as np
import pytest

from mpmlc.motion import blend_small, quat
from mpmlc.motion.blend import SampleTrack, evaluate_blend


def _read_only(*arrays: np.ndarray) -> None:
    for a in arrays:
        a.setflags(write=False)


def _footage(rng: np.random.Generator, keys: int, joints: int, *, flips: bool = True,
             repeat_keys: bool = False, still: bool = False) -> SampleTrack:
    times = np.cumsum(rng.uniform(0.01, 0.05, keys))
    times -= times[0]
    rot = quat.exp_map(rng.normal(scale=0.8, size=(keys, joints, 3)))
    if flips:  # neighbours in opposite hemispheres: the slerp's sign
        rot = np.where(rng.random((keys, joints, 1)) < 0.3, -rot, rot)
    if repeat_keys:  # equal neighbours: the normalised lerp of nearly equal keys
        rot[1::3] = rot[0:-1:3][: rot[1::3].shape[0]]
        times[4] = times[3]  # a zero-length segment
    if still:  # a joint no key moves: evaluate_blend blends only the others
        rot[:, 0] = rot[0, 0]
    trans = rng.normal(scale=0.1, size=(keys, 3))
    _read_only(times, rot, trans)
    return SampleTrack(times, rot, trans)


def _boundaries(rng: np.random.Generator, tracks: list[SampleTrack], phases: int) -> np.ndarray:
    rows = []
    for tr in tracks:
        end = float(tr.times[-1])
        inner = np.sort(rng.uniform(0.0, end, phases - 1))
        rows.append(np.concatenate(([0.0], inner, [end])))
    return np.array(rows)


def _array_form(tracks: list[SampleTrack], b: np.ndarray, w: np.ndarray,
                tn: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    saved = blend_small.MAX_QUERIES
    blend_small.MAX_QUERIES = 0
    try:
        return evaluate_blend(tracks, b, w, tn)
    finally:
        blend_small.MAX_QUERIES = saved


def _same(x: tuple[np.ndarray, np.ndarray], y: tuple[np.ndarray, np.ndarray]) -> bool:
    return all(a.shape == b.shape and a.tobytes() == b.tobytes() for a, b in zip(x, y))


@pytest.mark.parametrize("samples", [1, 2, 4])
@pytest.mark.parametrize("kind", ["plain", "repeat_keys", "still"])
def test_small_form_is_the_array_form_bit_for_bit(samples: int, kind: str) -> None:
    rng = np.random.default_rng(samples * 10 + len(kind))
    tracks = [_footage(rng, int(rng.integers(8, 30)), 7, repeat_keys=kind == "repeat_keys",
                       still=kind == "still") for _ in range(samples)]
    b = _boundaries(rng, tracks, 4)
    checked = 0
    for q in (1, 3, blend_small.MAX_QUERIES):
        for _ in range(40):
            w = rng.dirichlet(np.ones(samples), size=q)
            if samples > 1 and rng.random() < 0.3:
                w[:, 0] = 0.0  # a sample no query uses is not sampled
                w /= w.sum(axis=1, keepdims=True)
            tn = rng.uniform(0.0, 1.0, q)
            # ends and phase boundaries: t = 0 and t = 1 of a key segment, clamping
            tn[rng.random(q) < 0.25] = 0.0
            tn[rng.random(q) < 0.25] = 1.0
            tn[rng.random(q) < 0.2] = 0.5
            small = evaluate_blend(tracks, b, w, tn)
            assert _same(small, _array_form(tracks, b, w, tn))
            checked += 1
    assert checked == 120


def test_key_times_hit_exactly_give_the_keys() -> None:
    rng = np.random.default_rng(3)
    tr = _footage(rng, 12, 5)
    b = np.array([[0.0, float(tr.times[-1])]])  # one phase: local time = tn * end
    tn = tr.times[[2, 5, 11]] / tr.times[-1]
    small = evaluate_blend([tr], b, np.ones((3, 1)), tn)
    assert _same(small, _array_form([tr], b, np.ones((3, 1)), tn))


def test_writeable_footage_takes_the_array_form() -> None:
    rng = np.random.default_rng(4)
    tr = _footage(rng, 10, 4)
    loose = SampleTrack(tr.times.copy(), tr.rotations.copy(), tr.translations.copy())
    b = np.array([[0.0, float(tr.times[-1])]])
    w = np.ones((2, 1))
    assert _same(evaluate_blend([loose], b, w, np.array([0.2, 0.7])),
                 _array_form([loose], b, w, np.array([0.2, 0.7])))


def test_a_last_bit_change_is_seen() -> None:
    rng = np.random.default_rng(5)
    tracks = [_footage(rng, 20, 6) for _ in range(2)]
    b = _boundaries(rng, tracks, 3)
    w = np.array([[0.3, 0.7]] * 3)
    tn = np.array([0.21, 0.22, 0.23])
    small = evaluate_blend(tracks, b, w, tn)
    nudged = _array_form(tracks, b, w, np.nextafter(tn, 1.0))
    assert not _same(small, nudged)
