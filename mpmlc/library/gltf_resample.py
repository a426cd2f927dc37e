"""An animation's channels resampled onto its grid, the channels that share key times at once.

The bundled footage has 533 channels in 14 animations, and every channel of an animation
shares its key times: one key search and one slerp (or lerp) per animation instead of one
per channel. Slerp, lerp and normalisation are per element (each result depends only on
its own inputs), so a channel's values are bit for bit those of sampling it alone.
"""

from __future__ import annotations

from collections.abc import Hashable, Sequence

import numpy as np

from mpmlc.motion import quat, sampling


def evaluate_sampler(times: np.ndarray, values: np.ndarray, mode: str, grid: np.ndarray,
                     rotation: bool) -> np.ndarray:
    """A sampler (keys (F, W), or (3F, W) for CUBICSPLINE) at grid times (Q,) -> (Q, W)."""
    if mode == "STEP":
        i = np.clip(np.searchsorted(times, grid, side="right") - 1, 0, len(times) - 1)
        return values[i]
    if mode == "CUBICSPLINE":
        a, v, b = values[0::3], values[1::3], values[2::3]  # in-tangent, value, out-tangent
        if len(times) == 1:
            return np.broadcast_to(v[0], (len(grid), v.shape[1])).copy()
        i, s = sampling.segment_positions(times, grid)
        td = (times[i + 1] - times[i])[:, None]
        s = s[:, None]
        s2, s3 = s * s, s * s * s
        out = ((2 * s3 - 3 * s2 + 1) * v[i] + (s3 - 2 * s2 + s) * td * b[i]
               + (-2 * s3 + 3 * s2) * v[i + 1] + (s3 - s2) * td * a[i + 1])
        return quat.normalize(out) if rotation else out
    if rotation:
        return sampling.sample_rotations(times, values[:, None, :], grid)[:, 0, :]
    return sampling.sample_translations(times, values, grid)


Channel = tuple[Hashable, np.ndarray, np.ndarray, str, bool]  # times key, times, keys, mode, rot


def resample_channels(channels: Sequence[Channel], grid: np.ndarray) -> list[np.ndarray]:
    """Each channel's values at the grid times, in the channels' order (C-contiguous).

    LINEAR channels with the same times key (``None``: never shared) and kind (rotation or
    translation) are sampled in one call; the others one by one."""
    out: list[np.ndarray | None] = [None] * len(channels)
    groups: dict[tuple[Hashable, bool], list[int]] = {}
    for c, (key, times, values, mode, rotation) in enumerate(channels):
        if mode == "LINEAR" and key is not None:
            groups.setdefault((key, rotation), []).append(c)
        else:
            out[c] = evaluate_sampler(times, values, mode, grid, rotation)
    for (_, rotation), members in groups.items():
        times = channels[members[0]][1]
        keys = np.stack([channels[c][2] for c in members], axis=1)  # (F, G, W)
        sampled = (sampling.sample_rotations(times, keys, grid) if rotation
                   else sampling.sample_translations(times, keys, grid))
        for g, c in enumerate(members):
            out[c] = np.ascontiguousarray(sampled[:, g, :])
    return [values for values in out if values is not None]
