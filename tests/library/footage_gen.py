"""Deterministic footage for the test libraries in tests/data/libraries/footage/.

Run `python -m tests.library.footage_gen` to rebuild the committed files; a test checks
that the committed files equal what this writes. Joint angles are in degrees, BVH in
centimetres, key poses eased with smootherstep (zero velocity and acceleration at each
key pose, so holds are still and entries start from rest).
"""

from __future__ import annotations

import json
import struct
from collections.abc import Callable
from pathlib import Path

import numpy as np

from mpmlc.motion import quat

FOLDER = Path(__file__).resolve().parents[1] / "data" / "libraries" / "footage"
FPS = 60

# name, parent, offset (cm), end site (cm) or None
JOINTS: tuple[tuple[str, int, tuple[float, float, float], tuple[float, float, float] | None],
              ...] = (
    ("Hips", -1, (0, 0, 0), None),
    ("Spine", 0, (0, 10, 0), None),
    ("Chest", 1, (0, 15, 0), None),
    ("Neck", 2, (0, 20, 0), None),
    ("Head", 3, (0, 10, 0), (0, 15, 0)),
    ("LeftArm", 2, (15, 18, 0), None),
    ("LeftForeArm", 5, (28, 0, 0), None),
    ("LeftHand", 6, (25, 0, 0), (10, 0, 0)),
    ("RightArm", 2, (-15, 18, 0), None),
    ("RightForeArm", 8, (-28, 0, 0), None),
    ("RightHand", 9, (-25, 0, 0), (-10, 0, 0)),
)
ORDER = "ZXY"

Pose = Callable[[np.ndarray], dict[str, np.ndarray]]  # times (F,) -> joint: (F, 3) Z X Y deg


def smoother(u: np.ndarray) -> np.ndarray:
    u = np.clip(u, 0.0, 1.0)
    return u * u * u * (u * (6 * u - 15) + 10)


def ramp(t: np.ndarray, a: float, b: float) -> np.ndarray:
    return smoother((t - a) / (b - a))


def wave(amp: float, head: bool = True, twist: float = 0.0, fast: bool = False,
         swerve: bool = False) -> Pose:
    """Raise the right arm (0-0.5), bend the forearm (0.5-0.8), hold (0.8-1.2), return;
    the head nods with the raise and the bend. `twist` turns the wrist about the forearm's axis by
    that many times 40 degrees with the raise; `fast` bends it in 0.05 s; `swerve` swings it out of
    its hinge plane on the way back."""
    def pose(t: np.ndarray) -> dict[str, np.ndarray]:
        up = ramp(t, 0.0, 0.5) * (1 - ramp(t, 1.2, 2.0))
        bend = ramp(t, 0.5, 0.8) * (1 - ramp(t, 1.2, 2.0))
        zeros = np.zeros_like(t)
        out = {"RightArm": np.stack([-70 * amp * up, zeros, 20 * up], -1),
               "RightForeArm": np.stack([zeros, zeros, 40 * amp * bend], -1)}
        if twist:  # the wrist turns about the forearm's axis with the raise (LP061)
            out["RightHand"] = np.stack([zeros, 40 * twist * up, zeros], -1)
        if fast:  # the forearm bends in 0.05 s (LP060)
            out["RightForeArm"][:, 2] = 40 * amp * ramp(t, 0.5, 0.55) * (1 - ramp(t, 1.2, 2.0))
        if swerve:  # the forearm swings sideways on its way back (LP062)
            out["RightForeArm"][:, 0] = 25 * ramp(t, 1.2, 1.6) * (1 - ramp(t, 1.6, 2.0))
        if head:  # the head nods with the raise and the bend (a body, not a mannequin)
            out["Head"] = np.stack([zeros, 8 * up + 6 * bend, zeros], -1)
        return out
    return pose


def reach(t: np.ndarray) -> dict[str, np.ndarray]:
    """The right hand reaches into the chest (0-0.8), stays (0.8-1.2), returns (LP064)."""
    into = ramp(t, 0.0, 0.8) * (1 - ramp(t, 1.2, 2.0))
    zeros = np.zeros_like(t)
    return {"RightArm": np.stack([zeros, zeros, -110 * into], -1),
            "RightForeArm": np.stack([zeros, zeros, -150 * into], -1),
            "Head": np.stack([zeros, 14 * into, zeros], -1)}


def box(centre: tuple[float, float, float], half: tuple[float, float, float]
        ) -> tuple[np.ndarray, np.ndarray]:
    """A closed box: 8 corners (8, 3) and 12 triangles (12, 3), wound outward."""
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)],
                       np.float32) * np.array(half, np.float32) + np.array(centre, np.float32)
    quads = ((0, 1, 3, 2), (4, 6, 7, 5), (0, 4, 5, 1), (2, 3, 7, 6), (0, 2, 6, 4), (1, 5, 7, 3))
    tris = [(a, b, c) for a, b, c, d in quads] + [(a, c, d) for a, b, c, d in quads]
    return corners, np.array(tris, np.uint16)


def nod(t: np.ndarray) -> dict[str, np.ndarray]:
    down = ramp(t, 0.0, 0.4) - 1.3 * ramp(t, 0.4, 0.8) + 0.3 * ramp(t, 0.8, 1.5)
    zeros = np.zeros_like(t)
    return {"Head": np.stack([zeros, 15 * down, zeros], -1)}


def breathe(t: np.ndarray) -> dict[str, np.ndarray]:
    s = np.sin(2 * np.pi * t / 2.0)
    zeros = np.zeros_like(t)
    return {"Chest": np.stack([zeros, 3 * s, zeros], -1),
            "Spine": np.stack([zeros, 1.5 * s, zeros], -1)}


def frames(duration: float) -> np.ndarray:
    return np.arange(round(duration * FPS) + 1) / FPS


def bvh_text(pose: Pose, duration: float, joints=JOINTS, without: frozenset[str] = frozenset(),
             nan_at: int | None = None) -> str:
    """A BVH of `joints` (joints in `without` have no channels)."""
    t = frames(duration)
    angles = pose(t)
    lines = ["HIERARCHY"]
    children: dict[int, list[int]] = {}
    for j, (_, parent, _, _) in enumerate(joints):
        children.setdefault(parent, []).append(j)
    columns: list[np.ndarray] = []

    def emit(j: int, depth: int) -> None:
        name, parent, offset, end = joints[j]
        pad = "  " * depth
        lines.append(f"{pad}{'ROOT' if parent < 0 else 'JOINT'} {name}")
        lines.append(pad + "{")
        lines.append(f"{pad}  OFFSET {offset[0]:.6f} {offset[1]:.6f} {offset[2]:.6f}")
        if parent < 0:
            lines.append(f"{pad}  CHANNELS 6 Xposition Yposition Zposition "
                         + " ".join(f"{a}rotation" for a in ORDER))
            columns.append(np.tile([0.0, 95.0, 0.0], (len(t), 1)))
        elif name not in without:
            lines.append(f"{pad}  CHANNELS 3 " + " ".join(f"{a}rotation" for a in ORDER))
        if parent < 0 or name not in without:
            columns.append(angles.get(name, np.zeros((len(t), 3))))
        for c in children.get(j, []):
            emit(c, depth + 1)
        if end is not None:
            lines.extend([f"{pad}  End Site", f"{pad}  {{",
                          f"{pad}    OFFSET {end[0]:.6f} {end[1]:.6f} {end[2]:.6f}",
                          f"{pad}  }}"])
        lines.append(pad + "}")

    emit(0, 0)
    values = np.concatenate(columns, axis=1)
    lines += ["MOTION", f"Frames: {len(t)}", f"Frame Time: {1.0 / FPS:.6f}"]
    for f, row in enumerate(values):
        text = " ".join(f"{v:.6f}" for v in row)
        if f == nan_at:
            text = text.replace(text.split()[4], "nan", 1)
        lines.append(text)
    return "\n".join(lines) + "\n"


# --- glTF -----------------------------------------------------------------------------

class _Bin:
    def __init__(self) -> None:
        self.data = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []

    def add(self, array: np.ndarray, kind: str, component: int = 5126,
            minmax: bool = False) -> int:
        raw = np.ascontiguousarray(array).tobytes()
        while len(self.data) % 4:
            self.data.append(0)
        self.views.append({"buffer": 0, "byteOffset": len(self.data), "byteLength": len(raw)})
        self.data += raw
        acc = {"bufferView": len(self.views) - 1, "componentType": component,
               "count": int(array.shape[0]), "type": kind}
        if minmax:
            flat = array.reshape(array.shape[0], -1)
            acc["min"] = flat.min(0).tolist()
            acc["max"] = flat.max(0).tolist()
        self.accessors.append(acc)
        return len(self.accessors) - 1


def _rot(pose: Pose, t: np.ndarray, name: str) -> np.ndarray:
    a = pose(t).get(name, np.zeros((len(t), 3)))
    return quat.make_continuous(quat.from_euler(a, ORDER)).astype(np.float32)


def glb_bytes(pose: Pose | None, duration: float, skin: bool = True,
              flip: str | None = None, modes: dict[str, str] | None = None,
              name: str = "wave", body: bool = False) -> bytes:
    """A GLB with the JOINTS as nodes (metres), optionally a skin with a small mesh, and
    one animation of `pose`. `modes` picks a sampler per joint (LINEAR, STEP,
    CUBICSPLINE); `flip` negates the second half of that joint's keys (a sign flip)."""
    b = _Bin()
    nodes = []
    for j, (jname, _parent, offset, _) in enumerate(JOINTS):
        node: dict = {"name": jname, "translation": [v / 100 for v in offset]}
        kids = [c for c, row in enumerate(JOINTS) if row[1] == j]
        if kids:
            node["children"] = kids
        nodes.append(node)
    doc: dict = {"asset": {"version": "2.0", "generator": "mpmlc tests footage_gen"},
                 "scene": 0, "scenes": [{"nodes": [0]}], "nodes": nodes}
    if skin:
        positions = np.array([[0, 0.95, 0], [0.1, 1.2, 0], [-0.1, 1.2, 0]], np.float32)
        joints = np.array([[0, 0, 0, 0], [2, 0, 0, 0], [8, 2, 0, 0]], np.uint16)
        weights = np.array([[1, 0, 0, 0], [1, 0, 0, 0], [0.5, 0.5, 0, 0]], np.float32)
        ibm = np.tile(np.eye(4, dtype=np.float32).reshape(16), (len(JOINTS), 1))
        world = np.zeros((len(JOINTS), 3))
        for j, (_, parent, offset, _) in enumerate(JOINTS):
            world[j] = (world[parent] if parent >= 0 else 0) + np.array(offset) / 100
            ibm[j, 12:15] = -world[j]
        indices = np.array([0, 1, 2], np.uint16)
        if body:  # a chest box and a box of a right hand: closed convex pieces (LP064)
            chest, chest_tri = box((0.0, 0.33, 0.0), (0.12, 0.12, 0.08))
            palm, palm_tri = box((-0.73, 0.43, 0.0), (0.05, 0.02, 0.04))
            positions = np.concatenate([chest, palm])
            joints = np.zeros((16, 4), np.uint16)
            joints[:8, 0], joints[8:, 0] = 2, 10  # Chest, RightHand
            weights = np.tile(np.array([1, 0, 0, 0], np.float32), (16, 1))
            indices = np.concatenate([chest_tri, palm_tri + 8]).reshape(-1)
        prim = {"attributes": {"POSITION": b.add(positions, "VEC3", minmax=True),
                               "JOINTS_0": b.add(joints, "VEC4", 5123),
                               "WEIGHTS_0": b.add(weights, "VEC4")},
                "indices": b.add(indices, "SCALAR", 5123)}
        doc["meshes"] = [{"primitives": [prim]}]
        doc["skins"] = [{"joints": list(range(len(JOINTS))), "skeleton": 0,
                         "inverseBindMatrices": b.add(ibm, "MAT4")}]
        nodes.append({"name": "Body", "mesh": 0, "skin": 0})
        doc["scenes"][0]["nodes"].append(len(nodes) - 1)
    if pose is not None:
        t = frames(duration).astype(np.float32)
        t_acc = b.add(t, "SCALAR", minmax=True)
        channels, samplers = [], []
        modes = modes or {}
        for j, (jname, _, _, _) in enumerate(JOINTS):
            if jname not in pose(t.astype(np.float64)) and jname not in modes:
                continue
            q = _rot(pose, t.astype(np.float64), jname)
            if jname == flip:
                q[len(q) // 2:] *= -1
            mode = modes.get(jname, "LINEAR")
            if mode == "CUBICSPLINE":
                tangent = np.zeros_like(q)
                out = np.stack([tangent, q, tangent], 1).reshape(-1, 4)
            else:
                out = q
            samplers.append({"input": t_acc, "output": b.add(out, "VEC4"),
                             "interpolation": mode})
            channels.append({"sampler": len(samplers) - 1,
                             "target": {"node": j, "path": "rotation"}})
        doc["animations"] = [{"name": name, "channels": channels, "samplers": samplers}]
    while len(b.data) % 4:
        b.data.append(0)
    doc["buffers"] = [{"byteLength": len(b.data)}]
    doc["bufferViews"] = b.views
    doc["accessors"] = b.accessors
    text = json.dumps(doc, separators=(",", ":")).encode()
    text += b" " * (-len(text) % 4)
    body = (struct.pack("<II", len(text), 0x4E4F534A) + text
            + struct.pack("<II", len(b.data), 0x004E4942) + bytes(b.data))
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def files() -> dict[str, bytes]:
    """Every committed footage file, by name."""
    tail = (*JOINTS, ("Tail", 0, (0, -5, -10), (0, -5, -10)))
    return {
        "skel.bvh": bvh_text(lambda t: {}, 0.0).encode(),
        "wave_small.bvh": bvh_text(wave(0.6), 2.0).encode(),
        "wave_big.bvh": bvh_text(wave(1.0), 2.0).encode(),
        "wave_partial.bvh": bvh_text(wave(1.0), 2.0, without=frozenset({"LeftHand"})).encode(),
        "wave_tail.bvh": bvh_text(wave(1.0), 2.0, joints=tail).encode(),
        "wave_nan.bvh": bvh_text(wave(1.0), 2.0, nan_at=30).encode(),
        "nod.bvh": bvh_text(nod, 1.5).encode(),
        "wave_fast.bvh": bvh_text(wave(1.0, fast=True), 2.0).encode(),
        "wave_twist.bvh": bvh_text(wave(1.0, twist=3.0), 2.0).encode(),
        "wave_swerve.bvh": bvh_text(wave(1.0, swerve=True), 2.0).encode(),
        "wave_stiff.bvh": bvh_text(wave(1.0, head=False), 2.0).encode(),
        "skel_body.glb": glb_bytes(None, 0.0, body=True),
        "reach.glb": glb_bytes(reach, 2.0, skin=False, name="reach"),
        "breathe.bvh": bvh_text(breathe, 2.0).encode(),
        "skel.glb": glb_bytes(None, 0.0),
        "wave.glb": glb_bytes(wave(0.8), 2.0, skin=False,
                              modes={"RightForeArm": "CUBICSPLINE", "Head": "STEP"}),
        "wave_flip.glb": glb_bytes(wave(0.8), 2.0, skin=False, flip="RightArm"),
    }


def main() -> None:
    FOLDER.mkdir(parents=True, exist_ok=True)
    for name, data in files().items():
        (FOLDER / name).write_bytes(data)


if __name__ == "__main__":
    main()
