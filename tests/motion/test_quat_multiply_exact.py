"""quat.multiply's small-array form (four terms at once, the timeline's junctions and
transitions) gives the bits of the component form written out, the one it keeps for
large arrays; shapes broadcast alike."""

from __future__ import annotations

import numpy as np

from mpmlc.motion import quat


def _components(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 1] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 2] = aw * bz + ax * by - ay * bx + az * bw
    out[..., 3] = aw * bw - ax * bx - ay * by - az * bz
    return out


def test_small_products_have_the_bits_of_the_component_form() -> None:
    rng = np.random.default_rng(31)
    shapes = [((4,), (4,)), ((52, 4), (52, 4)), ((1, 52, 4), (2, 52, 4)),
              ((2, 52, 4), (52, 4)), ((3, 4), (4,)), ((4, 52, 4), (4, 52, 4))]
    for sa, sb in shapes * 20:
        a, b = rng.normal(size=sa), rng.normal(size=sb)
        a[a > 1.2] = 0.0  # signed zeros and exact cancellations
        b[b > 1.2] = -0.0
        b[..., 3][b[..., 3] < -1.5] = a.reshape(-1, 4)[0, 3]
        got, want = quat.multiply(a, b), _components(a, b)
        assert got.shape == want.shape and got.tobytes() == want.tobytes(), (sa, sb)
    big = rng.normal(size=(600, 4))  # the large form, for the record
    assert quat.multiply(big, big[::-1]).tobytes() == _components(big, big[::-1]).tobytes()


def test_the_comparison_tells_another_order_of_sums() -> None:
    """Negative control: the same four terms summed in another order differ somewhere."""
    rng = np.random.default_rng(32)
    a, b = rng.normal(size=(52, 4)), rng.normal(size=(52, 4))
    ax, ay, az, aw = a.T
    bx, by, bz, bw = b.T
    other = aw * bx + (ax * bw + (ay * bz - az * by))
    assert other.tobytes() != quat.multiply(a, b)[:, 0].tobytes()
