"""Save-to-new-bake-in-page time of `mpmlc preview`. Run:
    .venv/bin/python tests/bench/bench_preview.py [--saves N] [--document PATH]

Starts the preview as the CLI does (127.0.0.1, the watcher polling every 0.2 s), opens the
page in headless Chromium (tests/preview/preview_support.py), then saves the document N
times, each save replacing one gesture with another (as an editor saves: a new file
renamed over the old one). For each save it reads the wall-clock time at which the page
had drawn the new bake (the page's ``data-shown-at``) and prints the median, 90th
percentile and maximum of save-to-page, and the median of the bake itself (in process,
from the server's state). Default document: samples/presentations/showroom.mpml.

Not a pytest module (tests/bench is in norecursedirs and nothing here is named test_*).
"""

from __future__ import annotations

import argparse
import shutil
import statistics
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parents[1]
sys.path.insert(0, str(ROOT / "tests" / "preview"))

from preview_support import chromium, save, serving, wait_for  # noqa: E402

VARIANTS = ('yuki.gesture("point")', 'yuki.gesture("hello")')


def emit(name: str, value: float, unit: str) -> None:
    print(f"{name} {value:.4g} {unit}", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--saves", type=int, default=15)
    parser.add_argument("--document", type=Path,
                        default=ROOT / "samples" / "presentations" / "showroom.mpml")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as folder, chromium() as browser:
        document = Path(folder) / args.document.name
        shutil.copy(args.document, document)
        text = document.read_text(encoding="utf-8")
        assert VARIANTS[0] in text, f"{args.document} has no {VARIANTS[0]} to replace"
        with serving(document, poll=0.2) as server:
            status = lambda name: browser.find_element(  # noqa: E731
                "id", "status").get_attribute(f"data-{name}")
            browser.get(f"http://127.0.0.1:{server.port}/")
            wait_for(lambda: status("serial") == "1", timeout=60, what="the first bake")
            latencies, bakes = [], []
            for save_number in range(1, args.saves + 1):
                time.sleep(0.5)  # an author does not save twice within a poll
                old, new = VARIANTS if save_number % 2 else VARIANTS[::-1]
                text = text.replace(old, new, 1)
                saved = time.time()
                save(document, text)
                wait_for(lambda n=save_number + 1: status("serial") == str(n)
                         and status("shown-at"), timeout=30, what="the new bake")
                wait_for(lambda s=saved: int(status("shown-at") or 0) / 1000 >= s, timeout=5)
                latencies.append(int(status("shown-at") or 0) / 1000 - saved)
                bakes.append(server.session.state()["bakeSeconds"])
    latencies.sort()
    emit("preview_save_to_page_median", statistics.median(latencies), "s")
    emit("preview_save_to_page_p90", latencies[int(0.9 * (len(latencies) - 1))], "s")
    emit("preview_save_to_page_max", latencies[-1], "s")
    emit("preview_bake_median", statistics.median(bakes), "s")
    emit("preview_saves", len(latencies), "count")


if __name__ == "__main__":
    main()
