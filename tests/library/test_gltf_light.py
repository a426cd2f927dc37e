"""The pygltflib-free glTF decoder gives the attributes pygltflib's from_json gives, or
steps aside (then the caller decodes with pygltflib, as before)."""

from __future__ import annotations

import dataclasses
import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pygltflib
import pytest

from mpmlc.library.gltf_footage import _glb_chunks
from mpmlc.library.gltf_light import GltfObject, light_from_json

ROOT = Path(__file__).resolve().parents[2]
FILES = sorted([*ROOT.glob("mpmlc/resources/**/*.glb"), *ROOT.glob("mpmlc/resources/**/*.vrm"),
                *ROOT.glob("samples/**/*.glb"), *ROOT.glob("samples/**/*.gltf"),
                *ROOT.glob("tests/data/**/*.glb"), *ROOT.glob("tests/data/**/*.gltf"),
                *ROOT.glob("tests/data/**/*.vrm")])


def _same(light: Any, ref: Any) -> bool:
    """Every field of pygltflib's object is the light object's attribute, equal."""
    if isinstance(ref, pygltflib.Attributes):  # any keys: compare all of them
        return isinstance(light, GltfObject) and \
            {k: v for k, v in vars(light).items() if k != "_kind"} == vars(ref)
    if dataclasses.is_dataclass(ref):
        return isinstance(light, GltfObject) and light._kind == type(ref).__name__ and all(
            _same(getattr(light, f.name), getattr(ref, f.name))
            for f in dataclasses.fields(ref))
    if type(light) is not type(ref):
        return False
    if isinstance(ref, list):
        return len(light) == len(ref) and all(_same(x, y) for x, y in zip(light, ref))
    if isinstance(ref, dict):
        return light.keys() == ref.keys() and all(_same(light[k], ref[k]) for k in ref)
    return bool(light == ref)


def _raw(path: Path) -> Any:
    data = path.read_bytes()
    return json.loads(_glb_chunks(data)[0] if data[:4] == b"glTF" else data)


@pytest.mark.parametrize("path", FILES, ids=lambda p: str(p.relative_to(ROOT)))
def test_light_objects_equal_pygltflib(path: Path) -> None:
    try:
        raw = _raw(path)
    except Exception:  # broken on purpose (hostile tests): not this test's business
        pytest.skip("not parseable JSON")
    light = light_from_json(raw)
    if light is None:
        return
    assert _same(light, pygltflib.GLTF2.from_json(json.dumps(raw)))


def test_the_comparison_sees_a_difference() -> None:
    raw = _raw(ROOT / "mpmlc/resources/girl/footage.glb")
    light = light_from_json(raw)
    assert light is not None
    light.accessors[3].count += 1
    assert not _same(light, pygltflib.GLTF2.from_json(json.dumps(raw)))


def test_bundled_files_take_the_light_path() -> None:
    for name in ("girl/footage.glb", "girl/girl.glb", "ken/footage.glb", "ken/ken.glb"):
        path = ROOT / "mpmlc/resources" / name
        if path.exists():
            assert light_from_json(_raw(path)) is not None, name


@pytest.mark.parametrize("raw", [
    {"asset": {"version": "2.0"}, "nodes": [{"translation": "abc"}]},
    {"asset": {"version": "2.0"}, "nodes": [{"children": [1.5]}]},
    {"asset": {"version": "2.0"}, "accessors": [{"count": True, "componentType": 5126,
                                                 "type": "SCALAR"}]},
    {"asset": {"version": "2.0"}, "nodes": [{"name": "a", "unknown": 1}]},
    {"asset": {"version": "2.0"}, "scene": None},
    {"asset": {"version": "2.0"}, "meshes": [{"primitives": [{"attributes": {"POSITION": "0"}}]}]},
    {"asset": "2.0"},
])
def test_steps_aside_when_unsure(raw: dict[str, Any]) -> None:
    assert light_from_json(raw) is None


def test_simulate_does_not_import_pygltflib() -> None:
    # a simulate loads the girl's library (footage.glb, girl.glb): no pygltflib on that path
    code = ("import sys; from mpmlc.cli import main\n"
            "try:\n    main(['simulate', 'samples/presentations/showroom.mpml', '-q'])\n"
            "except SystemExit as exit:\n    assert exit.code == 0, exit.code\n"
            "assert 'pygltflib' not in sys.modules\n"
            "assert 'mpmlc.library.types' in sys.modules\n")
    # the library read from its files (no cache), in the suite's environment otherwise
    env = {**os.environ, "MPMLC_ESPEAK": "none", "PATH": "", "MPMLC_CACHE": "off"}
    subprocess.run([sys.executable, "-c", code], cwd=ROOT, check=True,
                   capture_output=True, env=env)
