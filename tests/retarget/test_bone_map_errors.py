"""Broken bone maps through the CLI: the diagnostic at the right line and column, exit 1,
nothing written (issue 12). A sidecar map beside a model, and a library's <BoneMap>."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from click.testing import CliRunner

from mpmlc.cli import main

REPO = Path(__file__).resolve().parents[2]
FIGURE = REPO / "samples" / "presentations" / "RiggedFigure"
DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="S">
      <Entity type="human" name="robo" resourcePath="RiggedFigure"/>
    </Scene>
  </Head>
  <Body startImmediately="t"><Task name="t" priority="0">
    <Action>robo.gesture("hello")</Action>
  </Task></Body>
</MPML3D>
"""
GOOD = (FIGURE / "RiggedFigure.bones.xml").read_text(encoding="utf-8")
HIPS = '<Bone humanoid="hips" joint="torso_joint_1"/>'
HIPS_LINE = next(i for i, line in enumerate(GOOD.splitlines(), 1) if HIPS in line)
HIPS_COLUMN = GOOD.splitlines()[HIPS_LINE - 1].index(HIPS) + 1

# (the hips line replaced by, line, column of the finding, words of the message)
CASES = {
    "unknown humanoid name": ('<Bone humanoid="hipz" joint="torso_joint_1"/>', HIPS_LINE,
                              HIPS_COLUMN + len('<Bone humanoid="'),
                              "'hipz' is not a humanoid bone name; did you mean 'hips'?"),
    "unknown joint": ('<Bone humanoid="hips" joint="torso_jiont_1"/>', HIPS_LINE,
                      HIPS_COLUMN + len('<Bone humanoid="hips" joint="'),
                      "has no joint 'torso_jiont_1'; did you mean 'torso_joint_1'?"),
    "bone named twice": (HIPS + '<Bone humanoid="hips" joint="torso_joint_2"/>', HIPS_LINE,
                         HIPS_COLUMN + len(HIPS) + len('<Bone humanoid="'),
                         "the humanoid bone 'hips' is mapped twice"),
    "joint named twice": (HIPS + '<Bone humanoid="jaw" joint="torso_joint_1"/>', HIPS_LINE,
                          HIPS_COLUMN + len(HIPS) + len('<Bone humanoid="jaw" joint="'),
                          "joint 'torso_joint_1' is named twice"),
    "required bone unmapped": ("", GOOD.splitlines().index('<BoneMap version="1.0">') + 1, 2,
                               "the required humanoid bone(s) hips are not mapped"),
}


def _setup(folder: Path, bones: str | None) -> Path:
    shutil.copytree(FIGURE, folder / "RiggedFigure")
    sidecar = folder / "RiggedFigure" / "RiggedFigure.bones.xml"
    if bones is None:
        sidecar.unlink()
    else:
        sidecar.write_text(bones, encoding="utf-8")
    doc = folder / "doc.mpml"
    doc.write_text(DOCUMENT, encoding="utf-8")
    return doc


@pytest.mark.parametrize("case", list(CASES))
def test_a_broken_sidecar_map_is_lp004_at_its_column(tmp_path: Path, case: str) -> None:
    replacement, line, column, words = CASES[case]
    doc = _setup(tmp_path, GOOD.replace(HIPS, replacement))
    out = tmp_path / "out.glb"
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(out), "--no-color"])
    assert result.exit_code == 1, result.output
    sidecar = tmp_path / "RiggedFigure" / "RiggedFigure.bones.xml"
    assert f"{sidecar}:{line}:{column}: error[LP004]: " in result.stderr, result.stderr
    assert words in result.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["RiggedFigure", "doc.mpml"]


def test_a_model_without_a_map_names_the_missing_bones_and_the_file_to_write(
        tmp_path: Path) -> None:
    doc = _setup(tmp_path, None)
    out = tmp_path / "out.glb"
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(out), "--no-color"])
    assert result.exit_code == 1
    assert f"{doc}:5:8: error[S254]: the model RiggedFigure.gltf: the required humanoid " \
           "bone(s) hips, spine, head, leftUpperArm" in result.stderr, result.stderr
    assert "write a bone map RiggedFigure.bones.xml beside the model" in result.stderr
    assert not out.exists()


def test_a_sidecar_that_breaks_the_schema_is_lp004_at_its_line(tmp_path: Path) -> None:
    doc = _setup(tmp_path, GOOD.replace('<BoneMap version="1.0">', "<BoneMap>"))
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(tmp_path / "o.glb")])
    assert result.exit_code == 1
    line = GOOD.splitlines().index('<BoneMap version="1.0">') + 1
    assert f"RiggedFigure.bones.xml:{line}:1: error[LP004]: bone map: " in result.stderr
    assert "version" in result.stderr and not (tmp_path / "o.glb").exists()


def test_a_library_bone_map_is_checked_by_lint_and_bake(tmp_path: Path) -> None:
    data = REPO / "tests" / "data" / "libraries"
    result = CliRunner().invoke(main, ["lint-phases", str(data / "lp004_bone_map.xml"),
                                       "--no-color"])
    assert result.exit_code == 1
    assert f"{data / 'lp004_bone_map.xml'}:6:21: error[LP004]: bone map: 'leftUperArm' is " \
           "not a humanoid bone name; did you mean 'leftUpperArm'?" in result.stderr
    verbose = CliRunner().invoke(main, ["lint-phases", "-v", str(data / "lp006_bone_map_used.xml"),
                                        "--no-color"])
    assert verbose.exit_code == 0
    assert "note[LP006]: the skeleton footage/skel.bvh: humanoid bones by explicit + mixamo: " \
           "hips <- Hips; spine <- Spine; upperChest <- Chest;" in verbose.stderr


def test_validate_finds_the_same_without_numpy(tmp_path: Path) -> None:
    import subprocess
    import sys

    doc = _setup(tmp_path, None)
    probe = ("import sys; from mpmlc.cli import main; sys.argv = ['mpmlc', 'validate', "
             f"{str(doc)!r}, '--no-color']\n"
             "try:\n    main()\nexcept SystemExit as e:\n"
             "    print('numpy' in sys.modules, 'pygltflib' in sys.modules, e.code)")
    result = subprocess.run([sys.executable, "-c", probe], check=False, capture_output=True,
                            text=True)
    assert result.stdout.split() == ["False", "False", "1"], result.stdout + result.stderr
    assert f"{doc}:5:8: error[S254]: the model RiggedFigure.gltf" in result.stderr
    doc = _setup(tmp_path / "typo", GOOD.replace(HIPS, HIPS.replace("hips", "hipz")))
    result = subprocess.run([sys.executable, "-m", "mpmlc", "validate", str(doc), "--no-color"],
                            check=False, capture_output=True, text=True)
    assert result.returncode == 1 and "error[LP004]" in result.stderr and "'hipz'" in result.stderr


def test_a_sidecar_symlinked_out_of_the_models_folder_is_refused(tmp_path: Path) -> None:
    doc = _setup(tmp_path / "doc", GOOD)
    outside = tmp_path / "elsewhere.xml"
    outside.write_text(GOOD, encoding="utf-8")
    sidecar = tmp_path / "doc" / "RiggedFigure" / "RiggedFigure.bones.xml"
    sidecar.unlink()
    sidecar.symlink_to(outside)
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(tmp_path / "o.glb")])
    assert result.exit_code == 1
    assert "error[LP004]: bone map: the file leaves the model's folder" in result.stderr
    assert not (tmp_path / "o.glb").exists()


def test_a_map_that_puts_the_arms_on_the_spine_is_s254_not_nan(tmp_path: Path) -> None:
    swaps = (('"leftUpperArm" joint="arm_joint_L_1"', '"leftUpperArm" joint="torso_joint_2"'),
             ('"spine" joint="torso_joint_2"', '"spine" joint="arm_joint_L_1"'),
             ('"rightUpperArm" joint="arm_joint_R_1"', '"rightUpperArm" joint="torso_joint_3"'),
             ('"chest" joint="torso_joint_3"', '"chest" joint="arm_joint_R_1"'))
    bones = GOOD
    for a, b in swaps:
        bones = bones.replace(a, b)
    doc = _setup(tmp_path, bones)
    result = CliRunner().invoke(main, ["bake", str(doc), "-o", str(tmp_path / "o.glb")])
    assert result.exit_code == 1, result.output
    assert "error[S254]: the library cannot be retargeted onto the model" in result.stderr
    assert not (tmp_path / "o.glb").exists()
