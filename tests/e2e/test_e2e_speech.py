"""Lip sync in real clients: three.js plays the morph-target animation as mpmlc computed
it, and Blender renders an open mouth on a spoken frame and a shut one in silence."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from e2e_support import HERE, blender_client, get_bake, node_client, run_json

from mpmlc.bake.mouth import morph_weights
from mpmlc.speech.visemes import VISEMES

pytestmark = pytest.mark.slow  # real clients (three.js, Blender)


def _spoken_and_silent(bake) -> tuple[float, float, np.ndarray]:  # type: ignore[no-untyped-def]
    """The frame times of the widest-open `aa` and of a frame before anyone speaks."""
    from mpmlc.bake.evaluate import frame_times

    times = frame_times(bake.timeline.duration, bake.fps)
    names = ("aa", "ih", "ou", "ee", "oh", "closed", "blink")
    weights = morph_weights(bake.timeline, "yuki", names, times)
    first = min(u.start for u in bake.timeline.utterances)
    silent = times[(times < first - 0.2) & (weights[:, :len(VISEMES)].max(axis=1) == 0)
                   & (weights[:, -1] == 0)]
    return float(times[np.argmax(weights[:, 0])]), float(silent[len(silent) // 2]), times


def test_three_js_plays_the_mouth(bake_dir: Path) -> None:
    node = node_client()
    bake = get_bake("showroom", bake_dir)
    _, _, times = _spoken_and_silent(bake)
    pick = times[::7]
    result = run_json([node, str(HERE / "three_morph.mjs"), str(bake.path)]
                      + [repr(float(t)) for t in pick])
    # three.js makes one mesh per glTF primitive (per material), each with the targets
    meshes = [m for m in result["meshes"] if m.startswith("yuki_body")]
    assert meshes and sorted(result["tracks"]) == sorted(
        f"{m}.morphTargetInfluences" for m in meshes)
    for mesh in meshes:
        theirs = result["meshes"][mesh]
        names = tuple(theirs)
        ours = morph_weights(bake.timeline, "yuki", names, pick)
        for k, name in enumerate(names):
            # float32 key times and values: within 1e-4, as the rotations (test_e2e_clients)
            assert np.abs(np.array(theirs[name]) - ours[:, k]).max() < 1e-4, (mesh, name)
        assert max(theirs["aa"]) > 0.9 and min(theirs["aa"]) == 0.0


def test_blender_renders_an_open_mouth_when_she_speaks(bake_dir: Path, tmp_path: Path) -> None:
    blender = blender_client()
    bake = get_bake("showroom", bake_dir)
    spoken, silent, _ = _spoken_and_silent(bake)
    frames = [round(spoken * bake.fps), round(silent * bake.fps)]
    result = run_json([blender, "--background", "--factory-startup", "--python",
                       str(HERE / "blender_mouth.py"), "--", str(bake.path), str(bake.fps),
                       str(tmp_path)] + [str(f) for f in frames], marker="MPMLC_RESULT ")
    open_, shut = (result["frames"][str(f)] for f in frames)
    assert open_["aa"] == pytest.approx(1.0, abs=1e-3) and shut["aa"] == 0.0
    # the picture: the mouth's dark area is several times larger, and so is its height
    assert open_["dark_pixels"] > 3 * shut["dark_pixels"] > 0
    assert open_["height"] > 3 * shut["height"]
