"""Motion core throughput. Run: .venv/bin/python tests/bench/bench_motion.py

Prints `name value unit` lines. Not a pytest module (tests/bench is in norecursedirs and
no function here is named test_*).
"""

from __future__ import annotations

import time

import numpy as np

from mpmlc.motion import quat
from mpmlc.motion.blend import SampleTrack, evaluate_blend
from mpmlc.motion.shepard import shepard_weights
from mpmlc.motion.transition import Junction, evaluate_transition, plan_transition


def _best(fn, repeat: int = 3) -> float:  # type: ignore[no-untyped-def]
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def run_blend_benchmark(k: int = 4, j: int = 52, frames: int = 18000) -> None:
    rng = np.random.default_rng(0)
    tracks = []
    for s in range(k):
        f = 120 + 30 * s
        times = np.linspace(0.0, 4.0 + 0.2 * s, f)
        rot = quat.exp_map(np.cumsum(rng.normal(scale=0.05, size=(f, j, 3)), axis=0))
        tracks.append(SampleTrack(times, rot, rng.normal(size=(f, 3))))
    bounds = np.stack([np.linspace(0.0, tr.times[-1], 6) for tr in tracks])
    pos = rng.uniform(size=(k, 2))
    queries = np.column_stack([np.linspace(0, 1, frames), np.full(frames, 0.5)])
    weights = shepard_weights(pos, queries, np.zeros(2), np.ones(2))
    tn = np.linspace(0.0, 1.0, frames)
    sec = _best(lambda: evaluate_blend(tracks, bounds, weights, tn))
    print(f"blend_{k}samples_{j}joints_{frames}frames {frames * j / sec:.3e} joint-frames/s")
    sec = _best(lambda: shepard_weights(pos, queries, np.zeros(2), np.ones(2)))
    print(f"shepard_weights_{k}samples {frames / sec:.3e} frames/s")


def run_transition_benchmark(j: int = 52, frames: int = 18000) -> None:
    rng = np.random.default_rng(1)

    def junction() -> Junction:
        return Junction(quat.normalize(rng.normal(size=(j, 4))), rng.normal(size=(j, 3)),
                        rng.normal(size=3), rng.normal(size=3))

    plan = plan_transition(junction(), junction(), rng.uniform(0.05, 0.6, size=j))
    t = np.linspace(0.0, plan.duration, frames)
    sec = _best(lambda: evaluate_transition(plan, t))
    print(f"transition_{j}joints_{frames}frames {frames * j / sec:.3e} joint-frames/s")
    sec = _best(lambda: plan_transition(junction(), junction(), np.full(j, 0.3)), repeat=20)
    print(f"plan_transition_{j}joints {1.0 / sec:.3e} plans/s")


if __name__ == "__main__":
    run_blend_benchmark()
    run_transition_benchmark()
