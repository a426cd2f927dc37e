"""The README's Blender route works on the Blender installed here (Debian's 3.4 with numpy
1.24 in CI): its start-up expression, run in the background, then the glTF import of a
bake, as the README's one-go command does."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import pytest
from e2e_support import REPO, blender_client, client_env, get_bake

pytestmark = pytest.mark.slow  # a real client (Blender)


def _readme_expression() -> str:
    readme = (REPO / "README.md").read_text(encoding="utf-8")
    block = readme.split("- **Blender**", 1)[1].split("- **Any glTF viewer**", 1)[0]
    found = re.search(r'```text\n\s*blender --python-expr "([^"]+)"\n\s*```', block)
    assert found, "the README's Blender route has no start-up command"
    return found.group(1)


def _import(blender: str, prefix: str, glb: Path) -> subprocess.CompletedProcess[str]:
    expression = prefix + (
        f"import bpy; r = bpy.ops.import_scene.gltf(filepath={str(glb)!r}); "
        "print('MPMLC_README', sorted(r), len(bpy.data.armatures))")
    return subprocess.run([blender, "--background", "--factory-startup", "--python-expr",
                           expression], check=False, capture_output=True, text=True,
                          timeout=300, env=client_env(blender))


def test_the_readme_blender_command_imports_a_bake(bake_dir: Path) -> None:
    blender = blender_client()
    bake = get_bake("showroom", bake_dir)
    done = _import(blender, _readme_expression() + "; ", bake.path)
    line = next((x for x in done.stdout.splitlines() if x.startswith("MPMLC_README")), None)
    assert line == f"MPMLC_README ['FINISHED'] {len(bake.timeline.tracks)}", (
        done.stdout[-3000:] + done.stderr[-3000:])
    # and without it, the failure the README describes (where this Blender has it)
    plain = _import(blender, "", bake.path)
    if "['FINISHED']" not in plain.stdout:
        assert "module 'numpy' has no attribute 'bool'" in plain.stdout + plain.stderr
