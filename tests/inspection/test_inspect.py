"""`mpmlc inspect` on the real BVH files of ../shared/real-data and on the bundled
footage: every number is checked against a computation here that shares no code with
mpmlc (lines split by hand, Euler angles as rotation matrices, angles from traces)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

pytestmark = pytest.mark.slow  # a process per inspect, on the real footage

ROOT = Path(__file__).resolve().parents[2]
REAL = ROOT / ".." / "shared" / "real-data" / "bvh"
needs_real = pytest.mark.skipif(not REAL.is_dir(), reason="../shared/real-data is absent "
                                "(real third-party test files, not shipped with the repo)")
MPMLC = str(Path(sys.executable).parent / "mpmlc")


def run(*args: str) -> subprocess.CompletedProcess[str]:
    return subprocess.run([MPMLC, "inspect", *args, "--no-color"], check=False,
                          capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, NO_COLOR="1"))


def inspect_json(*args: str) -> dict:  # type: ignore[type-arg]
    done = run(*args, "--format", "json")
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout)  # type: ignore[no-any-return]


# --- an independent BVH reading ------------------------------------------------------

def parse_bvh(path: Path) -> tuple[list[tuple[str, list[str]]], float, np.ndarray]:
    """[(joint, channels)], frame time, values (F, C): the simplest reading there is."""
    lines = path.read_text().splitlines()
    joints: list[tuple[str, list[str]]] = []
    motion = next(i for i, line in enumerate(lines) if line.strip() == "MOTION")
    name = ""
    for line in lines[:motion]:
        words = line.split()
        if words and words[0] in ("ROOT", "JOINT"):
            name = words[1]
        elif words and words[0] == "CHANNELS":
            joints.append((name, words[2:]))
    frame_time = float(lines[motion + 2].split(":")[1])
    rows = [line.split() for line in lines[motion + 3:] if line.strip()]
    width = sum(len(c) for _, c in joints)
    values = np.array([[float(v) for v in r] for r in rows if len(r) == width])
    return joints, frame_time, values


def axis_matrix(axis: str, degrees: np.ndarray) -> np.ndarray:
    a = np.radians(degrees)
    c, s = np.cos(a), np.sin(a)
    m = np.zeros((a.size, 3, 3))
    i, j = {"X": (1, 2), "Y": (2, 0), "Z": (0, 1)}[axis]
    k = 3 - i - j
    m[:, k, k] = 1.0
    m[:, i, i] = c
    m[:, j, j] = c
    m[:, i, j] = -s
    m[:, j, i] = s
    return m


def joint_matrices(path: Path, wanted: list[str]) -> tuple[np.ndarray, np.ndarray]:
    """times (F,), local rotation matrices (F, J, 3, 3) of the wanted joints, channels
    applied in the order listed (R = R1 R2 R3)."""
    joints, frame_time, values = parse_bvh(path)
    out, column = {}, 0
    for name, channels in joints:
        m = np.tile(np.eye(3), (values.shape[0], 1, 1))
        for c, channel in enumerate(channels):
            if channel.endswith("rotation"):
                m = m @ axis_matrix(channel[0], values[:, column + c])
        out[name] = m
        column += len(channels)
    return np.arange(values.shape[0]) * frame_time, np.stack([out[n] for n in wanted], axis=1)


def angle(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The angle (degrees) of the rotation taking matrix a to matrix b, batched."""
    trace = np.einsum("...ji,...ji->...", a, b)  # trace(a^T b)
    return np.degrees(np.arccos(np.clip((trace - 1) / 2, -1.0, 1.0)))


# --- the tests -------------------------------------------------------------------------

@needs_real
@pytest.mark.parametrize("name", sorted(p.name for p in REAL.glob("*.bvh")) if REAL.is_dir()
                         else ["none"])
def test_joints_frames_fps_duration_and_root_path(name: str) -> None:
    path = REAL / name
    joints, frame_time, values = parse_bvh(path)
    doc = inspect_json(str(path))
    assert [j["name"] for j in doc["joints"]] == [n for n, c in joints
                                                  if any(x.endswith("rotation") for x in c)]
    assert doc["frames"] == values.shape[0]
    assert doc["fps"] == pytest.approx(1 / frame_time, rel=1e-9)
    assert doc["duration"] == pytest.approx((values.shape[0] - 1) * frame_time, rel=1e-9)
    root, channels = joints[0]
    cols = [i for i, c in enumerate(channels) if c.endswith("position")]
    position = values[:, cols] * 0.01
    assert doc["root"]["joint"] == root
    steps = np.linalg.norm(np.diff(position, axis=0), axis=1).sum()
    assert doc["root"]["path_m"] == pytest.approx(steps, rel=1e-9)
    assert doc["root"]["start_to_end_m"] == pytest.approx(
        np.linalg.norm(position[-1] - position[0]), rel=1e-9, abs=1e-12)


WAVE_ARM = ["RightArm", "RightForeArm", "RightHand"]


@needs_real
def test_distance_and_speed_of_the_waving_arm() -> None:
    path = REAL / "cmu_141_16_wave.bvh"
    doc = inspect_json(str(path), "--joints", ",".join(WAVE_ARM), "--rest-at", "0.1")
    times, m = joint_matrices(path, WAVE_ARM)
    assert doc["analysed"] == WAVE_ARM
    rest = m[6]  # the frame nearest 0.1 s at 60 fps
    distance = angle(rest[None], m).max(axis=1)
    np.testing.assert_allclose(doc["distance_deg"], distance, atol=1e-5)
    before = np.r_[0, np.arange(len(times) - 1)]
    after = np.r_[np.arange(1, len(times)), len(times) - 1]
    speed = angle(m[before], m[after]).mean(axis=1) / (times[after] - times[before])
    np.testing.assert_allclose(doc["speed_deg_s"], speed, rtol=1e-6, atol=1e-4)
    # frame 0 is the T-pose (the README of real-data): far from the chosen rest
    assert distance[0] > 45 and doc["distance_deg"][6] == pytest.approx(0.0, abs=1e-6)
    # every suggestion is where the text says: a rest edge at 15 deg or a slow moment
    assert doc["suggestions"]
    for s in doc["suggestions"]:
        f = s["frame"]
        assert s["time"] == pytest.approx(times[f])
        if s["reason"] == "speed minimum":
            assert speed[f] < np.median(speed)
        else:
            assert distance[f] <= 15.0
            neighbour = f + 1 if s["reason"] == "leaves rest" else f - 1
            assert distance[neighbour] > 15.0


GIRL = ROOT / "mpmlc" / "resources" / "girl"


@pytest.mark.parametrize("animation", ["hello_calm", "fold_arms"])
def test_suggestions_find_the_authored_boundaries_of_bundled_gestures(animation: str) -> None:
    """The bundled phases (library.xml, e.g. fold_arms 0, 0.5, 1.1, 2.6, 3.2, 3.75 with a
    still hold 1.1 .. 2.6) are where the arm leaves rest, slows down, stops, moves again
    and comes back: inspect suggests each within 0.15 s."""
    doc = inspect_json(str(GIRL / "footage.glb"), "--animation", animation)
    sample = next(s for s in ET.parse(GIRL / "library.xml").getroot().iter("Sample")
                  if s.get("name") == animation)
    authored = [float(b.get("time", "")) for b in sample.findall("Boundary")]
    suggested = [s["time"] for s in doc["suggestions"]]
    for time in authored:
        assert min(abs(time - s) for s in suggested) <= 0.15, (time, suggested)
    assert len(doc["animations"]) == 14
    # every bundled footage ends at its last boundary; resampled at 120 Hz
    assert doc["duration"] == pytest.approx(authored[-1])
    assert doc["frames"] == round(authored[-1] * 120) + 1


def test_text_report_has_the_plot_and_boundary_line(tmp_path: Path) -> None:
    plot = tmp_path / "hello.svg"
    done = run(str(GIRL / "footage.glb"), "--plot", str(plot))
    assert done.returncode == 0, done.stderr
    text = done.stdout
    sample = next(s for s in ET.parse(GIRL / "library.xml").getroot().iter("Sample")
                  if s.get("name") == "hello_calm")
    end = float(sample.findall("Boundary")[-1].get("time", ""))
    assert text.startswith(f"footage.glb#hello_calm: glTF, 43 animated joints, "
                           f"{round(end * 120) + 1} frames at 120 fps, {end:.3f} s")
    rows = {line.split("|")[0].strip(): line for line in text.splitlines() if "|" in line}
    assert {"distance", "speed", "rest", "bounds"} <= set(rows)
    assert len(rows["distance"].split("|")[1]) == 72
    assert '<Boundary time="' in text
    svg = ET.parse(plot).getroot()
    ns = {"s": "http://www.w3.org/2000/svg"}
    doc = inspect_json(str(GIRL / "footage.glb"))
    for name, key in (("distance", "distance_deg"), ("speed", "speed_deg_s")):
        line = svg.find(f"s:polyline[@class='{name}']", ns)
        assert line is not None
        points = np.array([p.split(",") for p in line.get("points", "").split()], float)
        assert points.shape == (doc["frames"], 2) and np.all(np.diff(points[:, 0]) > 0)
        top = float(line.get("data-top", ""))
        values = np.array(doc[key])
        # y runs down from the panel's top: the value is proportional to the height left
        heights = points[:, 1].max() - points[:, 1]
        lowest = int(np.argmin(values))
        recovered = (heights - heights[lowest]) / 160 * top + values[lowest]
        np.testing.assert_allclose(recovered, np.minimum(values, top), atol=top * 0.002)
    assert len(svg.findall("s:line[@class='boundary']", ns)) == 2 * len(doc["suggestions"])


def test_bad_input_is_a_diagnostic(tmp_path: Path) -> None:
    missing = run(str(tmp_path / "none.bvh"))
    assert missing.returncode == 1 and "error[LP002]" in missing.stderr
    nomatch = run(str(GIRL / "footage.glb"), "--joints", "Tail*")
    assert nomatch.returncode == 1 and "error[G503]" in nomatch.stderr
    assert "hint: joints: spine, chest" in nomatch.stderr
    png = tmp_path / "plot.png"
    wrong = run(str(GIRL / "footage.glb"), "--plot", str(png))
    assert wrong.returncode == 1 and "error[G501]" in wrong.stderr and not png.exists()
    text = tmp_path / "x.txt"
    text.write_text("hello")
    other = run(str(text))
    assert other.returncode == 1 and "not a footage file" in other.stderr


@needs_real
def test_library_md_walkthrough_shows_what_inspect_prints(tmp_path: Path) -> None:
    """docs/library.md's mocap walkthrough: its output block and its picture are what the
    command prints and writes today (on the CMU take, copied under the doc's name)."""
    doc = (ROOT / "docs" / "library.md").read_text(encoding="utf-8")
    block = doc.split("```text\n$ mpmlc inspect 141_16.bvh ", 1)[1].split("```", 1)[0]
    args, shown = block.split("\n", 1)
    (tmp_path / "141_16.bvh").write_bytes((REAL / "cmu_141_16_wave.bvh").read_bytes())
    done = subprocess.run([MPMLC, "inspect", "141_16.bvh", *args.split()], check=False,
                          capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert done.returncode == 0, done.stderr
    assert done.stdout == shown
    assert (tmp_path / "wave.svg").read_bytes() == \
        (ROOT / "docs" / "images" / "inspect" / "141_16_wave.svg").read_bytes()


@needs_real
def test_a_sparse_gltf_animation_is_resampled() -> None:
    """RiggedFigure.gltf keys every joint at 0 and 1.25 s only: inspect resamples at 120 Hz
    (151 frames) and lists the skin's joints that the animation turns."""
    path = REAL.parent / "gltf" / "RiggedFigure.gltf"
    gltf = json.loads(path.read_text())
    turned = {c["target"]["node"] for c in gltf["animations"][0]["channels"]
              if c["target"]["path"] == "rotation"}
    names = [gltf["nodes"][j]["name"] for j in gltf["skins"][0]["joints"] if j in turned]
    doc = inspect_json(str(path))
    assert doc["frames"] == 151 and doc["keys"] == 2
    assert doc["fps"] == pytest.approx(120.0) and doc["duration"] == pytest.approx(1.25)
    assert sorted(j["name"] for j in doc["joints"]) == sorted(names)
