"""A VRM 1.0 avatar made from a character GLB, for the three-vrm tests when no shipped
.vrm exists (mpmlc/resources/<name>/<name>.vrm from the bundled characters' author
scripts wins whenever it is there: `avatar_path`).

The GLB's joints (named after the humanoid bones, as the bundled girl's are) are turned
into a T-pose written here on its own, independently of mpmlc/vrm/bones.py: each arm,
hand and finger joint turns, in world space, by the smallest rotation that points it at
its child along +X (the avatar's left) or -X, thumbs halfway to +Z, legs straight down;
`scale` stretches every joint offset (a taller body for the second avatar). The
VRMC_vrm extension is written by hand: meta, the humanoid map (VRM 1.0 thumb names),
and the mouth and blink morph targets as expressions.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pygltflib

REPO = Path(__file__).resolve().parents[2]
RESOURCES = REPO / "mpmlc" / "resources"
_THUMB = {"ThumbProximal": "ThumbMetacarpal", "ThumbIntermediate": "ThumbProximal"}
_PRESETS = ("aa", "ih", "ou", "ee", "oh", "blink")
# a limb joint -> the child it points at in the T-pose
_AIM = {"UpperArm": "LowerArm", "LowerArm": "Hand", "Hand": "MiddleProximal",
        "UpperLeg": "LowerLeg", "LowerLeg": "Foot"}
for _f in ("Thumb", "Index", "Middle", "Ring", "Little"):
    _AIM.update({f"{_f}Proximal": f"{_f}Intermediate", f"{_f}Intermediate": f"{_f}Distal"})


def shipped_avatar(name: str) -> Path | None:
    path = RESOURCES / name / f"{name}.vrm"
    return path if path.is_file() else None


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def _qinv(q: np.ndarray) -> np.ndarray:
    return np.array([-q[0], -q[1], -q[2], q[3]])


def _rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return _qmul(_qmul(q, np.array([*v, 0.0])), _qinv(q))[:3]


def _arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    q = np.array([*np.cross(a, b), 1.0 + float(a @ b)])
    return q / np.linalg.norm(q)


def _target(name: str) -> np.ndarray | None:
    side = 1.0 if name.startswith("left") else -1.0
    part = name.removeprefix("left").removeprefix("right")
    if part.startswith("Thumb"):
        return np.array([side, 0.0, 1.0]) / np.sqrt(2.0)
    if part in ("UpperArm", "LowerArm", "Hand") or part.startswith(("Index", "Middle", "Ring",
                                                                    "Little")):
        return np.array([side, 0.0, 0.0])
    if part in ("UpperLeg", "LowerLeg"):
        return np.array([0.0, -1.0, 0.0])
    return None


def vrm_from_glb(glb: Path, out: Path, scale: float = 1.0, title: str = "fixture") -> Path:
    gltf = pygltflib.GLTF2().load(str(glb))
    nodes = gltf.nodes
    by_name = {n.name: i for i, n in enumerate(nodes)}
    parent = {c: i for i, n in enumerate(nodes) for c in (n.children or [])}
    order = [i for i in range(len(nodes)) if i not in parent]
    k = 0
    while k < len(order):
        order.extend(nodes[order[k]].children or [])
        k += 1
    world: dict[int, np.ndarray] = {}
    pos: dict[int, np.ndarray] = {}
    for i in order:  # rest world rotations and positions
        n = nodes[i]
        local = np.array(n.rotation or [0.0, 0.0, 0.0, 1.0])
        t = np.array(n.translation or [0.0, 0.0, 0.0]) * scale
        p = parent.get(i)
        world[i] = local if p is None else _qmul(world[p], local)
        pos[i] = t if p is None else pos[p] + _rotate(world[p], t)
    arcs: dict[int, np.ndarray] = {}
    for i in order:
        name = nodes[i].name
        side = "left" if name.startswith("left") else "right"
        target = _target(name)
        aim = _AIM.get(name.removeprefix(side))
        if target is not None and aim is not None and side + aim in by_name:
            arcs[i] = _arc(pos[by_name[side + aim]] - pos[i], target)
        elif target is not None and i in parent:
            arcs[i] = arcs.get(parent[i], np.array([0.0, 0.0, 0.0, 1.0]))
        else:
            arcs[i] = np.array([0.0, 0.0, 0.0, 1.0])
    posed = {i: _qmul(arcs[i], world[i]) for i in order}
    for i in order:
        n = nodes[i]
        if n.mesh is not None:
            continue
        p = parent.get(i)
        n.rotation = [float(v) for v in (posed[i] if p is None
                                         else _qmul(_qinv(posed[p]), posed[i]))]
        if n.translation is not None:
            n.translation = [float(v) * scale for v in n.translation]
    human: dict[str, Any] = {}
    for i, n in enumerate(nodes):
        if n.mesh is None and n.skin is None:
            bone = n.name
            for old, new in _THUMB.items():
                bone = bone.replace(old, new)
            human[bone] = {"node": i}
    body = next(i for i, n in enumerate(nodes) if n.mesh is not None)
    targets = gltf.meshes[nodes[body].mesh].extras.get("targetNames", [])
    expressions: dict[str, Any] = {"preset": {}, "custom": {}}
    for index, target_name in enumerate(targets):
        group = "preset" if target_name in _PRESETS else "custom"
        expressions[group][target_name] = {
            "morphTargetBinds": [{"node": body, "index": index, "weight": 1.0}]}
    gltf.extensionsUsed = [*(gltf.extensionsUsed or []), "VRMC_vrm"]
    gltf.extensions = {**(gltf.extensions or {}), "VRMC_vrm": {
        "specVersion": "1.0",
        "meta": {"name": title, "version": "1", "authors": ["mpmlc tests"],
                 "licenseUrl": "https://vrm.dev/licenses/1.0/",
                 "avatarPermission": "everyone", "commercialUsage": "corporation"},
        "humanoid": {"humanBones": human},
        "expressions": {k: v for k, v in expressions.items() if v}}}
    for accessor in gltf.accessors:  # pygltflib reads a sparse accessor's absent offset as 0
        if accessor.bufferView is None:
            accessor.byteOffset = None
    gltf.save_binary(str(out))
    return out


def avatar_path(name: str, folder: Path) -> tuple[Path, bool]:
    """(the .vrm for `name`, whether it is the shipped one): the shipped girl.vrm or
    ken.vrm when it exists, else a fixture from girl.glb (ken: 1.12 times her size)."""
    shipped = shipped_avatar(name)
    if shipped is not None:
        return shipped, True
    out = folder / f"{name}-fixture.vrm"
    if not out.exists():
        vrm_from_glb(RESOURCES / "girl" / "girl.glb", out, 1.12 if name == "ken" else 1.0,
                     f"{name} (fixture)")
    return out, False
