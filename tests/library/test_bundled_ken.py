"""The bundled character ken (mpmlc/resources/ken): his generator rebuilds the committed
files byte for byte, and ken.glb is ken.vrm without the VRM extension."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

from tests.library.test_bundled_vrm import read_glb

REPO = Path(__file__).resolve().parents[2]
RES = REPO / "mpmlc" / "resources" / "ken"
AUTHOR = REPO / "samples" / "characters" / "ken" / "author.py"


@pytest.fixture(scope="module")
def author():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("ken_author", AUTHOR)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["ken_author"] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


def test_generator_is_deterministic_and_matches_committed_files(author, tmp_path: Path) -> None:  # type: ignore[no-untyped-def]
    a, b = tmp_path / "a", tmp_path / "b"
    author.build(a)
    author.build(b)
    for name in ("ken.glb", "ken.vrm", "README.md"):
        assert (a / name).read_bytes() == (b / name).read_bytes(), name
        assert (a / name).read_bytes() == (RES / name).read_bytes(), \
            f"{name} drifted from author.py: rerun samples/characters/ken/author.py"


def test_glb_is_the_vrm_without_its_extension() -> None:
    glb, glb_blob = read_glb(RES / "ken.glb")
    vrm, vrm_blob = read_glb(RES / "ken.vrm")
    assert "extensions" not in glb and "extensionsUsed" not in glb
    del vrm["extensions"], vrm["extensionsUsed"]
    assert glb == vrm and glb_blob == vrm_blob
    # a joint above the hips: not the girl's joint tree, so he is retargeted, not replayed
    names = [glb["nodes"][j]["name"] for j in glb["skins"][0]["joints"]]
    assert names[:2] == ["Root", "hips"] and len(names) == 53


def test_describe_ken_lists_the_gestures_he_plays() -> None:
    from click.testing import CliRunner

    from mpmlc.cli import main

    result = CliRunner().invoke(main, ["describe", "ken"])
    assert result.exit_code == 0, result.output
    assert result.output.startswith("## `ken`\n\n`ken` has no library of its own: it plays "
                                    "`girl`'s, retargeted onto its skeleton.\n")
    for gesture in ("hello", "beat", "show_size", "point", "fold_arms", "shrug"):
        assert f"`{gesture}`" in result.output
