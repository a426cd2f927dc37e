"""Batch bakes (issue 19): 100 small documents, one process each vs one `bake --out-dir`
with --jobs 1 and --jobs 2. Run: .venv/bin/python tests/bench/bench_batch.py [--repeat N]

Prints `name value unit` lines: the median wall time of each way over N runs (default 3),
and the speed-ups. The documents come from tests/bench/generate.py (small_document), the
outputs are checked to be the same bytes every way. Not a pytest module.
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
sys.path.insert(0, str(HERE))

from generate import write_small_documents  # noqa: E402

MPMLC = str(Path(sys.executable).parent / "mpmlc")


def timed(commands: list[list[str]]) -> float:
    start = time.perf_counter()
    for command in commands:
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    return time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--count", type=int, default=100)
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        docs = write_small_documents(root / "docs", args.count)
        ways = {
            "separate_processes": lambda out: [[MPMLC, "bake", str(d), "-o",
                                                str(out / f"{d.stem}.glb")] for d in docs],
            "jobs1": lambda out: [[MPMLC, "bake", *map(str, docs), "--out-dir", str(out),
                                   "--jobs", "1"]],
            "jobs2": lambda out: [[MPMLC, "bake", *map(str, docs), "--out-dir", str(out),
                                   "--jobs", "2"]],
        }
        medians, outputs = {}, {}
        for run in range(args.repeat):
            for name, commands in ways.items():  # interleaved: drift hits every way alike
                out = root / f"{name}_{run}"
                out.mkdir()
                medians.setdefault(name, []).append(timed(commands(out)))
                outputs[name] = {p.name: p.read_bytes() for p in out.iterdir()}
        assert outputs["jobs1"] == outputs["jobs2"] == outputs["separate_processes"]
        for name, walls in medians.items():
            print(f"batch_{args.count}_{name}_wall {statistics.median(walls):.3f} s", flush=True)
        base = statistics.median(medians["separate_processes"])
        for name in ("jobs1", "jobs2"):
            print(f"batch_{args.count}_{name}_speedup "
                  f"{base / statistics.median(medians[name]):.2f} x")
        print(f"batch_{args.count}_jobs2_over_jobs1 "
              f"{statistics.median(medians['jobs1']) / statistics.median(medians['jobs2']):.2f} x")


if __name__ == "__main__":
    main()
