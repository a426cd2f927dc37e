"""The benchmark of issue 7. Run: .venv/bin/python tests/bench/bench.py [--quick]

Generates its inputs deterministically (tests/bench/generate.py) into a temporary folder
and prints one line per figure: ``name value unit``. CLI figures run ``mpmlc`` in a child
process (process start included; peak memory is the child's ru_maxrss); stage figures run
in this process. ``--repeat N`` runs each CLI bake N times and reports the median
(default 3); ``--quick`` uses 1 and a shorter reference-evaluator sample.

Not a pytest module (tests/bench is in norecursedirs and nothing here is named test_*).
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

from generate import big_document, lint_library, long_presentation, write  # noqa: E402

MPMLC = str(Path(sys.executable).parent / "mpmlc")
FPS = 30.0


def emit(name: str, value: float, unit: str) -> None:
    print(f"{name} {value:.4g} {unit}", flush=True)


# The child is started from a small launcher process: on Linux a child's ru_maxrss starts
# from the RSS of the process it was forked from, and this one grows large.
_LAUNCHER = """
import os, subprocess, sys, time
start = time.perf_counter()
proc = subprocess.Popen(sys.argv[1:], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
_, status, usage = os.wait4(proc.pid, 0)
wall = time.perf_counter() - start
print(wall, usage.ru_maxrss / 1024.0, usage.ru_utime + usage.ru_stime,
      os.waitstatus_to_exitcode(status))
"""


def run_cli(*args: str, python: bool = False) -> tuple[float, float, int, float]:
    """(wall seconds, peak RSS MB, exit code, CPU seconds) of one `mpmlc ...` process
    (with `python`, of `python ARGS...`)."""
    program = [sys.executable] if python else [MPMLC]
    out = subprocess.run([sys.executable, "-c", _LAUNCHER, *program, *args], check=True,
                         capture_output=True, text=True).stdout.split()
    return float(out[0]), float(out[1]), int(out[3]), float(out[2])


def median_cli(repeat: int, *args: str) -> tuple[float, float, float]:
    """Median wall, largest peak RSS and median CPU time of `repeat` runs."""
    walls, peaks, cpus = [], [], []
    for _ in range(repeat):
        wall, peak, code, cpu = run_cli(*args)
        if code != 0:
            raise SystemExit(f"mpmlc {' '.join(args)} exited with {code}")
        walls.append(wall)
        peaks.append(peak)
        cpus.append(cpu)
    return statistics.median(walls), max(peaks), statistics.median(cpus)


def stages(path: Path, out: Path) -> dict[str, float]:
    """Seconds per stage of one in-process bake, and the work done."""
    from mpmlc import __version__
    from mpmlc.atomic import write_all
    from mpmlc.bake.evaluate import evaluate_timeline
    from mpmlc.bake.gltf_pack import pack, to_glb
    from mpmlc.bake.gltf_writer import build_scene
    from mpmlc.diagnostics import Sink
    from mpmlc.front import load_document
    from mpmlc.library import load_library
    from mpmlc.timeline import build_timeline
    from mpmlc.timeline.options import TimelineOptions

    sink = Sink()
    clock = time.perf_counter
    t0 = clock()
    document = load_document(path, sink, (), False)
    assert document is not None and not sink.has_errors
    t1 = clock()
    libraries = {}
    for entity in document.entities:
        if entity.animated and entity.library_path is not None \
                and entity.library_path not in libraries:
            libraries[entity.library_path] = load_library(entity.library_path, sink)
    t2 = clock()
    timeline = build_timeline(document, libraries, TimelineOptions(), sink)
    assert timeline is not None and not sink.has_errors
    t3 = clock()
    baked = evaluate_timeline(timeline, FPS, True)
    t4 = clock()
    scene = build_scene(timeline, baked, FPS, 0.0, __version__)
    gltf, blob = pack(scene)
    write_all([(out, to_glb(gltf, blob))])
    t5 = clock()
    joint_frames = sum(b.rotations.shape[0] * b.rotations.shape[1] for b in baked)
    return {"front": t1 - t0, "library": t2 - t1, "timeline": t3 - t2, "evaluate": t4 - t3,
            "write": t5 - t4, "joint_frames": float(joint_frames),
            "interrupted": float(sum(e.event == "interrupted" for e in timeline.events)),
            "gestures": float(sum(e.event == "start" and e.detail.get("verb") == "gesture"
                                  for e in timeline.events))}


def synthesis_seconds(path: Path) -> tuple[float, int]:
    """Seconds to synthesise every distinct line of the document once (the worker's start
    included), as a bake does with its cache, and how many lines that is."""
    from mpmlc.diagnostics import Sink
    from mpmlc.front import load_document
    from mpmlc.speech.synth import Speech

    sink = Sink()
    document = load_document(path, sink, (), False)
    assert document is not None
    lines = sorted({(a.call.receiver, str(a.call.positional()[0].value))
                    for t in document.tasks for a in t.actions
                    if a.call is not None and a.call.verb == "speak"})
    start = time.perf_counter()
    speech = Speech.for_document(document, sink)
    try:
        for who, text in lines:
            assert speech.say(who, text, None).audio is not None
    finally:
        speech.close()
    return time.perf_counter() - start, len(lines)


def bench_bake(tmp: Path, minutes: int, repeat: int, speech: bool = False) -> float:
    name = f"presentation_{minutes}min{'_speech' if speech else ''}"
    path = write(tmp / f"{name}.mpml", long_presentation(minutes, speech=speech))
    out = tmp / f"{name}.glb"
    wall, peak, cpu = median_cli(repeat, "bake", str(path), "-o", str(out))
    tag = f"bake_{minutes}min{'_speech' if speech else ''}"
    if speech:
        seconds, lines = synthesis_seconds(path)
        emit(f"{tag}_synthesis", seconds, "s")
        emit(f"{tag}_distinct_lines", lines, "lines")
        emit(f"{tag}_audio_bytes", out.with_suffix(".wav").stat().st_size, "B")
    emit(f"{tag}_cli_wall", wall, "s")
    emit(f"{tag}_cli_cpu", cpu, "s")
    emit(f"{tag}_cli_peak_rss", peak, "MB")
    s = stages(path, tmp / f"stages_{minutes}min.glb")
    for stage in ("front", "library", "timeline", "evaluate", "write"):
        emit(f"{tag}_stage_{stage}", s[stage], "s")
    emit(f"{tag}_joint_frames", s["joint_frames"], "joint-frames")
    emit(f"{tag}_cli_joint_frames_per_s", s["joint_frames"] / wall, "joint-frames/s")
    emit(f"{tag}_evaluate_joint_frames_per_s", s["joint_frames"] / s["evaluate"],
         "joint-frames/s")
    emit(f"{tag}_realtime_factor", minutes * 60.0 / wall, "x")
    emit(f"{tag}_interrupted_fraction", s["interrupted"] / max(s["gestures"], 1.0), "1")
    return wall


def bench_retargeted(tmp: Path, minutes: int, repeat: int) -> None:
    """The same presentation on the test character of tests/retarget (Mixamo names, other
    proportions and bone axes, T-pose), the girl's library retargeted onto it, against
    the girl: runs in pairs (girl, character), the ratio per pair, medians reported."""
    from tests.retarget.character_gen import write_glb

    (tmp / "tester").mkdir(exist_ok=True)
    write_glb(tmp / "tester" / "tester.glb")
    girl = write(tmp / f"girl_{minutes}min.mpml", long_presentation(minutes))
    other = write(tmp / f"retargeted_{minutes}min.mpml", long_presentation(minutes, "tester"))
    walls, cpus, wall_ratio, cpu_ratio = [], [], [], []
    for _ in range(max(repeat, 1)):
        g_wall, _, g_code, g_cpu = run_cli("bake", str(girl), "-o", str(tmp / "g.glb"))
        wall, peak, code, cpu = run_cli("bake", str(other), "-o", str(tmp / "r.glb"))
        if g_code or code:
            raise SystemExit("a bake of the retargeting benchmark failed")
        walls.append(wall)
        cpus.append(cpu)
        wall_ratio.append(wall / g_wall)
        cpu_ratio.append(cpu / g_cpu)
    tag = f"bake_{minutes}min_retargeted"
    emit(f"{tag}_cli_wall", statistics.median(walls), "s")
    emit(f"{tag}_cli_cpu", statistics.median(cpus), "s")
    emit(f"{tag}_cli_peak_rss", peak, "MB")
    emit(f"{tag}_over_girl_wall", statistics.median(wall_ratio), "x")
    emit(f"{tag}_over_girl_cpu", statistics.median(cpu_ratio), "x")


def bench_validate(tmp: Path, runs: int) -> None:
    small = ROOT / "samples" / "presentations" / "showroom.mpml"
    wall, _, cpu = median_cli(runs, "validate", str(small))
    emit("validate_small_cli_median", wall, "s")
    emit("validate_small_cli_cpu_median", cpu, "s")
    big = write(tmp / "big.mpml", big_document(6_000_000))
    emit("validate_6mb_document_size", big.stat().st_size / 1e6, "MB")
    wall, peak, cpu = median_cli(3, "validate", str(big))
    emit("validate_6mb_cli_wall", wall, "s")
    emit("validate_6mb_cli_cpu", cpu, "s")
    emit("validate_6mb_cli_peak_rss", peak, "MB")


def bench_lint(tmp: Path) -> None:
    library = lint_library(tmp / "lib200")
    wall, peak, cpu = median_cli(3, "lint-phases", str(library))
    emit("lint_phases_200_samples_cli_wall", wall, "s")
    emit("lint_phases_200_samples_cli_cpu", cpu, "s")
    emit("lint_phases_200_samples_cli_peak_rss", peak, "MB")


def bench_reference(tmp: Path, frames: int) -> None:
    """Fast evaluator vs the plain per-frame reference, on the same frames of one agent
    of the 10-minute presentation (the reference is too slow for every frame)."""
    import numpy as np

    from mpmlc import pipeline
    from mpmlc.bake.evaluate import evaluate_track, frame_times
    from mpmlc.diagnostics import Sink
    from mpmlc.front.options import FrontOptions
    from mpmlc.timeline.options import TimelineOptions
    from tests.reference import evaluator

    path = tmp / "presentation_10min.mpml"
    if not path.exists():
        write(path, long_presentation(10))
    sink = Sink()
    timeline = pipeline.simulate(path, FrontOptions(), TimelineOptions(),
                                 sink)
    assert timeline is not None
    track = timeline.tracks[0]
    all_times = frame_times(timeline.duration, FPS)
    t0 = time.perf_counter()
    fast_rot, _ = evaluate_track(track, all_times, timeline.duration)
    fast = time.perf_counter() - t0
    joints = fast_rot.shape[1]
    fast_rate = all_times.shape[0] * joints / fast
    # a contiguous stretch (continuity is per stretch), from a third of the way in
    first = all_times.shape[0] // 3
    times = all_times[first:first + frames]
    t0 = time.perf_counter()
    ref_rot, _ = evaluator.evaluate_track(track, list(times), timeline.duration)
    ref = time.perf_counter() - t0
    ref_rate = times.shape[0] * joints / ref
    sub_rot, _ = evaluate_track(track, times, timeline.duration)
    emit("reference_evaluator_joint_frames_per_s", ref_rate, "joint-frames/s")
    emit("fast_evaluator_joint_frames_per_s", fast_rate, "joint-frames/s")
    emit("fast_over_reference_speedup", fast_rate / ref_rate, "x")
    emit("fast_vs_reference_max_abs_diff", float(np.max(np.abs(sub_rot - ref_rot))), "1")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--only", choices=("bake", "speech", "retarget", "validate", "lint",
                                           "reference"))
    args = parser.parse_args()
    repeat = 1 if args.quick else args.repeat
    with tempfile.TemporaryDirectory(prefix="mpmlc-bench-") as folder:
        tmp = Path(folder)
        if args.only in (None, "bake"):
            ten = bench_bake(tmp, 10, repeat)
            twenty = bench_bake(tmp, 20, repeat)
            emit("bake_20min_over_10min", twenty / ten, "x")
        if args.only in (None, "speech"):
            bench_bake(tmp, 10, repeat, speech=True)
        if args.only in (None, "retarget"):
            bench_retargeted(tmp, 10, 5 if repeat > 1 else 1)
        if args.only in (None, "validate"):
            bench_validate(tmp, 5 if args.quick else 9)
        if args.only in (None, "lint"):
            bench_lint(tmp)
        if args.only in (None, "reference"):
            bench_reference(tmp, 60 if args.quick else 300)


if __name__ == "__main__":
    main()
