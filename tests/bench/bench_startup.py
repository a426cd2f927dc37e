"""The fixed cost of a run (issue 20, fourth part): .venv/bin/python tests/bench/bench_startup.py

Prints ``name value unit`` lines, medians of ``--repeat`` runs (default 7):

- ``{validate,simulate,bake}_showroom_*``: ``mpmlc validate``, ``simulate`` and
  ``bake --no-audio`` of samples/presentations/showroom.mpml through the CLI in a child
  process (wall, CPU), with the library cache warm (the usual run), and simulate with it
  cold (an empty cache folder each run: a first run, which also writes the entry) and off
  (``MPMLC_CACHE=off``: the library read from its files, as before the cache);
- ``simulate_10min_*``: the 10-minute two-agent benchmark of bench_timeline.py
  (`event_presentation(10)` with `outside_events(10)` as ``--events``), cache warm;
- ``library_*``: the girl's library in this process: read from its files (the first call,
  then the median of later ones) and from the cache.

``MPMLC_ESPEAK=none`` throughout (the showroom's speech estimated, not synthesised), and
a temporary cache folder (``XDG_CACHE_HOME``): the user's cache is never touched. Run it
with an installed mpmlc (``pip install .``) to see what users get: a source checkout in an
environment that sets ``PYTHONDONTWRITEBYTECODE=1`` compiles every module on every run.
"""

from __future__ import annotations

import argparse
import os
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(ROOT))

from bench import emit, run_cli  # noqa: E402
from generate import event_presentation, outside_events, write  # noqa: E402

SHOWROOM = ROOT / "samples" / "presentations" / "showroom.mpml"


def cli(name: str, repeat: int, *args: str, cold: Path | None = None) -> None:
    walls, cpus = [], []
    for _ in range(repeat):
        if cold is not None:
            shutil.rmtree(cold, ignore_errors=True)
        wall, _, code, cpu = run_cli(*args)
        if code != 0:
            raise SystemExit(f"mpmlc {' '.join(args)} exited with {code}")
        walls.append(wall)
        cpus.append(cpu)
    emit(f"{name}_wall", statistics.median(walls), "s")
    emit(f"{name}_cpu", statistics.median(cpus), "s")


def library(repeat: int) -> None:
    from mpmlc.diagnostics import Sink
    from mpmlc.library import load_library
    from mpmlc.library.load import load_library as read_files
    from mpmlc.paths import bundled_resources

    path = bundled_resources() / "girl" / "library.xml"
    files = []
    for _ in range(repeat + 1):
        start = time.perf_counter()
        assert read_files(path, Sink()) is not None
        files.append(time.perf_counter() - start)
    load_library(path, Sink())  # writes the entry
    hits = []
    for _ in range(repeat):
        start = time.perf_counter()
        assert load_library(path, Sink()) is not None
        hits.append(time.perf_counter() - start)
    emit("library_files_first", files[0], "s")
    emit("library_files_later", statistics.median(files[1:]), "s")
    emit("library_cache_hit", statistics.median(hits), "s")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7)
    args = parser.parse_args()
    os.environ["MPMLC_ESPEAK"] = "none"
    with tempfile.TemporaryDirectory() as tmp_name:
        tmp = Path(tmp_name)
        os.environ["XDG_CACHE_HOME"] = str(tmp / "cache")
        doc = write(tmp / "ev10.mpml", event_presentation(10))
        events = write(tmp / "ev10.txt", outside_events(10))
        show = str(SHOWROOM)
        run_cli("simulate", show)  # fills the cache
        cli("validate_showroom", args.repeat, "validate", show)
        cli("simulate_showroom", args.repeat, "simulate", show)
        cli("simulate_showroom_cold", args.repeat, "simulate", show, cold=tmp / "cache")
        os.environ["MPMLC_CACHE"] = "off"
        cli("simulate_showroom_off", args.repeat, "simulate", show)
        del os.environ["MPMLC_CACHE"]
        run_cli("simulate", show)
        cli("bake_showroom", args.repeat, "bake", show, "-o", str(tmp / "s.glb"), "--no-audio")
        cli("simulate_10min", max(3, args.repeat // 2), "simulate", str(doc),
            "--events", str(events))
        library(args.repeat)


if __name__ == "__main__":
    main()
