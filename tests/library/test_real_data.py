"""The readers on real third-party files in ../shared/real-data/ (README there).

Known values are checked against numbers read from the files by the simplest possible
code here (splitting lines, base64), and rotations against matrices built by hand.
"""

from __future__ import annotations

import base64
import json
import math
import struct
from pathlib import Path

import numpy as np
import pytest

from mpmlc.diagnostics import Sink, Span
from mpmlc.library import load_library
from mpmlc.library.bvh import bvh_footage, read_bvh
from mpmlc.library.gltf_footage import gltf_footage, open_gltf
from mpmlc.library.lint import lint_library
from mpmlc.library.skeleton import read_skeleton

REAL = Path(__file__).resolve().parents[2] / ".." / "shared" / "real-data"
needs_real = pytest.mark.skipif(not REAL.is_dir(), reason="../shared/real-data is absent "
                                "(real third-party test files, not shipped with the repo)")

# file: joints, frames used, frame time, a joint to check
BVH = {
    "fast_gesture.bvh": (23, 912, 0.008333, "RightElbow"),
    "Fluid_gesture.bvh": (23, 872, 0.008333, "RightShoulder"),
    "strong_gesture.bvh": (23, 909, 0.016667, "LeftElbow"),
    "test_mocapbank.bvh": (19, 455, 0.033333, "LeftShoulder"),
    "cmu_138_20.bvh": (31, 451, 0.0083333, "RightArm"),
    "cmu_141_16_wave.bvh": (31, 300, 0.0166667, "RThumb"),
}


def matrix(axis: str, degrees: float) -> np.ndarray:
    c, s = math.cos(math.radians(degrees)), math.sin(math.radians(degrees))
    return {"X": np.array([[1, 0, 0], [0, c, -s], [0, s, c]]),
            "Y": np.array([[c, 0, s], [0, 1, 0], [-s, 0, c]]),
            "Z": np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])}[axis]


def quat_matrix(q: np.ndarray) -> np.ndarray:
    x, y, z, w = q
    return np.array([[1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
                     [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
                     [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)]])


def raw_channels(path: Path, joint: str, frame: int) -> list[tuple[str, float]]:
    """The named joint's (channel, value) pairs at a frame, by plain line splitting."""
    lines = path.read_text().splitlines()
    column, current, found = 0, None, None
    for n, line in enumerate(lines):
        words = line.split()
        if words[:1] in (["ROOT"], ["JOINT"]):
            current = " ".join(words[1:])
        elif words[:1] == ["CHANNELS"]:
            names = words[2:2 + int(words[1])]
            if current == joint:
                found = (column, names)
            column += len(names)
        elif words[:1] == ["MOTION"]:
            motion = n + 3
            break
    assert found is not None
    values = lines[motion + frame].split()
    return [(name, float(values[found[0] + k])) for k, name in enumerate(found[1])]


@needs_real
@pytest.mark.parametrize("name", sorted(BVH))
def test_bvh_files(name: str) -> None:
    joints, frames, frame_time, joint = BVH[name]
    path = REAL / "bvh" / name
    sink = Sink()
    bvh = read_bvh(path, sink, Span(str(path)))
    assert bvh is not None and not sink.errors
    assert len(bvh.joints) == joints and bvh.frames == frames
    assert bvh.frame_time == pytest.approx(frame_time)
    footage = bvh_footage(bvh, 0.01)
    assert footage.rotations.shape == (frames, joints, 4)
    frame = frames // 3
    expect = np.eye(3)
    for channel, value in raw_channels(path, joint, frame):
        if channel.endswith("rotation"):
            expect = expect @ matrix(channel[0], value)
    got = quat_matrix(footage.rotations[frame, footage.names.index(joint)])
    assert np.abs(got - expect).max() < 1e-9
    hips = raw_channels(path, "Hips", frame)
    assert footage.translations["Hips"][frame] == pytest.approx(
        [0.01 * v for c, v in hips if c.endswith("position")])
    skeleton = read_skeleton(path, 0.01, Sink(), Span(str(path)))
    assert skeleton is not None and len(skeleton.names) == joints
    assert np.all(skeleton.limb_lengths > 0)


@needs_real
def test_strong_gesture_frame_count_quirk() -> None:
    path = REAL / "bvh" / "strong_gesture.bvh"
    sink = Sink()
    bvh = read_bvh(path, sink, Span("lib.xml", 3))
    assert bvh is not None and bvh.frames == 909 and bvh.declared_frames == 908
    assert [(d.code, d.severity.value) for d in sink.diagnostics] == [("LP002", "warning")]
    assert "908" in sink.diagnostics[0].message and "909" in sink.diagnostics[0].message


@needs_real
def test_crlf_and_the_thumb_flip_are_read_as_they_are() -> None:
    assert b"\r\n" in (REAL / "bvh" / "test_mocapbank.bvh").read_bytes()[:200]
    path = REAL / "bvh" / "cmu_141_16_wave.bvh"
    footage = bvh_footage(read_bvh(path, Sink(), Span(str(path))), 0.01)
    thumb = footage.rotations[:, footage.names.index("RThumb")]
    angle = 2 * np.arccos(np.clip(np.abs(np.sum(thumb[1:] * thumb[:-1], -1)), 0, 1))
    assert math.degrees(angle[39]) > 90 or math.degrees(angle[40]) > 90  # upstream flip


def _raw_accessor(doc: dict, data: bytes, index: int) -> np.ndarray:
    acc = doc["accessors"][index]
    view = doc["bufferViews"][acc["bufferView"]]
    width = {"SCALAR": 1, "VEC3": 3, "VEC4": 4}[acc["type"]]
    start = view.get("byteOffset", 0) + acc.get("byteOffset", 0)
    values = struct.unpack_from(f"<{acc['count'] * width}f", data, start)
    return np.array(values).reshape(acc["count"], width)


@needs_real
def test_rigged_figure() -> None:
    path = REAL / "gltf" / "RiggedFigure.gltf"
    sink = Sink()
    skeleton = read_skeleton(path, 0.01, sink, Span(str(path)))
    assert skeleton is not None and not sink.diagnostics
    assert len(skeleton.names) == 19 and skeleton.names[skeleton.root] == "torso_joint_1"
    assert skeleton.mesh is not None and skeleton.mesh.positions.shape == (370, 3)
    assert skeleton.mesh.indices.shape == (256 * 3,)
    gf = open_gltf(path, sink, Span(str(path)))
    footage = gltf_footage(gf, None, sink, Span(str(path)))
    assert footage is not None and not sink.diagnostics
    assert footage.duration == pytest.approx(1.25)
    doc = json.loads(path.read_text())
    data = base64.b64decode(doc["buffers"][0]["uri"].split(",", 1)[1])
    for channel in doc["animations"][0]["channels"]:
        node = doc["nodes"][channel["target"]["node"]]
        if channel["target"]["path"] == "rotation" and node["name"] == "arm_joint_L_1":
            keys = _raw_accessor(doc, data, doc["animations"][0]["samplers"][
                channel["sampler"]]["output"])
    got = footage.rotations[:, footage.names.index("arm_joint_L_1")]
    dots = np.abs(np.sum(got * keys, axis=-1))
    assert dots == pytest.approx(1.0, abs=1e-6)


@needs_real
def test_a_library_of_real_motion_capture_lints_and_loads(tmp_path: Path) -> None:
    import shutil

    bvh = "bvh"  # a library reads only inside its folder (issue 8), so copy the footage
    (tmp_path / bvh).mkdir()
    for name in ("Fluid_gesture.bvh", "fast_gesture.bvh", "strong_gesture.bvh"):
        shutil.copyfile(REAL / "bvh" / name, tmp_path / bvh / name)
    gesture = lambda name, f, pos, b: (  # noqa: E731
        f'    <Sample name="{name}" footage="{bvh}/{f}" position="{pos}">'
        + "".join(f'<Boundary time="{t}"/>' for t in b) + "</Sample>\n")
    text = (f'<MotionLibrary version="1.0" skeleton="{bvh}/fast_gesture.bvh">\n'
            '  <Motion name="talk" kind="gesture">\n'
            '    <Adverb name="energy" min="0" max="1" default="0.5"/>\n'
            '    <Phase name="prepare"/><Phase name="stroke"/><Phase name="return"/>\n'
            + gesture("fluid", "Fluid_gesture.bvh", "0", (0.5, 2, 4, 6))
            + gesture("fast", "fast_gesture.bvh", "0.5", (0.5, 2, 4, 6))
            + gesture("strong", "strong_gesture.bvh", "1", (0.5, 3, 9, 14))
            + "  </Motion>\n</MotionLibrary>\n")
    lib = tmp_path / "mocap.xml"
    lib.write_text(text)
    sink = Sink()
    lint_library(lib, sink)
    assert not sink.errors, [d.message for d in sink.errors]
    codes = {d.code for d in sink.diagnostics}
    # the frame-count quirk; mocap starts mid-pose; the map note; the human-motion warnings
    # on what the capture really does: strong_gesture's elbow spikes to 33.9 rad/s (LP060),
    # and the Greta elbows carry some forearm roll, so they leave a pure hinge plane (LP062)
    assert codes <= {"LP002", "LP006", "LP033", "LP060", "LP062"}
    fast = [d.message for d in sink.diagnostics if d.code == "LP060"]
    assert fast and all("sample 'strong'" in m and "'RightElbow'" in m for m in fast)
    library = load_library(lib, Sink())
    assert library is not None and len(library.skeleton.names) == 23
    talk = library.motions["talk"]
    assert [t.times.shape[0] for t in talk.tracks] == [872, 912, 909]
    assert talk.tracks[2].times[-1] == pytest.approx(908 * 0.016667)
