"""A skeleton's rest pose in skeleton space: world rotations and positions of every
joint, and the inverse bind matrices a skin needs (shared by the model loader and the
capsule figure)."""

from __future__ import annotations

import numpy as np

from mpmlc.library.types import Skeleton
from mpmlc.motion import quat


def rest_world(skeleton: Skeleton) -> tuple[np.ndarray, np.ndarray]:
    """World (skeleton-space) rest rotations (J, 4) and positions (J, 3) of every joint.

    >>> from mpmlc.library.types import Skeleton
    >>> s = Skeleton(("a", "b"), np.array([-1, 0]), np.array([[0, 1.0, 0], [0, 1.0, 0]]),
    ...              quat.identity((2,)), np.array([1.0, 0.05]))
    >>> rest_world(s)[1].tolist()
    [[0.0, 1.0, 0.0], [0.0, 2.0, 0.0]]
    """
    parents = np.asarray(skeleton.parents)
    count = parents.shape[0]
    rot = np.zeros((count, 4))
    pos = np.zeros((count, 3))
    done = np.zeros(count, dtype=bool)
    order: list[int] = [int(j) for j in np.flatnonzero(parents < 0)]
    children: dict[int, list[int]] = {}
    for j, p in enumerate(parents):
        children.setdefault(int(p), []).append(j)
    for j in order:  # breadth first: a parent is always done before its children
        p = int(parents[j])
        local_r = skeleton.rest_rotations[j]
        local_t = skeleton.rest_translations[j]
        if p < 0:
            rot[j], pos[j] = local_r, local_t
        else:
            rot[j] = quat.multiply(rot[p], local_r)
            pos[j] = pos[p] + quat.rotate(rot[p], local_t)
        done[j] = True
        order.extend(children.get(j, []))
    return quat.normalize(rot), pos


def inverse_bind_matrices(skeleton: Skeleton) -> np.ndarray:
    """Inverse rest world matrices, (J, 4, 4) float32, column-major as glTF stores them."""
    rot, pos = rest_world(skeleton)
    count = rot.shape[0]
    r_inv = np.swapaxes(quat.to_matrix(rot), -1, -2)
    m = np.zeros((count, 4, 4))
    m[:, :3, :3] = r_inv
    m[:, :3, 3] = -np.einsum("jab,jb->ja", r_inv, pos)
    m[:, 3, 3] = 1.0
    return np.swapaxes(m, -1, -2).astype(np.float32)  # column-major
