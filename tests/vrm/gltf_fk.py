"""Forward kinematics of any glTF file at its animation's key times (test code, numpy only,
none of mpmlc's): every node's world position and rotation, from the nodes' rest TRS and
the channels of the first animation, and the humanoid bones a VRM file names."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from tests.retarget.fk import qmul, rotate
from tests.vrm.vrm_fixtures import accessor as _accessor
from tests.vrm.vrm_fixtures import read_glb as load

__all__ = ["World", "accessor", "load", "vrm_bones"]


def accessor(doc: dict[str, Any], blob: bytes, i: int) -> np.ndarray:
    """An accessor's values as float64 (count, width)."""
    return _accessor(doc, blob, i).astype(np.float64)


class World:
    """World positions (F, N, 3) and rotations (F, N, 4) of every node at `times` (which
    must be key times of every channel: a bake with --tolerance 0 keys every frame)."""

    def __init__(self, path: Path, times: np.ndarray) -> None:
        doc, blob = load(path)
        self.doc = doc
        nodes = doc["nodes"]
        frames, count = times.size, len(nodes)
        t = np.array([n.get("translation", [0, 0, 0]) for n in nodes], float)
        r = np.array([n.get("rotation", [0, 0, 0, 1]) for n in nodes], float)
        local_t = np.broadcast_to(t, (frames, count, 3)).copy()
        local_r = np.broadcast_to(r, (frames, count, 4)).copy()
        self.weights: dict[int, np.ndarray] = {}
        for anim in doc.get("animations", [])[:1]:
            for ch in anim["channels"]:
                sampler = anim["samplers"][ch["sampler"]]
                keys = accessor(doc, blob, sampler["input"])[:, 0]
                values = accessor(doc, blob, sampler["output"])
                at = np.searchsorted(keys, times - 1e-6)
                at = np.clip(at, 0, keys.size - 1)
                node, kind = ch["target"]["node"], ch["target"]["path"]
                if kind == "weights":
                    self.weights[node] = values.reshape(keys.size, -1)[at]
                    continue
                assert np.allclose(keys[at], times, atol=1e-4), "sample at key times"
                (local_t if kind == "translation" else local_r)[:, node] = values[at]
        parent = {c: p for p, n in enumerate(nodes) for c in n.get("children", [])}
        self.pos = np.zeros((frames, count, 3))
        self.rot = np.zeros((frames, count, 4))
        done: set[int] = set()

        def visit(j: int) -> None:
            if j in done:
                return
            p = parent.get(j)
            if p is None:
                self.pos[:, j], self.rot[:, j] = local_t[:, j], local_r[:, j]
            else:
                visit(p)
                self.pos[:, j] = self.pos[:, p] + rotate(self.rot[:, p], local_t[:, j])
                self.rot[:, j] = qmul(self.rot[:, p], local_r[:, j])
            done.add(j)
        for j in range(count):
            visit(j)

    def by_name(self) -> dict[str, int]:
        return {n.get("name", ""): i for i, n in enumerate(self.doc["nodes"])}


THUMB_10 = {"ThumbMetacarpal": "ThumbProximal", "ThumbProximal": "ThumbIntermediate"}


def vrm_bones(doc: dict[str, Any]) -> dict[str, int]:
    """Humanoid bone (0.x spelling) -> node, as the file's VRM extension says."""
    ext = doc["extensions"]
    if "VRMC_vrm" in ext:
        out = {}
        for name, spec in ext["VRMC_vrm"]["humanoid"]["humanBones"].items():
            for new, old in THUMB_10.items():
                if name.endswith(new):
                    name = name[:-len(new)] + old
                    break
            out[name] = spec["node"]
        return out
    return {b["bone"]: b["node"] for b in ext["VRM"]["humanoid"]["humanBones"]}
