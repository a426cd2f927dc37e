"""The layers keep their distance (DESIGN.md, lesson 3), checked on the source."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "mpmlc"


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _modules(folder: str) -> list[Path]:
    return sorted((PACKAGE / folder).rglob("*.py"))


def test_motion_imports_numpy_and_itself_only() -> None:
    for path in _modules("motion"):
        for name in _imports(path):
            top = name.split(".")[0]
            assert top in {"numpy", "mpmlc", "__future__", "dataclasses", "typing",
                           "collections", "math", "functools", "itertools"}, (path, name)
            if top == "mpmlc":
                assert name.startswith("mpmlc.motion"), (path, name)


def test_only_cli_imports_click_or_rich() -> None:
    for path in PACKAGE.rglob("*.py"):
        if path.name == "cli.py":
            continue
        for name in _imports(path):
            assert name.split(".")[0] not in {"click", "rich"}, (path, name)


def test_bake_never_sees_xml_or_the_front_end() -> None:
    """bake works from the Timeline; of the front end it may know only the model types."""
    for path in _modules("bake"):
        for name in _imports(path):
            assert name.split(".")[0] not in {"lxml", "xmlschema"}, (path, name)
            if name.startswith("mpmlc.front"):
                assert name == "mpmlc.front.model", (path, name)


def test_speech_imports_numpy_the_diagnostics_and_the_model_only() -> None:
    """mpmlc/speech sits between the front end and the timeline: it never sees XML, glTF
    or the timeline's scheduler; serve.py (the worker) imports no numpy, to start fast."""
    for path in _modules("speech"):
        for name in _imports(path):
            top = name.split(".")[0]
            assert top not in {"lxml", "xmlschema", "pygltflib", "click", "rich"}, (path, name)
            if top == "mpmlc":
                assert name.startswith(("mpmlc.speech", "mpmlc.diagnostics",
                                        "mpmlc.front.model")), (path, name)
    for module in ("serve.py", "espeak.py"):
        assert "numpy" not in _imports(PACKAGE / "speech" / module)
