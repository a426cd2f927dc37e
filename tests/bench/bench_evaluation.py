"""The bake's evaluation and writing on their own (issue 20, third part).
Run: .venv/bin/python tests/bench/bench_evaluation.py [--repeat 5] [--minutes 10 20]

The benchmark presentation of bench_timeline.py (`event_presentation(minutes)` with
`outside_events(minutes)`, two agents on the bundled girl), simulated once in this
process; then, `--repeat` times, everything `mpmlc bake --no-audio` does after the
timeline (`bake_timeline`: every frame's pose, secondary layers, glTF channels, packing,
the GLB, the atomic write with its fsync), each run followed by the numpy floor
(tests/bench/floor.py's `evaluate` for the same joint-frames) in the same process, so the
two are paired on a noisy machine. Prints ``name value unit`` lines:

- ``evaluation_*_stage_cpu``: median CPU seconds of the post-timeline stage (the first
  run apart as ``*_first_cpu``: a CLI only ever sees a first run, with fresh memory);
- ``evaluation_*_evaluate_cpu`` / ``*_write_cpu``: its two halves, timed apart (the poses
  of every agent, then glTF build, pack, GLB and write from them);
- ``evaluation_*_floor_cpu``, ``evaluation_*_over_floor`` (median of the per-pair ratios);
- ``evaluation_20min_over_10min`` (ratio of the stage medians, when both are run).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[1]))

import floor  # noqa: E402
from bench import emit  # noqa: E402
from generate import event_presentation, outside_events, write  # noqa: E402

if TYPE_CHECKING:
    from mpmlc.bake.evaluate import BakedTrack
    from mpmlc.bake.options import BakeOptions
    from mpmlc.timeline.types import Timeline


def _timeline(tmp: Path, minutes: float) -> tuple[Timeline, BakeOptions]:
    """The benchmark's timeline and the bake options for it."""
    from mpmlc import pipeline
    from mpmlc.bake.options import BakeOptions
    from mpmlc.diagnostics import Sink
    from mpmlc.front.options import FrontOptions
    from mpmlc.timeline.events import read_events_file
    from mpmlc.timeline.options import TimelineOptions

    path = write(tmp / f"events_{minutes:g}.mpml", event_presentation(minutes))
    events = write(tmp / f"events_{minutes:g}.txt", outside_events(minutes))
    sink = Sink()
    options = TimelineOptions(read_events_file(events, sink), speech_library=None)
    timeline = pipeline.simulate(path, FrontOptions(), options, sink)
    assert timeline is not None and not sink.has_errors
    return timeline, BakeOptions(tmp / f"out_{minutes:g}.glb", no_audio=True,
                                 timeline=options)


def _cpu(work: Callable[[], object]) -> float:
    start = time.process_time()
    work()
    return time.process_time() - start


def _floor_work(timeline: Timeline, fps: float) -> Callable[[], object]:
    """floor.py's evaluation of the same joint-frames (agents x frames x 52 joints)."""
    import numpy as np

    rng = np.random.default_rng(20)
    footage = floor._footage(rng)
    frames = int(timeline.duration * fps) + 2
    weights = []
    for _ in timeline.tracks:
        w = rng.uniform(0.1, 1.0, (frames, floor.SAMPLES))
        weights.append(w / w.sum(axis=1, keepdims=True))
    return lambda: [floor.evaluate(frames, footage, w) for w in weights]


def _halves(timeline: Timeline, options: BakeOptions) -> tuple[float, float]:
    """CPU seconds of the poses of every agent, then of writing the GLB from them."""
    from mpmlc import __version__
    from mpmlc.atomic import write_all
    from mpmlc.bake.evaluate import evaluate_timeline
    from mpmlc.bake.formats import build_document, serialise

    baked: list[BakedTrack] = []

    def evaluate() -> None:
        baked.extend(evaluate_timeline(timeline, options.fps, options.secondary))

    def write_out() -> None:
        gltf, blob, base = build_document(timeline, iter(baked), options, __version__)
        write_all([(options.output, serialise(gltf, blob, options.output, base))])

    return _cpu(evaluate), _cpu(write_out)


def measure(tmp: Path, minutes: float, repeat: int) -> float:
    """The figures of one length; returns the stage's median CPU seconds."""
    from mpmlc.bake import bake_timeline
    from mpmlc.diagnostics import Sink

    timeline, options = _timeline(tmp, minutes)
    floor_work = _floor_work(timeline, options.fps)
    tag = f"evaluation_{minutes:g}min"

    def stage() -> None:
        assert bake_timeline(timeline, options, Sink())

    stages, floors, ratios = [], [], []
    first = _cpu(stage)
    for _ in range(repeat):
        stages.append(_cpu(stage))
        floors.append(_cpu(floor_work))
        ratios.append(stages[-1] / floors[-1])
    halves = [_halves(timeline, options) for _ in range(max(1, repeat // 2))]
    joint_frames = sum(len(t.library.skeleton.names) for t in timeline.tracks) * \
        (int(timeline.duration * options.fps) + 2)
    emit(f"{tag}_joint_frames", joint_frames, "joint-frames")
    emit(f"{tag}_first_cpu", first, "s")
    emit(f"{tag}_stage_cpu", statistics.median(stages), "s")
    emit(f"{tag}_evaluate_cpu", statistics.median(h[0] for h in halves), "s")
    emit(f"{tag}_write_cpu", statistics.median(h[1] for h in halves), "s")
    emit(f"{tag}_floor_cpu", statistics.median(floors), "s")
    emit(f"{tag}_over_floor", statistics.median(ratios), "x")
    return statistics.median(stages)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--minutes", type=float, nargs="+", default=[10.0, 20.0])
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="mpmlc-bench-") as folder:
        medians = {m: measure(Path(folder), m, args.repeat) for m in args.minutes}
    if 10.0 in medians and 20.0 in medians:
        emit("evaluation_20min_over_10min", medians[20.0] / medians[10.0], "x")


if __name__ == "__main__":
    main()
