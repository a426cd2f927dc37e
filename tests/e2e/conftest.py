"""End-to-end fixtures; the helpers are in e2e_support.py (a name no other folder uses)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bake"))

# scripts run by the clients, not test modules (bpy exists only inside Blender)
collect_ignore = ["blender_import.py", "render_docs.py", "render_characters.py"]


@pytest.fixture(scope="session")
def bake_dir(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("bakes")
