"""Forward kinematics from a baked GLB's file, for the retargeting tests (no mpmlc state).

`Posed(path)` reads the node rest transforms, the animation (through tests/bake's
readback: glTF LINEAR sampling) and the skin's inverse bind matrices, and gives world
positions and rotations of every joint at every key time.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bake"))
from bake_readback import load, read_bake


def qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = np.moveaxis(a, -1, 0)
    bx, by, bz, bw = np.moveaxis(b, -1, 0)
    return np.stack([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz],
                    axis=-1)


def rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    u, w = q[..., :3], q[..., 3:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def _to_quat(m: np.ndarray) -> np.ndarray:
    """A rotation matrix (3, 3) as a quaternion (x, y, z, w)."""
    w = np.sqrt(max(1.0 + np.trace(m), 1e-12)) / 2.0
    if w > 0.1:
        return np.array([(m[2, 1] - m[1, 2]) / (4 * w), (m[0, 2] - m[2, 0]) / (4 * w),
                         (m[1, 0] - m[0, 1]) / (4 * w), w])
    i = int(np.argmax(np.diag(m)))
    j, k = (i + 1) % 3, (i + 2) % 3
    s = np.sqrt(max(1.0 + m[i, i] - m[j, j] - m[k, k], 1e-12)) * 2.0
    q = np.zeros(4)
    q[i] = s / 4
    q[j] = (m[j, i] + m[i, j]) / s
    q[k] = (m[k, i] + m[i, k]) / s
    q[3] = (m[k, j] - m[j, k]) / s
    return q


class Posed:
    """World positions and rotations of every joint at every key time of a bake."""

    def __init__(self, path: Path, times: np.ndarray | None = None) -> None:
        doc, blob = load(path)
        (entity,) = read_bake(path, times).values()
        skin = doc["skins"][0]
        joints = skin["joints"]
        parent_of = {c: p for p, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
        self.names = entity.joints
        self.times = entity.times
        frames = self.times.size
        rot = np.empty((frames, len(joints), 4))
        pos = np.empty((frames, len(joints), 3))
        for k, j in enumerate(joints):
            local_t = np.array(doc["nodes"][j].get("translation", [0, 0, 0]), dtype=float)
            p = parent_of.get(j)
            if p in joints:
                pk = joints.index(p)
                rot[:, k] = qmul(rot[:, pk], entity.rotations[:, k])
                pos[:, k] = pos[:, pk] + rotate(rot[:, pk], local_t)
            else:  # the root: under the entity's node (identity here)
                entity_node = doc["nodes"][p]
                assert not entity_node.get("rotation") and not entity_node.get("translation")
                rot[:, k] = entity.rotations[:, k]
                pos[:, k] = entity.root_translation
        self.rotations, self.positions = rot, pos
        # the bind pose: the inverse of each inverse bind matrix (column-major in the file)
        acc = doc["accessors"][skin["inverseBindMatrices"]]
        view = doc["bufferViews"][acc["bufferView"]]
        ibm = np.frombuffer(blob, np.float32, count=16 * acc["count"],
                            offset=view.get("byteOffset", 0) + acc.get("byteOffset", 0))
        bind = np.linalg.inv(np.swapaxes(ibm.reshape(-1, 4, 4), 1, 2).astype(np.float64))
        self.bind_rotations = np.array([_to_quat(m[:3, :3] / np.linalg.norm(m[:3, :3], axis=0))
                                        for m in bind])
        self.bind_positions = bind[:, :3, 3]

    def at(self, name: str) -> np.ndarray:
        return self.positions[:, self.names.index(name)]

    def direction(self, a: str, b: str) -> np.ndarray:
        d = self.at(b) - self.at(a)
        return d / np.linalg.norm(d, axis=-1, keepdims=True)

    def turned_up(self, name: str) -> np.ndarray:
        """World 'up' at bind, carried by the joint's rotation since its bind pose."""
        k = self.names.index(name)
        inv_bind = self.bind_rotations[k] * np.array([-1, -1, -1, 1])
        return rotate(qmul(self.rotations[:, k], inv_bind), np.array([0.0, 1.0, 0.0]))

    def arm_length(self, upper: str, lower: str, hand: str) -> float:
        idx = [self.names.index(n) for n in (upper, lower, hand)]
        p = self.bind_positions[idx]
        return float(np.linalg.norm(p[1] - p[0]) + np.linalg.norm(p[2] - p[1]))


def angle_deg(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    return np.degrees(np.arccos(np.clip(np.sum(a * b, axis=-1), -1.0, 1.0)))


