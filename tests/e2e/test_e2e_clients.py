"""Real clients on real bakes: the Khronos validator, three.js in Node, Blender headless."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from e2e_support import HERE, blender_client, get_bake, node_client, run_json, variants

from mpmlc.bake.evaluate import evaluate_track

pytestmark = pytest.mark.slow  # real clients (Blender, Khronos validator, three.js), every sample


@pytest.mark.parametrize("variant", variants())
def test_khronos_validator_finds_nothing(variant: str, bake_dir: Path) -> None:
    node = node_client()
    bake = get_bake(variant, bake_dir)
    report = run_json([node, str(HERE / "validate.mjs"), str(bake.path)])
    issues = report["issues"]
    assert issues["numErrors"] == 0 and issues["numWarnings"] == 0, issues["messages"]
    assert report["info"]["animationCount"] == 1


def _check_times(bake) -> np.ndarray:  # type: ignore[no-untyped-def]
    """A dozen frame times: the ends, and ten spread over the presentation."""
    from mpmlc.bake.evaluate import frame_times

    frames = frame_times(bake.timeline.duration, bake.fps)
    pick = np.unique(np.linspace(0, frames.size - 1, 12).round().astype(int))
    return frames[pick]


@pytest.mark.parametrize("variant", [v for v in variants() if "tolerance" not in v])
def test_three_js_plays_what_mpmlc_evaluates(variant: str, bake_dir: Path) -> None:
    import bake_readback

    node = node_client()
    bake = get_bake(variant, bake_dir)
    times = _check_times(bake)
    result = run_json([node, str(HERE / "three_pose.mjs"), str(bake.path)]
                      + [repr(float(t)) for t in times])
    assert result["duration"] == pytest.approx(bake.timeline.duration, abs=1e-4)
    doc, _ = bake_readback.load(bake.path)
    skins = {s["name"]: s for s in doc["skins"]}
    worst = 0.0
    checked = 0
    for track in bake.timeline.tracks:
        ours, root = evaluate_track(track, times, bake.timeline.duration, bake.secondary)
        skin = skins[track.entity.name]
        for j, node_index in enumerate(skin["joints"]):
            entry = result["nodes"].get(str(node_index))
            if entry is None:  # not animated: three.js keeps the node's rest rotation
                rest = np.array(doc["nodes"][node_index]["rotation"])
                assert np.abs(np.abs(ours[:, j] @ rest) - 1.0).max() < 1e-6
                continue
            assert entry["found"], entry["name"]
            theirs = np.array(entry["q"])
            sign = np.sign(np.sum(theirs * ours[:, j], axis=-1))[:, None]
            worst = max(worst, float(np.abs(theirs * sign - ours[:, j]).max()))
            checked += 1
        root_node = skin["skeleton"]
        entry = result["nodes"].get(str(root_node))
        if entry is not None and entry["p"]:
            assert np.abs(np.array(entry["p"]) - root).max() < 1e-4
    assert checked > 0
    assert worst < 1e-4, worst


@pytest.mark.parametrize("variant", variants())
def test_blender_imports_the_bake(variant: str, bake_dir: Path) -> None:
    blender = blender_client()
    bake = get_bake(variant, bake_dir)
    result = run_json([blender, "--background", "--factory-startup", "--python",
                       str(HERE / "blender_import.py"), "--", str(bake.path), str(bake.fps)],
                      marker="MPMLC_RESULT ")
    assert result["errors"] == []
    entities = {t.entity.name: t for t in bake.timeline.tracks}
    assert set(result["armatures"]) == set(entities)
    end = bake.timeline.duration * round(bake.fps) / bake.fps * bake.fps
    for name, arm in result["armatures"].items():
        skeleton = entities[name].library.skeleton
        assert arm["bones"] == len(skeleton.names)
        assert set(arm["bone_names"]) == set(skeleton.names)
        assert arm["action"] is not None
        lo, hi = result["actions"][arm["action"]]["frame_range"]
        assert lo == pytest.approx(0.0, abs=1e-3)
        assert hi == pytest.approx(end, abs=0.05)
    assert len(result["meshes"]) == len(entities)
