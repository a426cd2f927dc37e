"""Ken plays the girl's library retargeted: a two-agent bake (yuki on the girl, ken on
ken) where both make the same gestures; from the baked file, by forward kinematics of our
own per skin, ken's bones point where the girl's do (his skeleton has other lengths,
another joint tree and a T-pose rest; hers an A pose)."""

from __future__ import annotations

import numpy as np
import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from tests.bake.bake_readback import BakedEntity, load, read_bake
from tests.retarget.fk import angle_deg, qmul, rotate

GESTURES = ('gesture("hello")', 'gesture("beat", volume=8, tempo=0.3)',
            'gesture("show_size", size=0.9)', 'gesture("point")', 'gesture("fold_arms")',
            'gesture("shrug")')
DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head><Scene name="S">
    <Entity type="human" name="yuki" resourcePath="girl">
      <Property name="position">-0.6 0 0</Property>
    </Entity>
    <Entity type="human" name="ken" resourcePath="ken">
      <Property name="position">0.6 0 0</Property>
    </Entity>
  </Scene></Head>
  <Body startImmediately="a b">
    <Task name="a" priority="0">
{yuki}
    </Task>
    <Task name="b" priority="0">
{ken}
    </Task>
  </Body>
</MPML3D>
"""
BONES = (("leftUpperArm", "leftLowerArm"), ("leftLowerArm", "leftHand"),
         ("leftHand", "leftMiddleProximal"), ("rightUpperArm", "rightLowerArm"),
         ("rightLowerArm", "rightHand"), ("rightHand", "rightMiddleProximal"),
         ("rightIndexProximal", "rightIndexDistal"), ("spine", "chest"), ("neck", "head"))


def positions(doc: dict, entity: BakedEntity) -> dict[str, np.ndarray]:  # type: ignore[type-arg]
    """World positions (F, 3) of every joint, relative to the entity's own node."""
    index = dict(zip(entity.node_indices, range(len(entity.joints)), strict=True))
    parent_of = {c: p for p, n in enumerate(doc["nodes"]) for c in n.get("children", [])}
    rot = np.empty_like(entity.rotations)
    pos = np.empty((*entity.rotations.shape[:2], 3))
    for k, node in enumerate(entity.node_indices):  # parents first in a glTF skin here
        parent = parent_of.get(node)
        if parent in index:
            p = index[parent]
            assert p < k
            t = np.array(doc["nodes"][node].get("translation", [0, 0, 0]), dtype=float)
            rot[:, k] = qmul(rot[:, p], entity.rotations[:, k])
            pos[:, k] = pos[:, p] + rotate(rot[:, p], t)
        else:
            rot[:, k] = entity.rotations[:, k]
            pos[:, k] = entity.root_translation
    return {name: pos[:, k] for k, name in enumerate(entity.joints)}


@pytest.fixture(scope="module")
def bake(tmp_path_factory: pytest.TempPathFactory) -> tuple[dict[str, np.ndarray], ...]:
    folder = tmp_path_factory.mktemp("ken")
    actions = {who: "\n".join(f"      <Action>{who}.{g}</Action>\n"
                              f"      <Action>{who}.wait(2.5)</Action>" for g in GESTURES)
               for who in ("yuki", "ken")}
    doc = folder / "two.mpml"
    doc.write_text(DOCUMENT.format(**actions), encoding="utf-8")
    out = folder / "two.glb"
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(out), "-v"])
    assert result.exit_code == 0, result.output
    assert "S255" not in result.output  # ken has every bone the library animates
    gltf, _ = load(out)
    entities = read_bake(out)
    return positions(gltf, entities["yuki"]), positions(gltf, entities["ken"])


def direction(pos: dict[str, np.ndarray], a: str, b: str) -> np.ndarray:
    d = pos[b] - pos[a]
    return d / np.linalg.norm(d, axis=-1, keepdims=True)


def test_ken_is_taller_with_longer_arms(bake: tuple[dict[str, np.ndarray], ...]) -> None:
    yuki, ken = bake
    assert ken["head"][0, 1] / yuki["head"][0, 1] > 1.08
    arm = {k: np.linalg.norm(p["leftHand"][0] - p["leftUpperArm"][0]) for k, p in
           (("yuki", yuki), ("ken", ken))}
    assert arm["ken"] / arm["yuki"] > 1.1


def test_ken_s_bones_point_where_the_girl_s_do(bake: tuple[dict[str, np.ndarray], ...]) -> None:
    yuki, ken = bake
    assert yuki["head"].shape[0] > 300
    for a, b in BONES:
        got = angle_deg(direction(yuki, a, b), direction(ken, a, b))
        assert got.max() < 2.0, (a, b, float(got.max()))
    moved = angle_deg(direction(yuki, "rightUpperArm", "rightLowerArm"),
                      direction(yuki, "rightUpperArm", "rightLowerArm")[:1])
    assert moved.max() > 60  # the gestures move the arms: the check is not vacuous
    # ken rests with his arms down like her, not in his file's T-pose
    rest = direction(ken, "leftUpperArm", "leftLowerArm")[0]
    assert rest[1] < -0.9
