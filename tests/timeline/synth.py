"""A small synthetic motion library built with numpy, for timeline tests.

Three joints (hips, shoulder, elbow). Motions mirror the names of the bundled girl
library so documents validate against it, with simple known phase boundaries:

- hello (no adverbs; raise, wave, lower): boundaries 0, 0.5, 1.5, 2.0
- beat (volume 0..10, tempo 0..1; prepare, downstroke, rebound, return): 4 samples at
  the corners; sample (v, t) has boundaries scaled by (1.5 - 0.5 t), see BEAT_BASE
- show_size (size 0..1; raise, stroke, hold (hold), lower): size 0: 0, 0.4, 0.8, 1.2, 1.6;
  size 1: 0, 0.8, 1.4, 1.8, 2.6
- point (raise, stroke, retract): 0, 0.4, 0.9, 1.3
- fold_arms (prepare, wind vital, folded vital+hold, unwind vital, return):
  0, 0.5, 1.0, 2.0, 2.5, 3.0; still in [1.0, 2.0]
- shrug (prepare, shrug, release): 0, 0.3, 0.7, 1.0
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mpmlc.diagnostics import Span
from mpmlc.library.decl import AdverbDecl, LibraryDecl, MotionDecl, PhaseDecl, SampleDecl
from mpmlc.library.types import Library, MotionData, Skeleton
from mpmlc.motion import quat
from mpmlc.motion.blend import SampleTrack

SPAN = Span("synth.xml")
RATE = 480.0  # footage keys per second
AXES = np.array([[0.0, 1.0, 0.0], [0.0, 0.0, 1.0], [1.0, 0.0, 0.0]])
BEAT_BASE = (0.0, 0.4, 0.7, 1.0, 1.4)


def _bump(t: np.ndarray, t0: float, t1: float) -> np.ndarray:
    u = np.clip((t - t0) / (t1 - t0), 0.0, 1.0)
    return np.sin(np.pi * u) ** 2


def _track(duration: float, angles: callable) -> SampleTrack:  # type: ignore[valid-type]
    times = np.linspace(0.0, duration, round(duration * RATE) + 1)
    a = angles(times)  # (F, 3)
    rot = quat.exp_map(a[:, :, None] * AXES[None])
    trans = np.stack([0.02 * a[:, 0], 1.0 + 0.01 * a[:, 1], np.zeros_like(times)], axis=1)
    return SampleTrack(times, rot, trans)


def _gesture_angles(bounds: tuple[float, ...], amp: float, wiggle: float):  # type: ignore[no-untyped-def]
    t0, t1 = bounds[0], bounds[-1]

    def f(t: np.ndarray) -> np.ndarray:
        b = _bump(t, t0, t1)
        w = 1.0 + wiggle * np.sin(2 * np.pi * 1.3 * t)
        return np.stack([0.2 * amp * b, amp * b * w, 0.6 * amp * b * w ** 2], axis=1)
    return f


def _fold_angles(bounds: tuple[float, ...]):  # type: ignore[no-untyped-def]
    def smooth(u: np.ndarray) -> np.ndarray:
        u = np.clip(u, 0.0, 1.0)
        return u * u * (3 - 2 * u)

    def f(t: np.ndarray) -> np.ndarray:
        up = smooth((t - bounds[0]) / (bounds[2] - bounds[0]))
        down = smooth((t - bounds[3]) / (bounds[5] - bounds[3]))
        s = up - down
        return np.stack([0.1 * s, 1.2 * s, 1.5 * s], axis=1)
    return f


def _motion(name: str, adverbs: list[tuple[str, float, float, float]],
            phases: list[tuple[str, bool, bool]],
            samples: list[tuple[tuple[float, ...], tuple[float, ...], SampleTrack]]) -> MotionData:
    decl = MotionDecl(
        name, "gesture",
        tuple(AdverbDecl(a, lo, hi, d, SPAN) for a, lo, hi, d in adverbs),
        tuple(PhaseDecl(p, SPAN, v, h) for p, v, h in phases),
        tuple(SampleDecl(f"{name}_{i}", "synth.glb", pos, b, SPAN)
              for i, (pos, b, _) in enumerate(samples)),
        SPAN)
    d = len(adverbs)
    return MotionData(
        decl,
        positions=np.array([s[0] for s in samples], dtype=np.float64).reshape(len(samples), d),
        lo=np.array([a[1] for a in adverbs], dtype=np.float64),
        hi=np.array([a[2] for a in adverbs], dtype=np.float64),
        default=np.array([a[3] for a in adverbs], dtype=np.float64),
        boundaries=np.array([s[1] for s in samples], dtype=np.float64),
        vital=np.array([p[1] for p in phases], dtype=bool),
        hold=np.array([p[2] for p in phases], dtype=bool),
        tracks=tuple(s[2] for s in samples))


def _sample(pos: tuple[float, ...], bounds: tuple[float, ...], amp: float,
            wiggle: float) -> tuple[tuple[float, ...], tuple[float, ...], SampleTrack]:
    return pos, bounds, _track(bounds[-1], _gesture_angles(bounds, amp, wiggle))


def synthetic_library(path: Path = Path("synth.xml")) -> Library:
    plain = lambda *names: [(n, False, False) for n in names]  # noqa: E731
    motions = {}
    motions["hello"] = _motion("hello", [], plain("raise", "wave", "lower"),
                               [_sample((), (0.0, 0.5, 1.5, 2.0), 1.0, 0.3)])
    beat = []
    for v in (0.0, 10.0):
        for tp in (0.0, 1.0):
            scale = 1.5 - 0.5 * tp
            beat.append(_sample((v, tp), tuple(b * scale for b in BEAT_BASE),
                                0.3 + 0.08 * v, 0.2))
    motions["beat"] = _motion("beat", [("volume", 0.0, 10.0, 5.0), ("tempo", 0.0, 1.0, 0.5)],
                              plain("prepare", "downstroke", "rebound", "return"), beat)
    show = [_sample((0.0,), (0.0, 0.4, 0.8, 1.2, 1.6), 0.5, 0.0),
            _sample((1.0,), (0.0, 0.8, 1.4, 1.8, 2.6), 1.1, 0.0)]
    motions["show_size"] = _motion("show_size", [("size", 0.0, 1.0, 0.5)],
                                   [("raise", False, False), ("stroke", False, False),
                                    ("hold", False, True), ("lower", False, False)], show)
    motions["point"] = _motion("point", [], plain("raise", "stroke", "retract"),
                               [_sample((), (0.0, 0.4, 0.9, 1.3), 0.8, 0.1)])
    fb = (0.0, 0.5, 1.0, 2.0, 2.5, 3.0)
    motions["fold_arms"] = _motion(
        "fold_arms", [],
        [("prepare", False, False), ("wind", True, False), ("folded", True, True),
         ("unwind", True, False), ("return", False, False)],
        [((), fb, _track(3.0, _fold_angles(fb)))])
    motions["shrug"] = _motion("shrug", [], plain("prepare", "shrug", "release"),
                               [_sample((), (0.0, 0.3, 0.7, 1.0), 0.6, 0.0)])
    skeleton = Skeleton(
        names=("hips", "shoulder", "elbow"),
        parents=np.array([-1, 0, 1]),
        rest_translations=np.array([[0.0, 1.0, 0.0], [0.2, 0.4, 0.0], [0.3, 0.0, 0.0]]),
        rest_rotations=quat.identity((3,)),
        limb_lengths=np.array([0.9, 0.55, 0.25]))
    decl = LibraryDecl(path, "1.0", "synth.glb", 0.5, tuple(m.decl for m in motions.values()),
                       SPAN)
    return Library(decl, skeleton, motions)
