"""docs/architecture.md lists every module of the package, and its walkthrough script
still runs against the current stages (refresh: .venv/bin/python docs/gen_walkthrough.py)."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def test_every_module_is_in_architecture_md() -> None:
    text = (ROOT / "docs" / "architecture.md").read_text(encoding="utf-8")
    sections = {part.split("`", 1)[0]: part for part in text.split("### `mpmlc/")[1:]}
    for path in sorted((ROOT / "mpmlc").rglob("*.py")):
        folder = path.parent.relative_to(ROOT / "mpmlc").as_posix()
        key = f"{folder}/" if folder != "." else ""
        section = sections.get(key)  # "" is the top level
        assert section is not None, f"no section for mpmlc/{key} in architecture.md"
        assert f"| `{path.name}` |" in section, (
            f"mpmlc/{key}{path.name} is not in architecture.md (run docs/gen_walkthrough.py)")


@pytest.mark.slow  # bakes the tutorial's first step
def test_the_walkthrough_script_runs() -> None:
    spec = importlib.util.spec_from_file_location("gen_walkthrough",
                                                  ROOT / "docs" / "gen_walkthrough.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules["gen_walkthrough"] = module
    spec.loader.exec_module(module)
    text = module.render()
    assert "### 5. bake: poses to glTF" in text
