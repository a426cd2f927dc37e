"""What a footage reader returns, before it is fitted to a skeleton, and the shared checks.

A `Footage` is one animation of some joints, by name, on one common time grid: the
readers (bvh.py, gltf_footage.py) convert once at this boundary to seconds, metres and
(x, y, z, w) quaternions kept in one hemisphere key to key.
"""

from __future__ import annotations

import errno
import stat
from dataclasses import field
from pathlib import Path

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.records import dataclass

UNIT_TOLERANCE = 1e-3  # |q| may differ from 1 by this much (float32 files) before LP041


@dataclass(frozen=True, eq=False)
class Footage:
    """One animation of named joints.

    names: A joint names with rotation curves; times (F,) seconds, strictly increasing;
    rotations (F, A, 4) xyzw unit, continuous key to key; translations: joint name ->
    (F, 3) metres (the root's is used; others are kept for the record);
    flips: (joint, key time) of sign flips between neighbouring keys in the file (LP050).
    """

    source: Path
    label: str  # "file.bvh" or "file.glb#animation", for messages
    names: tuple[str, ...]
    times: np.ndarray
    rotations: np.ndarray
    translations: dict[str, np.ndarray] = field(default_factory=dict)
    flips: tuple[tuple[str, float], ...] = ()
    frame_time: float | None = None

    @property
    def duration(self) -> float:
        return float(self.times[-1] - self.times[0]) if self.times.size else 0.0

    @property
    def animated(self) -> frozenset[str]:
        return frozenset(self.names) | frozenset(self.translations)


def check_finite(values: np.ndarray, what: str, sink: Sink, span: Span, label: str) -> bool:
    """LP041 when `values` has NaN or infinite entries; says where the first one is."""
    bad = ~np.isfinite(values)
    if not bad.any():
        return True
    first = np.argwhere(bad)[0].tolist()
    sink.error(codes.BAD_VALUES,
               f"{label}: {what} has {int(bad.sum())} NaN or infinite value(s), the "
               f"first at index {first}", span,
               hint="re-export the footage; every key must be a finite number")
    return False


def check_unit(q: np.ndarray, what: str, sink: Sink, span: Span, label: str) -> bool:
    """LP041 when rotation keys are not unit quaternions (beyond UNIT_TOLERANCE)."""
    norms = np.linalg.norm(q, axis=-1)
    off = np.abs(norms - 1.0) > UNIT_TOLERANCE
    if not off.any():
        return True
    i = int(np.argmax(np.abs(norms - 1.0)))
    sink.error(codes.BAD_VALUES,
               f"{label}: {what} has {int(off.sum())} rotation key(s) that are not "
               f"unit quaternions (key {i} has length {norms.flat[i]:.6g})", span,
               hint="normalise the rotation keys when exporting")
    return False


def find_flips(names: tuple[str, ...], times: np.ndarray,
               keys: np.ndarray) -> list[tuple[str, float]]:
    """Sign flips between neighbouring rotation keys: keys (F, A, 4) -> [(joint, time)]."""
    if keys.shape[0] < 2:
        return []
    dots = np.einsum("fai,fai->fa", keys[1:], keys[:-1])
    frames, joints = np.nonzero(dots < 0.0)
    seen: dict[str, float] = {}
    for f, a in zip(frames.tolist(), joints.tolist()):
        seen.setdefault(names[a], float(times[f + 1]))
    return list(seen.items())


def read_regular_file(path: Path, limit: int) -> bytes:
    """The bytes of a regular file of at most `limit` bytes, else OSError: a FIFO or a
    device would block the read or never end, a huge file would exhaust memory."""
    info = path.stat()
    if not stat.S_ISREG(info.st_mode):
        raise OSError(errno.EINVAL, "not a regular file")
    if info.st_size > limit:
        raise OSError(errno.EFBIG, f"the file is larger than {limit // 2**20} MB")
    return path.read_bytes()
