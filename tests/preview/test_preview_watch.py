"""A save re-bakes: of the document, of its library, of a footage. A broken save keeps
the last good bake and says why (code, line, column, hint); fixing it brings a new bake.
The traces are checked against `mpmlc simulate --format json` run on the same file."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest
from preview_support import copy_presentation, save, serving, wait_for
from test_preview_server import get

pytestmark = pytest.mark.slow  # whole bakes, one per save


def simulate(path: Path, *options: str) -> dict[str, Any]:
    result = subprocess.run([sys.executable, "-m", "mpmlc", "simulate", str(path),
                             "--format", "json", *options],
                            capture_output=True, text=True, timeout=60, check=True)
    trace: dict[str, Any] = json.loads(result.stdout)
    return trace


def served_trace(port: int, serial: int) -> dict[str, Any]:
    status, _, body = get(port, f"/bake/{serial}/trace.json")
    assert status == 200
    trace: dict[str, Any] = json.loads(body)
    return trace


def same_timeline(served: dict[str, Any], expected: dict[str, Any]) -> None:
    assert served["duration"] == expected["duration"]
    assert served["events"] == expected["events"]


def test_edits_rebake_and_errors_keep_the_last_good_bake(tmp_path: Path) -> None:
    document = copy_presentation("interruption.mpml", tmp_path)
    original = document.read_text(encoding="utf-8")
    with serving(document) as server:
        session = server.session
        wait_for(lambda: session.serial == 1, what="the first bake")
        same_timeline(served_trace(server.port, 1), simulate(document))

        # a gesture replaced
        edited = original.replace('yuki.gesture("show_size", 1.0)', 'yuki.gesture("point")')
        save(document, edited)
        wait_for(lambda: session.serial == 2, what="the bake of the edit")
        trace = served_trace(server.port, 2)
        same_timeline(trace, simulate(document))
        actions = {e["action"] for e in trace["events"]}
        assert 'yuki.gesture("point")' in actions
        assert 'yuki.gesture("show_size", 1.0)' not in actions

        # a broken save: a misspelt gesture
        outcomes = session.outcomes
        line = next(n for n, text in enumerate(edited.splitlines(), 1)
                    if 'yuki.gesture("point")' in text)
        column = edited.splitlines()[line - 1].index('"point"') + 1
        save(document, edited.replace('yuki.gesture("point")', 'yuki.gesture("piont")'))
        wait_for(lambda: session.outcomes > outcomes, what="the failed bake")
        state = json.loads(get(server.port, "/api/state")[2])
        assert state["ok"] is False and state["serial"] == 2
        errors = [d for d in state["diagnostics"] if d["severity"] == "error"]
        assert errors, state
        first = errors[0]
        assert first["span"]["line"] == line and first["span"]["column"] == column, first
        assert "piont" in first["message"] and "point" in (first["hint"] or "")
        assert f"interruption.mpml:{line}:{column}: error[{first['code']}]" in \
            state["diagnosticsText"]
        assert get(server.port, "/bake/2/scene.glb")[0] == 200  # the last good bake stays

        # fixed again
        save(document, edited)
        wait_for(lambda: session.serial == 3, what="the bake after the fix")
        state = json.loads(get(server.port, "/api/state")[2])
        assert state["ok"] is True and state["diagnostics"] == []
        same_timeline(served_trace(server.port, 3), simulate(document))


def test_library_and_footage_changes_rebake(tmp_path: Path) -> None:
    document = copy_presentation("interruption.mpml", tmp_path)
    library = tmp_path / "girl" / "library.xml"
    footage = tmp_path / "girl" / "footage.glb"
    with serving(document) as server:
        session = server.session
        wait_for(lambda: session.serial == 1, what="the first bake")
        stat = footage.stat()
        os.utime(footage, ns=(stat.st_atime_ns, stat.st_mtime_ns + 10**9))
        wait_for(lambda: session.serial == 2, what="the bake after touching the footage")

        # a slower transition rate in the library lengthens every transition
        text = library.read_text(encoding="utf-8")
        assert 'transitionRate="' in text
        before = served_trace(server.port, 2)
        save(library, text.replace('transitionRate="', 'transitionRate="3', 1))
        wait_for(lambda: session.serial == 3, what="the bake of the library edit")
        after = served_trace(server.port, 3)
        same_timeline(after, simulate(document))
        assert after["duration"] > before["duration"]


def test_a_document_broken_from_the_start(tmp_path: Path) -> None:
    """No good bake yet: the state says why and no bake is served; the fix brings bake 1."""
    document = copy_presentation("interruption.mpml", tmp_path)
    good = document.read_text(encoding="utf-8")
    save(document, good.replace("</Body>", "</Bodyy>"))
    with serving(document) as server:
        session = server.session
        wait_for(lambda: session.outcomes >= 1, what="the first (failed) bake")
        state = json.loads(get(server.port, "/api/state")[2])
        assert state["ok"] is False and state["serial"] == 0 and state["duration"] is None
        assert state["diagnostics"][0]["code"].startswith("X1")
        assert state["diagnostics"][0]["span"]["line"] == good.count("\n", 0,
                                                                      good.index("</Body>")) + 1
        assert get(server.port, "/bake/0/scene.glb")[0] == 404
        save(document, good)
        wait_for(lambda: session.serial == 1, what="the bake after the fix")
        same_timeline(served_trace(server.port, 1), simulate(document))


def test_an_own_characters_model_and_bone_map_rebake(tmp_path: Path) -> None:
    """rigged_figure.mpml: the Khronos RiggedFigure plays the girl's gestures through its
    bone map, RiggedFigure.bones.xml; saving either file re-bakes."""
    import shutil

    from preview_support import SAMPLES

    shutil.copytree(SAMPLES / "RiggedFigure", tmp_path / "RiggedFigure")
    document = tmp_path / "rigged_figure.mpml"
    shutil.copy(SAMPLES / "rigged_figure.mpml", document)
    model = tmp_path / "RiggedFigure" / "RiggedFigure.gltf"
    bones = tmp_path / "RiggedFigure" / "RiggedFigure.bones.xml"
    with serving(document) as server:
        session = server.session
        wait_for(lambda: session.serial == 1, what="the first bake")
        for serial, changed in enumerate((model, bones), 2):
            save(changed, changed.read_text(encoding="utf-8") + "\n")
            wait_for(lambda s=serial: session.serial == s, what=f"the bake after {changed}")
        same_timeline(served_trace(server.port, 3), simulate(document))
