"""Real clients on the VRM bakes: the Khronos glTF validator reports no error on every
.vrm written (and on the .glb scenes), and no warning but the one it gives every VRM 0.x
file (its extension name `VRM` has no vendor prefix); three-vrm loads each bake as a VRM
(every required bone, the mouth and blink expressions) and three.js plays its animation
with the girl's world bone directions."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from tests.vrm.gltf_fk import World
from tests.vrm.test_vrm_avatar import BUNDLED, PAIRS, _angles, _directions, _times, bake
from tests.vrm.vrm_fixtures import vrm0, vrm10

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "e2e"))
from e2e_support import HERE, node_client, run_json

# the warnings a VRM file may have: the validator does not know VRM's extensions, and
# VRM 0.x's extension name "VRM" is not of the VENDOR_name form glTF asks for
ALLOWED = {("INVALID_EXTENSION_NAME_FORMAT", "VRM")}

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(("make", "out"), [(vrm10, "a10.vrm"), (vrm10, "a10.glb"),
                                           (vrm0, "a0.vrm"), (vrm0, "a0.glb"),
                                           (None, "bundled.vrm")])
def test_the_validator_finds_no_error(tmp_path: Path, make: object, out: str) -> None:
    node = node_client()
    if make is None and not BUNDLED.is_file():
        pytest.skip(f"{BUNDLED} is not there (it comes with issue 13c)")
    model = BUNDLED if make is None else make(tmp_path / "avatar.vrm")  # type: ignore[operator]
    name = "girl/girl.vrm" if make is None else model.name
    for path in (model, bake(tmp_path, name, out)[2]):
        report = run_json([node, str(HERE / "validate.mjs"), str(path)])
        issues = report["issues"]
        assert issues["numErrors"] == 0, issues["messages"]
        warnings = {(m["code"], _value(path, m["pointer"])) for m in issues["messages"]
                    if m["severity"] == 1}
        assert warnings <= ALLOWED, issues["messages"]
    assert report["info"]["animationCount"] == 1
    assert report["info"]["materialCount"] >= 4


def _value(path: Path, pointer: str) -> str:
    """What a JSON pointer of the file's JSON points at (a string), for the report."""
    from tests.vrm.gltf_fk import load

    value: object = load(path)[0]
    for part in pointer.strip("/").split("/"):
        value = value[int(part)] if isinstance(value, list) else value[part]  # type: ignore[index]
    return str(value)


REQUIRED = ("hips", "spine", "head", "leftUpperArm", "leftLowerArm", "leftHand",
            "rightUpperArm", "rightLowerArm", "rightHand", "leftUpperLeg", "leftLowerLeg",
            "leftFoot", "rightUpperLeg", "rightLowerLeg", "rightFoot")
_CANON = {"ThumbMetacarpal": "ThumbProximal", "ThumbProximal": "ThumbIntermediate"}


def _canonical(bone: str) -> str:
    """three-vrm names every avatar's bones as VRM 1.0; PAIRS uses 0.x's thumb."""
    for new, old in _CANON.items():
        if bone.endswith(new):
            return bone[:-len(new)] + old
    return bone


@pytest.mark.parametrize(("model", "out", "turned", "largest"), [
    ("a10", "b10.vrm", False, 0.05), ("a0", "b0.glb", False, 0.05),
    ("a0", "b0.vrm", True, 0.05), ("girl/girl.vrm", "bundled.vrm", False, 2.0)])
def test_three_vrm_loads_the_bake_and_three_plays_it(tmp_path: Path, model: str, out: str,
                                                     turned: bool, largest: float) -> None:
    node = node_client()
    if not (HERE / "node_modules" / "@pixiv" / "three-vrm" / "package.json").is_file():
        pytest.skip("npm package @pixiv/three-vrm is not installed: run `npm ci` in tests/e2e")
    if model.startswith("girl/"):
        if not BUNDLED.is_file():
            pytest.skip(f"{BUNDLED} is not there (it comes with issue 13c)")
    else:
        (vrm10 if model == "a10" else vrm0)(tmp_path / f"{model}.vrm")
        model = f"{model}.vrm"
    code, report, girl = bake(tmp_path, "girl", "girl.glb")
    assert code == 0, report
    code, report, path = bake(tmp_path, model, out)
    assert code == 0, report
    times = _times(girl)
    result = run_json([node, str(HERE / "three_vrm_bake.mjs"), str(path),
                       *(f"{t:.6f}" for t in times)])
    assert result["warnings"] == []
    assert result["metaVersion"] == ("0" if "a0" in model else "1")
    assert set(REQUIRED) <= set(result["bones"])
    assert {"aa", "ih", "ou", "ee", "oh", "blink"} <= set(result["expressions"])
    raw = {_canonical(b): np.array(p) for b, p in result["raw"].items()}
    got = np.stack([raw[b] - raw[a] for a, b in PAIRS], axis=1)
    got /= np.linalg.norm(got, axis=-1, keepdims=True)
    world = World(girl, times)
    expected = _directions(world, world.by_name())
    if turned:  # a VRM 0.x file faces -Z
        expected = expected * np.array([-1.0, 1.0, -1.0])
    assert np.max(_angles(got, expected)) < largest
