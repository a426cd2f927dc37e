"""A zero-second setStateParameter on a parameter bound to a playing gesture (issue 15,
item 7): without `seconds` it is smoothed over 0.25 s, so the pose does not jump in a
frame; an explicit 0 keeps the step the author asked for and warns (T309)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from click.testing import CliRunner
from quality_readback import Bake, angle

from mpmlc.cli import main

FPS = 120.0
DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="s">
      <Entity type="human" name="yuki" resourcePath="girl">
        <StateParameter name="size" type="float" min="0.0" max="1.0" default="0.0">
          <BindParameter type="gesture" name="show_size" slot="size" mapping="1, 0"/>
        </StateParameter>
      </Entity>
    </Scene>
  </Head>
  <Body startImmediately="t">
    <Task name="t" priority="0">
      <Action id="g">yuki.gesture("show_size")</Action>
      <Action start="g:start+0.8">yuki.setStateParameter("size", 1.0{seconds})</Action>
    </Task>
  </Body>
</MPML3D>
"""


def _bake(tmp_path: Path, seconds: str) -> tuple[Bake, str]:
    doc = tmp_path / "step.mpml"
    doc.write_text(DOCUMENT.replace("{seconds}", seconds), encoding="utf-8")
    out, trace = tmp_path / "step.glb", tmp_path / "step.json"
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(out), "--fps", str(FPS),
                                       "--trace", str(trace)])
    assert result.exit_code == 0, result.output
    return Bake(out, trace, FPS), result.output


def _worst_frame(b: Bake) -> tuple[float, float]:
    """The largest change in one frame: upper arm (degrees, world), hands' gap (metres)."""
    upper = b.world_r[:, b.j("rightUpperArm")]
    gap = np.linalg.norm(b.world_p[:, b.j("leftHand")] - b.world_p[:, b.j("rightHand")], axis=-1)
    return (float(np.degrees(angle(upper[1:], upper[:-1])).max()),
            float(np.abs(np.diff(gap)).max()))


def test_a_default_step_of_a_bound_parameter_is_smoothed(tmp_path: Path) -> None:
    b, output = _bake(tmp_path, "")
    upper, gap = _worst_frame(b)
    # the step turned the upper arm 34 degrees and parted the hands 39 cm in one frame
    # (1/120 s); smoothed: at most 5 degrees (10 rad/s) and 5 cm (6 m/s)
    assert upper < 5.0 and gap < 0.05, (upper, gap)
    assert "T309" not in output
    ramp = next(e for e in b.events if e.get("event") == "ramp")
    assert ramp["seconds"] == 0.25


def test_an_explicit_instant_step_warns_and_steps(tmp_path: Path) -> None:
    b, output = _bake(tmp_path, ", 0")
    assert "step.mpml:15:71: warning[T309]" in output
    upper, gap = _worst_frame(b)
    assert upper > 20.0 and gap > 0.1, (upper, gap)  # what the author asked for
