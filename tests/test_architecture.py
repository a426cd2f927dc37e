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
                           "collections", "math", "functools", "itertools", "bisect"}, (path, name)
            if top == "mpmlc":
                # mpmlc.records: the dataclass decorator (standard library only)
                assert name.startswith("mpmlc.motion") or name == "mpmlc.records", (path, name)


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


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


MODULES = {_module_name(p): p for p in PACKAGE.rglob("*.py")}


def _runtime_imports(path: Path) -> set[str]:
    """The mpmlc modules `path` imports when it runs: at the top or inside a function
    (a late import still closes a cycle), but not under ``if TYPE_CHECKING:``;
    ``from pkg import mod`` is an import of ``pkg.mod``."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and ast.unparse(node.test) in {"TYPE_CHECKING",
                                                                  "typing.TYPE_CHECKING"}:
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(a.name for a in node.names if a.name.startswith("mpmlc"))
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0 \
                and node.module.startswith("mpmlc"):
            for alias in node.names:
                sub = f"{node.module}.{alias.name}"
                found.add(sub if sub in MODULES else node.module)
        for child in ast.iter_child_nodes(node):
            visit(child)
    visit(tree)
    return found & set(MODULES)


def test_no_import_cycles() -> None:
    """No module imports itself through others (Tarjan's strongly connected components
    of the import graph); a late import inside a function counts, a type-only one not."""
    graph = {name: sorted(_runtime_imports(path) - {name}) for name, path in MODULES.items()}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles: list[list[str]] = []

    def connect(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for name in sorted(graph):
        if name not in index:
            connect(name)
    assert cycles == []


def test_the_cycle_test_sees_a_late_import() -> None:
    """The graph is not empty and finds what it should: cli imports the pipeline late."""
    assert "mpmlc.pipeline" in _runtime_imports(MODULES["mpmlc.cli"])
    assert "mpmlc.timeline.scheduler" not in _runtime_imports(MODULES["mpmlc.timeline.verbs"])


READERS = {"mpmlc.xmlsafe", "mpmlc.library.reader", "mpmlc.library.load",
           "mpmlc.library.skeleton", "mpmlc.library.gltf_footage", "mpmlc.library.bvh",
           "mpmlc.library.gltf_light", "mpmlc.library.model", "mpmlc.library.footage",
           "mpmlc.front.libdecl", "mpmlc.front.source", "mpmlc.vrm.read", "mpmlc.vrm.body"}


def test_bake_reads_no_files() -> None:
    """bake writes what the earlier stages read: it imports no reader (the model resource
    is loaded by the library stage, with real diagnostics)."""
    for path in _modules("bake"):
        assert not _runtime_imports(path) & READERS, path
        assert not {n for n in _imports(path) if n in READERS or n == "mpmlc.library"}, path


def test_speech_imports_numpy_the_diagnostics_and_the_model_only() -> None:
    """mpmlc/speech sits between the front end and the timeline: it never sees XML, glTF
    or the timeline's scheduler; serve.py (the worker) imports no numpy, to start fast."""
    for path in _modules("speech"):
        for name in _imports(path):
            top = name.split(".")[0]
            assert top not in {"lxml", "xmlschema", "pygltflib", "click", "rich"}, (path, name)
            if top == "mpmlc":
                assert name.startswith(("mpmlc.speech", "mpmlc.diagnostics",
                                        "mpmlc.front.model", "mpmlc.records")), (path, name)
    for module in ("serve.py", "espeak.py"):
        assert "numpy" not in _imports(PACKAGE / "speech" / module)


def test_records_imports_the_standard_library_only() -> None:
    """mpmlc.records (the dataclass decorator) is a leaf every layer may import."""
    assert all(n.split(".")[0] in {"__future__", "collections", "dataclasses", "inspect",
                                   "operator", "sys", "typing"}
               for n in _imports(PACKAGE / "records.py"))


def test_no_module_is_over_500_lines() -> None:
    """Small modules (DESIGN.md, lesson 10): split a module along its seams before 500."""
    long = {name: n for name, path in MODULES.items()
            if (n := len(path.read_text(encoding="utf-8").splitlines())) > 500}
    assert long == {}
