"""C1 continuity of baked output, read back from the GLB (not from mpmlc's state).

At every junction the trace reports (transition start and end, interruption, vital delay,
resumption) and for every joint of the entity:

- pose: the angle step of the key interval holding the junction differs from the mean of
  its neighbours' steps by at most ``POSE_TOL`` rad (a pop of the pose would show at full
  size);
- angular velocity: the jump between the velocities extrapolated from the keys left and
  right of the junction is at most ``VEL_FACTOR * (baseline + VEL_FLOOR)``, where the
  baseline is the 99.5th percentile of that joint's own key-to-key velocity change over
  the whole bake. The footage is keyed LINEAR, so blended gestures have small velocity
  kinks of their own at every footage key; a junction must not add more than those.

Bakes at 240 fps. A negative control (segments joined with a real velocity jump) must
fail both criteria by a wide margin, so the test can see what it guards against.
"""

from __future__ import annotations

import sys
from pathlib import Path

import bake_synthetic as S
import numpy as np
import pytest
from bake_readback import junction_jumps, junction_step_jump, key_velocity_changes, read_bake

from mpmlc.bake import bake_timeline
from mpmlc.bake.options import BakeOptions
from mpmlc.diagnostics import Sink

pytestmark = pytest.mark.slow  # bakes every sample

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "e2e"))

FPS = 240.0
POSE_TOL = 5e-3  # rad
VEL_FACTOR = 4.0
VEL_FLOOR = 0.05  # rad/s
JUNCTIONS = ("transition", "interrupted", "vital-delay", "resumed")


def junction_times(trace: list[dict]) -> list[tuple[str, float, str]]:
    out = []
    for e in trace:
        if e["event"] in JUNCTIONS:
            out.append((e["entity"], float(e["time"]), e["event"]))
            if e["event"] == "transition" and "duration" in e:
                out.append((e["entity"], float(e["time"]) + float(e["duration"]),
                            "transition end"))
    return out


def worst_at_junctions(path: Path, trace: list[dict]) -> tuple[float, float, float, int]:
    """(worst pose pop rad, worst velocity jump rad/s, worst ratio to tolerance, count)."""
    back = read_bake(path)
    base = {n: np.percentile(key_velocity_changes(e), 99.5, axis=0) for n, e in back.items()}
    pose = vel = ratio = 0.0
    count = 0
    for entity, t, _ in junction_times(trace):
        baked = back[entity]
        _, v = junction_jumps(baked, t)
        p = junction_step_jump(baked, t)
        pose = max(pose, float(p.max()))
        vel = max(vel, float(v.max()))
        ratio = max(ratio, float((v / (VEL_FACTOR * (base[entity] + VEL_FLOOR))).max()))
        count += 1
    return pose, vel, ratio, count


@pytest.mark.parametrize("name", ["interruption", "fold_arms", "showroom", "word_beats",
                                  "dialogue"])
def test_every_junction_is_c1(name: str, tmp_path: Path) -> None:
    from e2e_support import bake_sample  # tests/e2e: bakes a sample in-process

    bake = bake_sample(name, tmp_path / f"{name}.glb", fps=FPS)
    trace = bake.timeline.trace_json()
    pose, vel, ratio, count = worst_at_junctions(bake.path, trace)
    assert count > 0, "the sample has no junction to check"
    assert pose <= POSE_TOL, (pose, vel)
    assert ratio <= 1.0, (pose, vel, ratio)


def test_the_check_sees_a_real_velocity_jump(tmp_path: Path) -> None:
    out = tmp_path / "c0.glb"
    assert bake_timeline(S.timeline(3.0, with_breathe=False), BakeOptions(out, fps=FPS), Sink())
    trace = [{"event": "transition", "entity": "yuki", "time": 1.0, "duration": 1.0}]
    pose, vel, ratio, _ = worst_at_junctions(out, trace)
    assert ratio > 5.0 and vel > 5.0 and pose > 2 * POSE_TOL
