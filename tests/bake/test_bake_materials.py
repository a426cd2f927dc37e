"""The bake keeps the character's materials: each primitive of the model's mesh keeps its
own material (skin, hair and eyes are not the dress's colour), read back from the GLB."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from bake_readback import accessor, load
from click.testing import CliRunner

from mpmlc.cli import main
from mpmlc.paths import bundled_resources

SAMPLE = (Path(__file__).resolve().parents[2] / "samples" / "presentations"
          / "minimal_published.mpml")


def _triangles(doc: dict, blob: bytes, primitive: dict) -> np.ndarray:
    """A primitive's triangles as rest-pose vertex positions (T, 3, 3)."""
    positions = accessor(doc, blob, primitive["attributes"]["POSITION"]).astype(np.float64)
    indices = accessor(doc, blob, primitive["indices"]).astype(np.int64).reshape(-1, 3)
    return positions[indices]


def test_bake_keeps_every_material_of_the_model(tmp_path: Path) -> None:
    out = tmp_path / "minimal.glb"
    result = CliRunner().invoke(main, ["bake", str(SAMPLE), "-o", str(out)])
    assert result.exit_code == 0, result.output
    model, model_blob = load(bundled_resources() / "girl" / "girl.glb")
    baked, baked_blob = load(out)
    assert len(model["materials"]) == 4
    assert ([m["name"] for m in baked["materials"]]
            == [m["name"] for m in model["materials"]])
    for mine, theirs in zip(baked["materials"], model["materials"]):
        assert mine["pbrMetallicRoughness"] == theirs["pbrMetallicRoughness"]
        assert mine.get("doubleSided", False) == theirs.get("doubleSided", False)
    body = next(n for n in baked["nodes"] if n.get("skin") is not None and "mesh" in n)
    baked_prims = baked["meshes"][body["mesh"]]["primitives"]
    model_prims = model["meshes"][0]["primitives"]
    assert len(baked_prims) == len(model_prims) == 4
    for mine, theirs in zip(baked_prims, model_prims):
        # the same material by name, and the same triangles (rest-pose positions)
        assert (baked["materials"][mine["material"]]["name"]
                == model["materials"][theirs["material"]]["name"])
        np.testing.assert_array_equal(_triangles(baked, baked_blob, mine),
                                      _triangles(model, model_blob, theirs))
