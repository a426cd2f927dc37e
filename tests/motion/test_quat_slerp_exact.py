"""quat.slerp's written-out dot product and folded sign flip give exactly (bit for bit)
what the textbook formulation with np.sum and np.where gives."""

from __future__ import annotations

import numpy as np

from mpmlc.motion import quat


def _textbook(a: np.ndarray, b: np.ndarray, t: np.ndarray, shortest: bool) -> np.ndarray:
    """Slerp as written in a textbook, with the formula chosen per element: a nearly equal
    pair (sin theta < 1e-6) gets a normalised lerp, every other pair the slerp formula
    renormalised (sqrt(1 - d^2) loses digits for nearly equal inputs). Per element, so
    that a result never depends on the other elements of the call: the blend and junction
    code batch unrelated queries together and must get the bits of one query at a time."""
    t = t[..., None]
    d = np.sum(a * b, axis=-1, keepdims=True)
    if shortest:
        b = np.where(d < 0.0, -b, b)
        d = np.abs(d)
    d = np.clip(d, -1.0, 1.0)
    theta = np.arccos(d)
    sin_theta = np.sqrt(1.0 - d * d)
    near = sin_theta < 1e-6
    lerp = quat.normalize((1.0 - t) * a + t * b)
    inv = 1.0 / np.where(near, 1.0, sin_theta)
    out = (np.sin((1.0 - t) * theta) * inv) * a + (np.sin(t * theta) * inv) * b
    norm = np.sqrt(np.sum(out * out, axis=-1, keepdims=True))
    out = np.where(near, lerp, out / np.where(near, 1.0, norm))
    out = np.where(t == 0.0, a, out)
    return np.where(t == 1.0, b, out)


def test_slerp_is_bit_identical_to_the_textbook_form() -> None:
    rng = np.random.default_rng(3)
    for shape in [(200, 11), (5,), ()]:
        for scale in (1e-9, 1e-3, 0.3, 3.0):
            a = quat.normalize(rng.normal(size=(*shape, 4)))
            b = quat.normalize(a + scale * rng.normal(size=(*shape, 4)))
            b = b * np.where(rng.uniform(size=(*shape, 1)) < 0.4, -1.0, 1.0)
            t = rng.uniform(size=shape)
            if shape:
                t.reshape(-1)[:2] = [0.0, 1.0]
            for shortest in (True, False):
                assert np.array_equal(quat.slerp(a, b, t, shortest),
                                      _textbook(a, b, t, shortest))


def test_slerp_of_a_batch_is_slerp_of_each_element() -> None:
    """Nearly equal pairs mixed with others: each element gets the bits it gets alone."""
    rng = np.random.default_rng(11)
    a = quat.normalize(rng.normal(size=(300, 4)))
    scale = rng.choice([0.0, 1e-9, 1e-7, 1e-3, 0.3, 3.0], size=(300, 1))
    b = quat.normalize(a + scale * rng.normal(size=(300, 4)))
    b = b * np.where(rng.uniform(size=(300, 1)) < 0.4, -1.0, 1.0)
    b[:5] = -a[:5]  # opposite: with shortest=False, a zero lerp (identity)
    t = rng.uniform(size=300)
    t[5:9] = [0.0, 1.0, 0.5, 0.5]
    for shortest in (True, False):
        batch = quat.slerp(a, b, t, shortest)
        assert np.array_equal(batch, _textbook(a, b, t, shortest))
        for i in range(300):
            assert np.array_equal(batch[i], quat.slerp(a[i], b[i], t[i], shortest))


def test_multiply_and_angle_between_are_bit_identical_to_the_stacked_forms() -> None:
    rng = np.random.default_rng(5)
    for sa, sb in [((300, 9, 4), (300, 9, 4)), ((9, 4), (300, 9, 4)), ((4,), (4,))]:
        a, b = rng.normal(size=sa), rng.normal(size=sb)
        ax, ay, az, aw = (a[..., i] for i in range(4))
        bx, by, bz, bw = (b[..., i] for i in range(4))
        stacked = np.stack((aw * bx + ax * bw + ay * bz - az * by,
                            aw * by - ax * bz + ay * bw + az * bx,
                            aw * bz + ax * by - ay * bx + az * bw,
                            aw * bw - ax * bx - ay * by - az * bz), axis=-1)
        assert np.array_equal(quat.multiply(a, b), stacked)
        rel = quat.multiply(quat.inverse(a), b)
        angle = 2.0 * np.arctan2(np.linalg.norm(rel[..., :3], axis=-1), np.abs(rel[..., 3]))
        assert np.array_equal(quat.angle_between(a, b), angle)
