"""A test character unlike the bundled girl, written as a GLB by plain numpy and pygltflib.

Built from the girl's rest skeleton (read from girl.glb's JSON, its own forward
kinematics here) with:

- Mixamo joint names (``mixamorig:Hips``, ``mixamorig:LeftForeArm``, ...);
- other proportions: 1.3 times taller, the arms (upper arm, forearm, hand, fingers) 1.2
  times longer again;
- a T-pose rest: each arm chain turned rigidly about its shoulder joint until the upper
  arm is horizontal;
- bone-local axes that differ from the girl's: every joint's rest world rotation is a
  seeded random rotation (children's translations follow, so positions are unchanged);
- a skinned mesh: a small tetrahedron at every joint, bound rigidly to it.
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

GIRL = Path(__file__).resolve().parents[2] / "mpmlc" / "resources" / "girl" / "girl.glb"
HEIGHT = 1.3
ARMS = 1.2
_FINGERS = {"Thumb": "Thumb", "Index": "Index", "Middle": "Middle", "Ring": "Ring",
            "Little": "Pinky"}
_PARTS = {"Proximal": 1, "Intermediate": 2, "Distal": 3}
_LIMBS = {"Shoulder": "Shoulder", "UpperArm": "Arm", "LowerArm": "ForeArm", "Hand": "Hand",
          "UpperLeg": "UpLeg", "LowerLeg": "Leg", "Foot": "Foot", "Toes": "ToeBase"}
_CENTRE = {"hips": "Hips", "spine": "Spine", "chest": "Spine1", "upperChest": "Spine2",
           "neck": "Neck", "head": "Head"}


def mixamo_name(vrm: str) -> str:
    """The Mixamo name of a VRM humanoid bone name."""
    if vrm in _CENTRE:
        return "mixamorig:" + _CENTRE[vrm]
    side = "Left" if vrm.startswith("left") else "Right"
    rest = vrm[len("left"):] if side == "Left" else vrm[len("right"):]
    if rest in _LIMBS:
        return f"mixamorig:{side}{_LIMBS[rest]}"
    for finger, own in _FINGERS.items():
        for part, n in _PARTS.items():
            if rest == finger + part:
                return f"mixamorig:{side}Hand{own}{n}"
    raise KeyError(vrm)


def _qmul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return np.array([aw * bx + ax * bw + ay * bz - az * by, aw * by - ax * bz + ay * bw + az * bx,
                     aw * bz + ax * by - ay * bx + az * bw, aw * bw - ax * bx - ay * by - az * bz])


def _qinv(q: np.ndarray) -> np.ndarray:
    return np.array([-q[0], -q[1], -q[2], q[3]])


def _qrot(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return _qmul(_qmul(q, np.array([*v, 0.0])), _qinv(q))[:3]


def _matrix(q: np.ndarray) -> np.ndarray:
    return np.stack([_qrot(q, e) for e in np.eye(3)], axis=1)


def _arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    a, b = a / np.linalg.norm(a), b / np.linalg.norm(b)
    q = np.array([*np.cross(a, b), 1.0 + a @ b])
    return q / np.linalg.norm(q)


def girl_rest() -> tuple[list[str], list[int], np.ndarray]:
    """The girl's joint names, parents and world rest positions, from girl.glb's JSON."""
    data = GIRL.read_bytes()
    length = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + length])
    nodes = doc["nodes"]
    joints = doc["skins"][0]["joints"]
    parent_of = {c: p for p, n in enumerate(nodes) for c in n.get("children", [])}
    names = [nodes[j]["name"] for j in joints]
    parents = [joints.index(parent_of[j]) if parent_of.get(j) in joints else -1 for j in joints]
    pos = np.zeros((len(joints), 3))
    rot = [np.array([0.0, 0, 0, 1])] * len(joints)
    for i, j in enumerate(joints):  # the girl's joints come parents first
        t = np.array(nodes[j].get("translation", [0, 0, 0]), dtype=float)
        r = np.array(nodes[j].get("rotation", [0, 0, 0, 1]), dtype=float)
        p = parents[i]
        pos[i] = t if p < 0 else pos[p] + _qrot(rot[p], t)
        rot[i] = r if p < 0 else _qmul(rot[p], r)
    return names, parents, pos


def character() -> tuple[list[str], list[int], np.ndarray, np.ndarray]:
    """The test character: Mixamo names, parents, world rest positions (J, 3) and world
    rest rotations (J, 4) (the bone-local axes)."""
    names, parents, pos = girl_rest()
    pos = pos * HEIGHT
    index = {n: i for i, n in enumerate(names)}

    def below(j: int) -> list[int]:
        out = [j]
        for k, p in enumerate(parents):
            if p in out and k not in out:
                out.append(k)
        return out

    for side, sign in (("left", 1.0), ("right", -1.0)):
        shoulder = index[side + "UpperArm"]
        chain = below(shoulder)
        origin = pos[shoulder].copy()
        pos[chain] = origin + (pos[chain] - origin) * ARMS  # longer arms
        turn = _arc(pos[index[side + "LowerArm"]] - origin, np.array([sign, 0.0, 0.0]))
        pos[chain] = origin + np.array([_qrot(turn, v) for v in pos[chain] - origin])
    rng = np.random.default_rng(12)
    axes = rng.normal(size=(len(names), 4))
    axes /= np.linalg.norm(axes, axis=1, keepdims=True)
    return [mixamo_name(n) for n in names], parents, pos, axes


def write_glb(path: Path) -> None:
    """The test character as a GLB (skin, mesh, no animation)."""
    import pygltflib

    names, parents, pos, axes = character()
    count = len(names)
    nodes = []
    for j in range(count):
        p = parents[j]
        if p < 0:
            t, r = pos[j], axes[j]
        else:
            t = _qrot(_qinv(axes[p]), pos[j] - pos[p])
            r = _qmul(_qinv(axes[p]), axes[j])
        nodes.append(pygltflib.Node(name=names[j], translation=[float(v) for v in t],
                                    rotation=[float(v) for v in r / np.linalg.norm(r)],
                                    children=[k for k in range(count) if parents[k] == j]
                                    or None))
    tetra = np.array([[0.02, 0, 0], [-0.01, 0.017, 0], [-0.01, -0.017, 0], [0, 0, 0.03]])
    positions = (pos[:, None, :] + tetra[None]).reshape(-1, 3).astype(np.float32)
    faces = np.array([[0, 1, 2], [0, 3, 1], [1, 3, 2], [2, 3, 0]])
    indices = (faces[None] + 4 * np.arange(count)[:, None, None]).reshape(-1).astype(np.uint16)
    joints = np.zeros((4 * count, 4), dtype=np.uint8)
    joints[:, 0] = np.repeat(np.arange(count), 4)
    weights = np.zeros((4 * count, 4), dtype=np.float32)
    weights[:, 0] = 1.0
    ibm = np.zeros((count, 4, 4))
    for j in range(count):
        m = np.eye(4)
        m[:3, :3] = _matrix(axes[j])
        m[:3, 3] = pos[j]
        ibm[j] = np.linalg.inv(m)
    ibm = np.swapaxes(ibm, 1, 2).astype(np.float32)  # column-major
    blobs = [positions.tobytes(), indices.tobytes() + b"\0" * (-indices.nbytes % 4),
             joints.tobytes(), weights.tobytes(), ibm.tobytes()]
    views, offset = [], 0
    for k, blob in enumerate(blobs):
        target = {0: 34962, 1: 34963, 2: 34962, 3: 34962}.get(k)
        views.append(pygltflib.BufferView(buffer=0, byteOffset=offset,
                                          byteLength=len(blob), target=target))
        offset += len(blob)
    accessors = [
        pygltflib.Accessor(bufferView=0, componentType=5126, count=len(positions), type="VEC3",
                           min=positions.min(0).tolist(), max=positions.max(0).tolist()),
        pygltflib.Accessor(bufferView=1, componentType=5123, count=len(indices), type="SCALAR"),
        pygltflib.Accessor(bufferView=2, componentType=5121, count=len(joints), type="VEC4"),
        pygltflib.Accessor(bufferView=3, componentType=5126, count=len(weights), type="VEC4"),
        pygltflib.Accessor(bufferView=4, componentType=5126, count=count, type="MAT4"),
    ]
    mesh_node = count
    nodes.append(pygltflib.Node(name="body", mesh=0, skin=0))
    gltf = pygltflib.GLTF2(
        asset=pygltflib.Asset(version="2.0", generator="tests/retarget/character_gen.py"),
        scene=0, scenes=[pygltflib.Scene(nodes=[0, mesh_node])], nodes=nodes,
        meshes=[pygltflib.Mesh(name="body", primitives=[pygltflib.Primitive(
            attributes=pygltflib.Attributes(POSITION=0, JOINTS_0=2, WEIGHTS_0=3),
            indices=1, material=0)])],
        materials=[pygltflib.Material(
            name="test", pbrMetallicRoughness=pygltflib.PbrMetallicRoughness(
                baseColorFactor=[0.9, 0.4, 0.1, 1.0], metallicFactor=0.0))],
        skins=[pygltflib.Skin(name="test", joints=list(range(count)), skeleton=0,
                              inverseBindMatrices=4)],
        accessors=accessors, bufferViews=views,
        buffers=[pygltflib.Buffer(byteLength=offset)])
    gltf.set_binary_blob(b"".join(blobs))
    gltf.save_binary(str(path))
