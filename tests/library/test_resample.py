"""Channels resampled together give bit for bit what sampling each alone gives."""

from __future__ import annotations

import numpy as np

from mpmlc.library.gltf_resample import evaluate_sampler, resample_channels
from mpmlc.motion import quat


def _rotations(rng: np.random.Generator, keys: int) -> np.ndarray:
    q = quat.normalize(rng.normal(size=(keys, 4)))
    q[1::3] *= -1.0  # hemisphere flips between neighbours
    if keys > 4:
        q[3] = q[2] + 1e-9  # a nearly equal pair: the normalised-lerp formula
        q[3] = quat.normalize(q[3])
    return q


def test_shared_times_batched_equal_one_by_one() -> None:
    rng = np.random.default_rng(20)
    times = np.cumsum(rng.uniform(0.01, 0.1, size=40))
    other = np.cumsum(rng.uniform(0.01, 0.1, size=7))
    one = np.array([0.5])
    grid = np.unique(np.concatenate([times, other, np.linspace(-0.2, 5.0, 97)]))
    channels = []
    for c in range(12):
        t = (times, other, one)[c % 3]
        rotation = c % 4 != 1
        v = _rotations(rng, t.size) if rotation else rng.normal(size=(t.size, 3))
        channels.append((id(t), t, v, "LINEAR", rotation))
    step = rng.normal(size=(times.size, 3))
    channels.append((id(times), times, step, "STEP", False))
    channels.append((None, times, _rotations(rng, times.size), "LINEAR", True))
    got = resample_channels(channels, grid)
    assert len(got) == len(channels)
    for (_, t, v, mode, rotation), values in zip(channels, got, strict=True):
        alone = evaluate_sampler(t, v, mode, grid, rotation)
        assert values.flags.c_contiguous
        assert values.shape == alone.shape
        assert values.tobytes() == alone.tobytes()


def test_a_different_value_is_seen() -> None:
    # negative control: the comparison above would catch a channel swapped in the batch
    rng = np.random.default_rng(3)
    times = np.arange(5, dtype=np.float64)
    a, b = _rotations(rng, 5), _rotations(rng, 5)
    grid = np.linspace(0.0, 4.0, 17)
    got = resample_channels([(1, times, a, "LINEAR", True), (1, times, b, "LINEAR", True)], grid)
    assert got[0].tobytes() != evaluate_sampler(times, b, "LINEAR", grid, True).tobytes()
    assert got[1].tobytes() == evaluate_sampler(times, b, "LINEAR", grid, True).tobytes()
