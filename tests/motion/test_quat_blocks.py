"""quat_blocks (large calls block by block, components as planes) gives bit for bit what
the whole-array forms give: slerp, the footage path's per-block key gather, normalize and
make_continuous (in and out of place). `_whole_array_*` are quat's functions as they were
before the blocks (kept here as the references); negative controls show that the
comparisons see a last-bit change."""

from __future__ import annotations

import numpy as np
import pytest

from mpmlc.motion import quat, quat_blocks


def _dot4(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    d = a[..., 0:1] * b[..., 0:1]
    d += a[..., 1:2] * b[..., 1:2]
    d += a[..., 2:3] * b[..., 2:3]
    d += a[..., 3:4] * b[..., 3:4]
    return d


def _whole_array_slerp(a: np.ndarray, b: np.ndarray, t: np.ndarray, shortest: bool,
                       dot: object = _dot4) -> np.ndarray:
    """quat.slerp before quat_blocks, verbatim but for the pluggable dot product."""
    dot4 = dot if callable(dot) else _dot4
    t = t[..., None]
    d = dot4(a, b)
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
        inv = 1.0 / np.where(near, 1.0, sin_theta)
        wa = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) * inv)
        wb = np.where(near, t, np.sin(t * theta) * inv)
        out = wa * a + (wb if sign is None else wb * sign) * b
        norm = np.sqrt(_dot4(out, out))
        zero = near & (norm <= 1e-12)
        if zero.any():
            out = np.where(zero, quat.identity(out.shape[:-1]), out / np.where(zero, 1.0, norm))
        else:
            out = out / norm
    else:
        inv = 1.0 / sin_theta
        wb = np.sin(t * theta) * inv
        out = (np.sin((1.0 - t) * theta) * inv) * a + (wb if sign is None else wb * sign) * b
        out = out / np.sqrt(_dot4(out, out))
    if (t == 0.0).any():
        out = np.where(t == 0.0, a, out)
    if (t == 1.0).any():
        out = np.where(t == 1.0, b if sign is None else b * sign, out)
    return out


def _inputs(shape: tuple[int, ...], seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Pairs of every kind: far apart, close, nearly equal (the lerp), equal, opposite
    (a zero lerp when not shortest), flipped signs, and t at 0 and 1."""
    rng = np.random.default_rng(seed)
    a = quat.normalize(rng.normal(size=(*shape, 4)))
    scale = rng.choice([0.0, 1e-9, 1e-7, 1e-3, 0.3, 3.0], size=(*shape, 1))
    b = quat.normalize(a + scale * rng.normal(size=(*shape, 4)))
    b = b * np.where(rng.uniform(size=(*shape, 1)) < 0.4, -1.0, 1.0)
    flat = b.reshape(-1, 4)
    flat[::29] = -a.reshape(-1, 4)[::29]
    t = rng.uniform(size=shape)
    t.reshape(-1)[::13] = 0.0
    t.reshape(-1)[::17] = 1.0
    return a, b, t


def _same_bits(x: np.ndarray, y: np.ndarray) -> bool:
    return x.shape == y.shape and np.array_equal(x.view(np.int64), y.view(np.int64))


@pytest.mark.parametrize("shape", [(quat_blocks.BLOCK * 2 + 777,), (900, 52), (150, 3, 52)])
@pytest.mark.parametrize("shortest", [True, False])
def test_blocked_slerp_is_bit_identical_to_the_whole_array_form(
        shape: tuple[int, ...], shortest: bool) -> None:
    a, b, t = _inputs(shape, seed=len(shape))
    assert a[..., 0].size >= quat.SLERP_BLOCKS_FROM  # the blocked path is the one tested
    assert _same_bits(quat.slerp(a, b, t, shortest), _whole_array_slerp(a, b, t, shortest))


def test_blocked_slerp_broadcasts_like_the_whole_array_form() -> None:
    """The bake's shapes: a rest pose (J, 4) against (Q, J, 4), one t per row (Q, 1)."""
    a, b, t = _inputs((400, 52), seed=7)
    row_t = t[:, :1]
    for x, y, u in [(a[0], b, t), (a, b[0], t), (a, b, row_t), (a[0], b, row_t)]:
        assert _same_bits(quat.slerp(x, y, u), _whole_array_slerp(x, y, u, True))


def test_the_comparison_sees_a_last_bit_change() -> None:
    """Negative control: the dot product summed in another order (pairwise) moves some
    results by an ulp, and the comparison above would fail on it."""
    a, b, t = _inputs((900, 52), seed=3)

    def pairwise(x: np.ndarray, y: np.ndarray) -> np.ndarray:
        p = x * y
        return (p[..., 0:1] + p[..., 2:3]) + (p[..., 1:2] + p[..., 3:4])

    assert not _same_bits(quat.slerp(a, b, t), _whole_array_slerp(a, b, t, True, pairwise))


def _whole_array_normalize(q: np.ndarray) -> np.ndarray:
    """quat.normalize before quat_blocks."""
    norm = np.sqrt(_dot4(q, q))
    bad = norm <= 1e-12
    if not bad.any():
        return q / norm
    return np.where(bad, quat.identity(q.shape[:-1]), q / np.where(bad, 1.0, norm))


def _whole_array_continuous(q: np.ndarray) -> np.ndarray:
    """quat.make_continuous along axis 0 before quat_blocks."""
    d = _dot4(q[1:], q[:-1])[..., 0]
    flipped = np.empty(q.shape[:-1], dtype=bool)
    flipped[0] = False
    np.logical_xor.accumulate(d < 0.0, axis=0, out=flipped[1:])
    out = q.copy()
    np.negative(out, out=out, where=flipped[..., None])
    return out


def _unnormalised(shape: tuple[int, ...], seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    q = rng.normal(size=(*shape, 4)) * rng.choice([1e-14, 1.0, 1.0 + 1e-12, 3.0],
                                                  size=(*shape, 1))
    q.reshape(-1, 4)[::31] = 0.0  # zero: the identity
    return q


@pytest.mark.parametrize("in_place", [False, True])
def test_blocked_normalize_is_bit_identical_to_the_whole_array_form(in_place: bool) -> None:
    q = _unnormalised((quat_blocks.BLOCK // 52 * 3 + 5, 52), seed=1)
    expected = _whole_array_normalize(q)
    given = q.copy()
    got = quat.normalize(given, in_place=in_place)
    assert _same_bits(got, expected)
    assert (got is given) == in_place
    strided = np.repeat(q, 2, axis=1)[:, ::2]  # not contiguous: never written in place
    assert _same_bits(quat.normalize(strided, in_place=True), expected)
    assert _same_bits(strided, q)


@pytest.mark.parametrize("in_place", [False, True])
def test_blocked_make_continuous_is_bit_identical_to_the_whole_array_form(
        in_place: bool) -> None:
    q = quat.normalize(_unnormalised((900, 52), seed=2))
    q *= np.where(np.random.default_rng(4).uniform(size=(900, 52, 1)) < 0.3, -1.0, 1.0)
    expected = _whole_array_continuous(q)
    given = q.copy()
    got = quat.make_continuous(given, axis=0, in_place=in_place)
    assert _same_bits(got, expected)
    assert np.shares_memory(got, given) == in_place
    read_only = q.copy()
    read_only.setflags(write=False)
    assert _same_bits(quat.make_continuous(read_only, in_place=True), expected)


def test_the_normalize_comparison_sees_a_last_bit_change() -> None:
    """Negative control: multiplying by the reciprocal instead of dividing by the norm
    moves some results by an ulp."""
    q = _unnormalised((900, 52), seed=5)
    norm = np.sqrt(_dot4(q, q))
    by_reciprocal = q * (1.0 / np.where(norm <= 1e-12, 1.0, norm))
    by_reciprocal = np.where(norm <= 1e-12, quat.identity(q.shape[:-1]), by_reciprocal)
    assert not _same_bits(quat.normalize(q), by_reciprocal)


def test_sampled_slerp_is_slerp_of_the_gathered_keys() -> None:
    """The footage path: keys gathered block by block (a query's block boundary falls
    inside a row of joints too) against slerp of the gathered arrays."""
    from mpmlc.motion.sampling import sampled_slerp

    rng = np.random.default_rng(9)
    keys = quat.normalize(rng.normal(size=(300, 37, 4)))
    keys[::7] = keys[1::7][: keys[::7].shape[0]]  # equal neighbours: the lerp branch
    i = rng.integers(0, 299, size=(1111, 3))
    u = rng.uniform(size=(1111, 3))
    u[::5] = 0.0
    u[::9] = 1.0
    assert i.size * 37 >= quat.SLERP_BLOCKS_FROM
    expected = _whole_array_slerp(keys[i], keys[i + 1], np.broadcast_to(
        u[..., None], (1111, 3, 37)).copy(), True)
    assert _same_bits(sampled_slerp(keys, i, u), expected)
    assert _same_bits(sampled_slerp(keys, i[:3], u[:3]), expected[:3])  # a small call
