"""The numpy floor of a bake's evaluation (issue 20): what evaluating the poses costs at
the least, with none of mpmlc. Run: .venv/bin/python tests/bench/floor.py --minutes 10

For every frame of `--agents` agents x `--minutes` minutes at 30 fps and every one of 52
joints: sample four footage samples (a key search, then a slerp between the two keys
around the time), blend the four by weights (a normalised weighted sum of the
hemisphere-aligned quaternions) and write float32, in blocks of frames, as a vectorised
bake would. The footage is synthetic (smooth random rotations, 1.4 s at 60 keys/s per
sample), deterministic. Prints ``floor_joint_frames N`` and ``floor_seconds S`` (inside
the process; run it as a whole process to pair it with `mpmlc bake`).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

JOINTS, SAMPLES, KEYS, KEY_RATE, FPS, BLOCK = 52, 4, 84, 60.0, 30.0, 2048


def _footage(rng: np.random.Generator) -> np.ndarray:
    """(SAMPLES, KEYS, JOINTS, 4) unit quaternions, smooth over the keys."""
    axis = rng.normal(size=(SAMPLES, 1, JOINTS, 3))
    phase = np.linspace(0.0, 1.0, KEYS)[None, :, None, None]
    v = 0.6 * np.sin(2.0 * np.pi * phase + axis) * axis
    angle = np.linalg.norm(v, axis=-1, keepdims=True)
    q = np.concatenate([v / angle * np.sin(angle / 2.0), np.cos(angle / 2.0)], axis=-1)
    return q


def _slerp(a: np.ndarray, b: np.ndarray, t: np.ndarray) -> np.ndarray:
    d = np.sum(a * b, axis=-1, keepdims=True)
    b = np.where(d < 0.0, -b, b)
    d = np.clip(np.abs(d), -1.0, 1.0)
    theta = np.arccos(d)
    s = np.sin(theta)
    near = s < 1e-6
    inv = 1.0 / np.where(near, 1.0, s)
    wa = np.where(near, 1.0 - t, np.sin((1.0 - t) * theta) * inv)
    wb = np.where(near, t, np.sin(t * theta) * inv)
    out = wa * a + wb * b
    return out / np.sqrt(np.sum(out * out, axis=-1, keepdims=True))


def evaluate(frames: int, footage: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """(frames, JOINTS, 4) float32: the blend of the four samples at each frame."""
    out = np.empty((frames, JOINTS, 4), dtype=np.float32)
    key_times = np.arange(KEYS) / KEY_RATE
    length = key_times[-1]
    for a in range(0, frames, BLOCK):
        f = np.arange(a, min(a + BLOCK, frames))
        blended = np.zeros((f.shape[0], JOINTS, 4))
        reference = None
        for s in range(SAMPLES):
            t = (f / FPS * (1.0 + 0.1 * s)) % length  # each sample on its own time warp
            i = np.clip(np.searchsorted(key_times, t, side="right") - 1, 0, KEYS - 2)
            u = ((t - key_times[i]) * KEY_RATE)[:, None, None]
            u = np.broadcast_to(u, (f.shape[0], JOINTS, 1))
            q = _slerp(footage[s, i], footage[s, i + 1], u)
            if reference is None:
                reference = q
            else:
                q = np.where(np.sum(q * reference, axis=-1, keepdims=True) < 0.0, -q, q)
            blended += weights[a:a + f.shape[0], s, None, None] * q
        norm = np.sqrt(np.sum(blended * blended, axis=-1, keepdims=True))
        out[a:a + f.shape[0]] = blended / norm
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--minutes", type=float, default=10.0)
    parser.add_argument("--agents", type=int, default=2)
    args = parser.parse_args()
    rng = np.random.default_rng(20)
    footage = _footage(rng)
    frames = round(args.minutes * 60.0 * FPS) + 1
    start = time.perf_counter()
    total = 0
    for _ in range(args.agents):
        w = rng.uniform(0.1, 1.0, (frames, SAMPLES))
        w /= w.sum(axis=1, keepdims=True)
        total += evaluate(frames, footage, w).shape[0] * JOINTS
    print(f"floor_joint_frames {total}")
    print(f"floor_seconds {time.perf_counter() - start:.3f}")


if __name__ == "__main__":
    main()
