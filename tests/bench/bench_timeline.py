"""The timeline benchmark of issue 20. Run: .venv/bin/python tests/bench/bench_timeline.py

Inputs from tests/bench/generate.py: `event_presentation(minutes)` (two agents, a gesture
about every 2 s, every third interrupting the one before, a state ramp every 10 s, and
outside events, `outside_events(minutes)`, that start higher-priority tasks which
suspend and resume the talk) for 10 and 20 minutes, and `long_presentation(60, agents=1)`
(one agent, an hour). Prints ``name value unit`` lines:

- ``timeline_*_stage``: the timeline stage on its own (`build_timeline`, in this process,
  the document and library loaded before; the median of `--repeat` runs, the first run
  apart as ``*_first``: a CLI only ever sees a first run);
- ``*_cli_*``: `mpmlc simulate` and `mpmlc bake --no-audio` in a child process (wall, CPU,
  peak RSS of the child), alternating with the numpy floor (tests/bench/floor.py, the
  evaluation's least cost for the same joint-frames) run the same way, pair by pair:
  ``bake_*_over_floor`` is the median of the per-pair ratios; ``bake_20min_over_10min``
  the ratio of the medians.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parents[1]))

from bench import emit, run_cli  # noqa: E402
from generate import event_presentation, long_presentation, outside_events, write  # noqa: E402

FLOOR = str(HERE / "floor.py")


def _floor(minutes: float, agents: int) -> tuple[float, float, int, float]:
    """(wall, peak MB, exit code, CPU) of the floor script as a whole process."""
    return run_cli(FLOOR, "--minutes", str(minutes), "--agents", str(agents),
                   python=True)


def stage(path: Path, events: Path | None, repeat: int) -> tuple[float, float, float, int]:
    """(first run, median of the others, their median CPU time, trace events) of
    build_timeline in process (CPU time is the steadier figure on a shared machine)."""
    from mpmlc.diagnostics import Sink
    from mpmlc.front import load_document
    from mpmlc.library import load_library
    from mpmlc.library.types import Library
    from mpmlc.timeline import build_timeline
    from mpmlc.timeline.events import read_events_file
    from mpmlc.timeline.options import TimelineOptions

    sink = Sink()
    document = load_document(path, sink, (), False)
    assert document is not None and not sink.has_errors
    libraries: dict[Path | str, Library] = {}
    for e in document.entities:
        if e.animated and e.library_path is not None:
            library = load_library(e.library_path, sink)
            assert library is not None
            libraries[e.library_path] = library
    options = TimelineOptions(read_events_file(events, sink), speech_library=None)
    runs, cpus = [], []
    for _ in range(repeat + 1):
        start, cpu = time.perf_counter(), time.process_time()
        timeline = build_timeline(document, libraries, options, sink)
        runs.append(time.perf_counter() - start)
        cpus.append(time.process_time() - cpu)
        assert timeline is not None and not sink.has_errors
    assert timeline is not None
    return runs[0], statistics.median(runs[1:]), statistics.median(cpus[1:]), \
        len(timeline.events)


def paired_bake(tmp: Path, tag: str, path: Path, events: Path | None, minutes: float,
                agents: int, repeat: int) -> float:
    """CLI bake against the floor, A B A B ...; returns the median bake wall."""
    args = ["bake", str(path), "-o", str(tmp / f"{tag}.glb"), "--no-audio"]
    if events is not None:
        args += ["--events", str(events)]
    walls, cpus, peaks, ratios, floors = [], [], [], [], []
    for _ in range(repeat):
        wall, peak, code, cpu = run_cli(*args)
        f_wall, _, f_code, _ = _floor(minutes, agents)
        if code or f_code:
            raise SystemExit(f"{tag}: a bake or the floor failed")
        walls.append(wall)
        cpus.append(cpu)
        peaks.append(peak)
        floors.append(f_wall)
        ratios.append(wall / f_wall)
    emit(f"{tag}_cli_wall", statistics.median(walls), "s")
    emit(f"{tag}_cli_cpu", statistics.median(cpus), "s")
    emit(f"{tag}_cli_peak_rss", max(peaks), "MB")
    emit(f"{tag}_floor_wall", statistics.median(floors), "s")
    emit(f"{tag}_over_floor", statistics.median(ratios), "x")
    return statistics.median(walls)


def simulate_cli(tag: str, path: Path, events: Path | None, repeat: int) -> None:
    args = ["simulate", str(path)] + (["--events", str(events)] if events else [])
    runs = [run_cli(*args) for _ in range(repeat)]
    if any(code for _, _, code, _ in runs):
        raise SystemExit(f"{tag}: simulate failed")
    emit(f"{tag}_cli_wall", statistics.median(r[0] for r in runs), "s")
    emit(f"{tag}_cli_cpu", statistics.median(r[3] for r in runs), "s")
    emit(f"{tag}_cli_peak_rss", max(r[1] for r in runs), "MB")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--no-bake", action="store_true", help="no bakes")
    parser.add_argument("--stage-only", action="store_true", help="the in-process stage only")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory(prefix="mpmlc-bench-") as folder:
        tmp = Path(folder)
        docs = {}
        for minutes in (10, 20):
            docs[minutes] = (write(tmp / f"events_{minutes}.mpml", event_presentation(minutes)),
                             write(tmp / f"events_{minutes}.txt", outside_events(minutes)))
        hour = write(tmp / "one_agent_60.mpml", long_presentation(60, agents=1))
        runs: list[tuple[str, Path, Path | None, int]] = [
            (f"timeline_{m}min", *docs[m], args.repeat) for m in docs]
        runs.append(("timeline_60min_one_agent", hour, None, max(1, args.repeat // 2)))
        for tag, path, events, repeat in runs:
            first, median, cpu, count = stage(path, events, repeat)
            emit(f"{tag}_stage_first", first, "s")
            emit(f"{tag}_stage", median, "s")
            emit(f"{tag}_stage_cpu", cpu, "s")
            emit(f"{tag}_events", count, "events")
        if args.stage_only:
            return
        simulate_cli("simulate_10min", *docs[10], args.repeat)
        simulate_cli("simulate_60min_one_agent", hour, None, max(1, args.repeat // 2))
        if args.no_bake:
            return
        ten = paired_bake(tmp, "bake_10min", *docs[10], 10, 2, args.repeat)
        twenty = paired_bake(tmp, "bake_20min", *docs[20], 20, 2, args.repeat)
        emit("bake_20min_over_10min", twenty / ten, "x")
        paired_bake(tmp, "bake_60min_one_agent", hour, None, 60, 1, max(1, args.repeat // 2))


if __name__ == "__main__":
    main()
