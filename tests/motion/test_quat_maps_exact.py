"""quat.exp_map and quat.log_map with their norms written out give bit for bit what their
earlier forms with np.linalg.norm, np.concatenate and unconditional np.where give (kept
here as the reference, with a negative control)."""

from __future__ import annotations

import numpy as np
import pytest

from mpmlc.motion import quat


def _exp_map_before(v: np.ndarray) -> np.ndarray:
    angle = np.linalg.norm(v, axis=-1)
    half = 0.5 * angle
    small = angle < 1e-6
    safe = np.where(small, 1.0, angle)
    k = np.where(small, 0.5 - angle * angle / 48.0, np.sin(half) / safe)
    return np.concatenate([v * k[..., None], np.cos(half)[..., None]], axis=-1)


def _log_map_before(q: np.ndarray) -> np.ndarray:
    q = np.where((q[..., 3] < 0.0)[..., None], -q, q)
    xyz = q[..., :3]
    s = np.linalg.norm(xyz, axis=-1)
    w = q[..., 3]
    angle = 2.0 * np.arctan2(s, w)
    small = s < 1e-9
    safe = np.where(small, 1.0, s)
    k = np.where(small, 2.0 / np.where(w > 1e-12, w, 1.0), angle / safe)
    return xyz * k[..., None]


def _same_bits(x: np.ndarray, y: np.ndarray) -> bool:
    x, y = np.asarray(x), np.asarray(y)
    return x.shape == y.shape and np.array_equal(x.view(np.int64), y.view(np.int64))


SHAPES = [(), (1,), (7,), (300, 9), (40, 3, 52)]


def _vectors(shape: tuple[int, ...], seed: int) -> np.ndarray:
    """Rotation vectors from zero and tiny (the series) to several turns."""
    rng = np.random.default_rng(seed)
    v = rng.normal(size=(*shape, 3)) * rng.choice([0.0, 1e-9, 1e-7, 1e-3, 0.5, 3.0, 20.0],
                                                  size=(*shape, 1))
    return v


@pytest.mark.parametrize("shape", SHAPES)
def test_exp_map_is_bit_identical_to_its_earlier_form(shape: tuple[int, ...]) -> None:
    for seed in range(5):
        v = _vectors(shape, seed)
        assert _same_bits(quat.exp_map(v), _exp_map_before(v))
        strided = np.repeat(v, 2, axis=-1)[..., ::2]  # a view with other strides
        assert _same_bits(quat.exp_map(strided), _exp_map_before(v))


@pytest.mark.parametrize("shape", SHAPES)
def test_log_map_is_bit_identical_to_its_earlier_form(shape: tuple[int, ...]) -> None:
    for seed in range(5):
        q = quat.exp_map(_vectors(shape, seed))
        rng = np.random.default_rng(seed)
        q = q * np.where(rng.uniform(size=(*shape, 1)) < 0.5, -1.0, 1.0)  # w < 0 too
        if shape:
            q.reshape(-1, 4)[:1] = [0.0, 0.0, 1e-10, -0.0]  # s tiny and w -0.0
        assert _same_bits(quat.log_map(q), _log_map_before(q))
        unnormalised = 1.5 * q
        assert _same_bits(quat.log_map(unnormalised), _log_map_before(unnormalised))


def test_the_comparison_sees_a_last_bit_change() -> None:
    """Negative control: the norm summed in another order moves some results."""
    v = _vectors((300, 9), 1)
    x, y, z = v[..., 0], v[..., 1], v[..., 2]
    other = np.sqrt(x * x + (y * y + z * z))
    assert not _same_bits(np.linalg.norm(v, axis=-1), other)
    half = 0.5 * other
    k = np.where(other < 1e-6, 0.5 - other * other / 48.0,
                 np.sin(half) / np.where(other < 1e-6, 1.0, other))
    moved = np.concatenate([v * k[..., None], np.cos(half)[..., None]], axis=-1)
    assert not _same_bits(quat.exp_map(v), moved)
