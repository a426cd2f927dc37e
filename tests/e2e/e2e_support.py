"""End-to-end support (imported by tests/e2e and tests/bake): bakes of every sample
presentation, and the real clients.

The clients are the Khronos glTF validator and three.js (npm, pinned by
package-lock.json: run `npm ci` here) and Blender (Debian's 3.4). A missing client skips
its tests with the reason, except with MPMLC_E2E_REQUIRED=1 (set by .ci/run), where it is
a failure.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

HERE = Path(__file__).resolve().parent
REPO = HERE.parents[1]
SAMPLES = REPO / "samples" / "presentations"
sys.path.insert(0, str(REPO / "tests" / "bake"))  # bake_readback, bake_synthetic

REQUIRED = os.environ.get("MPMLC_E2E_REQUIRED") == "1"


def missing(what: str) -> None:
    """Skip, or fail under MPMLC_E2E_REQUIRED=1."""
    if REQUIRED:
        pytest.fail(f"{what} (MPMLC_E2E_REQUIRED=1: the e2e clients are required)")
    pytest.skip(what)


def node_client() -> str:
    node = shutil.which("node")
    if node is None:
        missing("node is not installed")
    for package in ("gltf-validator", "three", "@pixiv/three-vrm", "@pixiv/three-vrm-animation"):
        if not (HERE / "node_modules" / package / "package.json").is_file():
            missing(f"npm package {package} is not installed: run `npm ci` in tests/e2e")
    return node  # type: ignore[return-value]


def blender_client() -> str:
    blender = shutil.which("blender")
    if blender is None:
        missing("blender is not installed (Debian: apt-get install blender python3-numpy)")
    return blender  # type: ignore[return-value]


def client_env(client: str) -> dict[str, str]:
    """The environment for a client, with the client's own folder first on PATH.

    Debian's Blender embeds the system Python and finds its home through the first
    `python3.x` on PATH: run from a pyenv or virtualenv Python, it would take that one's
    standard library and miss the apt numpy its glTF importer needs."""
    env = dict(os.environ)
    env["PATH"] = os.pathsep.join([str(Path(client).resolve().parent), env.get("PATH", "")])
    return env


def run_json(cmd: list[str], marker: str | None = None, timeout: float = 300) -> Any:
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=HERE,
                          env=client_env(cmd[0]))
    if marker is None:
        assert proc.returncode == 0, proc.stderr[-4000:]
        return json.loads(proc.stdout)
    for line in proc.stdout.splitlines():
        if line.startswith(marker):
            return json.loads(line[len(marker):])
    raise AssertionError(f"no result from {cmd[0]}: {proc.stdout[-3000:]}{proc.stderr[-3000:]}")


@dataclass
class Bake:
    name: str
    path: Path
    timeline: Any
    fps: float
    secondary: bool = True
    tolerance: float = 0.0


SAMPLE_NAMES = sorted(p.stem for p in SAMPLES.glob("*.mpml"))


def bake_sample(name: str, out: Path, fps: float = 30.0, tolerance: float = 0.0,
                events: tuple[tuple[str, float], ...] = (), secondary: bool = True) -> Bake:
    from mpmlc.bake.options import BakeOptions
    from mpmlc.diagnostics import Sink
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import bake
    from mpmlc.timeline.options import TimelineOptions

    sink = Sink()
    options = BakeOptions(out, fps=fps, tolerance=tolerance, secondary=secondary,
                          timeline=TimelineOptions(events=events))
    timeline = bake(SAMPLES / f"{name}.mpml", FrontOptions(), options, sink)
    assert timeline is not None and not sink.has_errors, sink.diagnostics
    return Bake(out.stem, out, timeline, fps, secondary, tolerance)


_CACHE: dict[str, Bake] = {}


def variants() -> list[str]:
    """Every sample as .glb, plus: a .gltf, an outside event, key reduction, 24 fps
    without secondary motion, and a synthetic two-body bake with the capsule figure."""
    return [*SAMPLE_NAMES, "showroom.gltf", "interruption+event", "word_beats@tolerance",
            "dialogue@24fps", "synthetic"]


def get_bake(variant: str, folder: Path) -> Bake:
    if variant in _CACHE:
        return _CACHE[variant]
    if variant == "showroom.gltf":
        bake = bake_sample("showroom", folder / "showroom.gltf")
    elif variant == "interruption+event":
        bake = bake_sample("interruption", folder / "interruption_event.glb",
                           events=(("user_waves", 6.5),))
    elif variant == "word_beats@tolerance":
        bake = bake_sample("word_beats", folder / "word_beats_reduced.glb", tolerance=0.002)
    elif variant == "dialogue@24fps":
        bake = bake_sample("dialogue", folder / "dialogue_24.glb", fps=24.0, secondary=False)
    elif variant == "synthetic":
        import bake_synthetic

        from mpmlc.bake import bake_timeline
        from mpmlc.bake.options import BakeOptions
        from mpmlc.diagnostics import Sink

        timeline = bake_synthetic.timeline(3.0, two=True)
        out = folder / "synthetic.glb"
        assert bake_timeline(timeline, BakeOptions(out), Sink())
        bake = Bake("synthetic", out, timeline, 30.0)
    else:
        bake = bake_sample(variant, folder / f"{variant}.glb")
    _CACHE[variant] = bake
    return bake
