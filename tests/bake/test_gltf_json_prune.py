"""gltf_pack writes the JSON that pygltflib's own ``to_json`` writes, byte for byte, while
pruning empty values in the same walk as the conversion (`_pruned_dict`): the edge cases
of pygltflib's ``delete_empty_keys`` (emptiness judged before a value's own pruning, no
pruning under "extensions", dicts in lists pruned but not lists in lists), on a glTF of
every such case and on a baked sample. A negative control prunes everywhere after the
conversion and is told apart."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pygltflib

from mpmlc import pipeline
from mpmlc.bake import bake_timeline, gltf_pack
from mpmlc.bake.options import BakeOptions
from mpmlc.diagnostics import Sink
from mpmlc.front.options import FrontOptions
from mpmlc.timeline.options import TimelineOptions

ROOT = Path(__file__).resolve().parents[2]


def _pygltflib(gltf: pygltflib.GLTF2) -> bytes:
    return gltf.to_json(separators=(",", ":"), allow_nan=False).encode("utf-8")


def _edge_cases() -> pygltflib.GLTF2:
    extras: dict[str, Any] = {
        "none": None, "empty_text": "", "text": "x", "zero": 0, "false": False,
        "empty_list": [], "empty_dict": {},
        "emptied": {"only": None},  # empty only after its own pruning: kept as {}
        "nested": {"a": {"b": None, "c": [], "d": 1}, "extensions": {"e": None, "f": {}}},
        "extensions": {"kept": None, "also": {}},  # not pruned below "extensions"
        "list": [{"x": None, "y": [1]}, [{"z": None}], None, "", {"w": {}}],
        "list_of_lists": [[{"deep": None}]],
    }
    node = pygltflib.Node(name="n", extras={"n": None, "m": {"k": []}},
                          extensions={"EXT_a": {"v": None}})
    empty_node = pygltflib.Node()  # every field None or empty: a dict of its fields
    return pygltflib.GLTF2(asset=pygltflib.Asset(version="2.0", generator="t"),
                           nodes=[node, empty_node],
                           scenes=[pygltflib.Scene(nodes=[0, 1], extras=extras)],
                           extras={"inner": [node], "tuple": (1, None)})


def test_the_json_is_pygltflibs_on_every_edge_case() -> None:
    gltf = _edge_cases()
    assert gltf_pack._json_bytes(gltf) == _pygltflib(gltf)


def test_the_json_is_pygltflibs_on_a_baked_sample(tmp_path: Path) -> None:
    sink = Sink()
    path = ROOT / "samples" / "presentations" / "showroom.mpml"
    timeline = pipeline.simulate(path, FrontOptions(), TimelineOptions(speech_library=None),
                                 sink)
    assert timeline is not None
    out = tmp_path / "s.glb"
    assert bake_timeline(timeline, BakeOptions(out, no_audio=True), sink)
    gltf = pygltflib.GLTF2.load_binary(str(out))
    assert gltf_pack._json_bytes(gltf) == _pygltflib(gltf)
    assert json.loads(gltf_pack._json_bytes(gltf))["scenes"][0]["extras"]["mpmlc"]


def test_pruning_after_the_conversion_everywhere_is_told_apart() -> None:
    """Negative control: prune every dict and list after converting (the naive form)."""
    def prune(value: Any) -> Any:
        if isinstance(value, dict):
            return {k: prune(v) for k, v in value.items()
                    if v is not None and not (hasattr(v, "__iter__") and len(v) == 0)}
        if isinstance(value, list):
            return [prune(v) for v in value]
        return value

    gltf = _edge_cases()
    naive = json.dumps(prune(gltf_pack._asdict(gltf)), cls=pygltflib.JsonEncoder,
                       separators=(",", ":"), allow_nan=False).encode("utf-8")
    assert naive != _pygltflib(gltf)
