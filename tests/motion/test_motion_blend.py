"""Sampling footage and blending samples; secondary layers; the layer rule."""

from __future__ import annotations

import ast
from pathlib import Path

import numpy as np

import mpmlc.motion
from mpmlc.motion import quat, secondary
from mpmlc.motion.blend import SampleTrack, blend_rotations, blend_translations, evaluate_blend
from mpmlc.motion.sampling import sample_rotations, sample_translations


def _track(seed: int, f: int = 30, j: int = 4) -> SampleTrack:
    rng = np.random.default_rng(seed)
    times = np.sort(rng.uniform(0, 2, f))
    times[0] = 0.0
    rot = quat.exp_map(np.cumsum(rng.normal(scale=0.2, size=(f, j, 3)), axis=0))
    return SampleTrack(times, rot * rng.choice([-1.0, 1.0], size=(f, j, 1)),
                       rng.normal(size=(f, 3)))


def test_sampling_hits_keys_and_clamps() -> None:
    tr = _track(0)
    r = sample_rotations(tr.times, tr.rotations, tr.times)
    # exact at every key (the last one may come back as -q, the same rotation, because
    # slerp keeps each segment in the hemisphere of its first key)
    assert np.array_equal(r[:-1], tr.rotations[:-1])
    assert np.array_equal(np.abs(r[-1]), np.abs(tr.rotations[-1]))
    p = sample_translations(tr.times, tr.translations, np.r_[tr.times, -1.0, 9.0])
    assert np.array_equal(p[:-2], tr.translations)
    assert np.array_equal(p[-2], tr.translations[0]) and np.array_equal(p[-1], tr.translations[-1])
    mid = sample_rotations(tr.times, tr.rotations, (tr.times[:-1] + tr.times[1:]) / 2)
    half = quat.slerp(tr.rotations[:-1], tr.rotations[1:], 0.5)
    assert np.allclose(np.abs(np.sum(mid * half, axis=-1)), 1.0)
    one = sample_rotations(tr.times[:1], tr.rotations[:1], [0.0, 3.0])
    assert one.shape == (2, 4, 4) and np.array_equal(one[1], tr.rotations[0])


def test_single_sample_blend_returns_it() -> None:
    tr = _track(1)
    b = np.array([[0.0, 0.5, 1.2, 2.0]])
    tn = np.linspace(0, 1, 50)
    rot, root = evaluate_blend([tr], b, np.ones((50, 1)), tn)
    t = np.clip(tn * 2.0, 0, 2)  # profile is [0, 2] in three phases: eq. 4 per phase
    from mpmlc.motion.timewarp import local_times
    lt = local_times(tn, b)[:, 0]
    assert np.array_equal(rot, sample_rotations(tr.times, tr.rotations, lt))
    assert np.array_equal(root, sample_translations(tr.times, tr.translations, lt))
    assert t.shape == lt.shape
    # a zero-weight sample is ignored altogether
    rot2, _ = evaluate_blend([tr, _track(2)], np.vstack([b, b * 1.1]),
                             np.tile([1.0, 0.0], (50, 1)), tn)
    assert np.array_equal(rot2, rot)


def test_blend_hemisphere_and_weights() -> None:
    a = quat.exp_map([[0.0, 0.0, 0.2]])
    b = -quat.exp_map([[0.0, 0.0, 0.6]])
    r = np.stack([a, b])[None]
    out = blend_rotations(r, [[0.75, 0.25]])
    assert np.allclose(quat.log_map(out)[0, 0], [0, 0, 0.3], atol=1e-3)
    assert np.allclose(np.linalg.norm(out, axis=-1), 1.0)
    assert np.dot(out[0, 0], a[0]) > 0  # in the hemisphere of the heaviest sample
    t = blend_translations(np.array([[[1.0, 0, 0], [0, 1.0, 0]]]), [[0.25, 0.75]])
    assert t.tolist() == [[0.25, 0.75, 0.0]]


def test_evaluate_blend_many_samples_unit_and_shapes() -> None:
    tracks = [_track(s, j=6) for s in range(4)]
    b = np.array([[0.0, 0.5, 1.0, 2.0]]) * np.array([[1.0], [0.9], [1.0], [0.8]])
    rng = np.random.default_rng(5)
    w = rng.dirichlet(np.ones(4), size=300)
    w[:, 2] = 0.0
    w /= w.sum(axis=1, keepdims=True)
    rot, root = evaluate_blend(tracks, b, w, np.linspace(0, 1, 300))
    assert rot.shape == (300, 6, 4) and root.shape == (300, 3)
    assert np.allclose(np.linalg.norm(rot, axis=-1), 1.0)


def test_secondary_layers() -> None:
    assert np.allclose(secondary.loop_times([0.0, 1.0, 2.9, 3.0, 4.5], 1.0, 3.0),
                       [2.0, 1.0, 2.9, 1.0, 2.5])
    rng = np.random.default_rng(3)
    primary = quat.normalize(rng.normal(size=(10, 3, 4)))
    rest = quat.normalize(rng.normal(size=(3, 4)))
    layer = np.broadcast_to(rest, (10, 3, 4)).copy()
    layer[:, 1] = quat.multiply(rest[1], quat.exp_map([0.0, 0.3, 0.0]))
    out = secondary.apply_layer(primary, layer, rest, np.linspace(0, 1, 10))
    assert np.array_equal(out[:, [0, 2]], primary[:, [0, 2]])
    assert np.allclose(quat.angle_between(out[:, 1], primary[:, 1]), np.linspace(0, 0.3, 10))
    full = secondary.apply_layer(primary, layer, rest)
    assert np.allclose(quat.log_map(quat.multiply(quat.inverse(primary[:, 1]), full[:, 1])),
                       [0.0, 0.3, 0.0])


def test_motion_imports_numpy_only() -> None:
    root = Path(mpmlc.motion.__file__).parent
    for path in root.glob("*.py"):
        tree = ast.parse(path.read_text())
        for node in ast.walk(tree):
            names: list[str] = []
            if isinstance(node, ast.Import):
                names = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom) and node.module:
                names = [node.module]
            for name in names:
                top = name.split(".")[0]
                allowed = {"numpy", "__future__", "dataclasses", "collections", "functools",
                           "typing", "math", "bisect"}
                assert top in allowed or name.startswith("mpmlc.motion") \
                    or name == "mpmlc.records", (path.name, name)
