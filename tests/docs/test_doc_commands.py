"""Every shell command shown in README.md and docs/tutorial.md runs, exits as shown and
prints what the docs show (after the normalisation documented in docs/gen_outputs.py).

When an output changes on purpose, refresh the docs with one command:
    .venv/bin/python docs/gen_outputs.py
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import pytest

pytestmark = pytest.mark.slow  # runs every command the docs show

ROOT = Path(__file__).resolve().parents[2]


def _load(name: str) -> ModuleType:
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / f"{name}.py")
    assert spec and spec.loader
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module  # dataclasses look the module up while building classes
    spec.loader.exec_module(module)
    return module


gen = _load("gen_outputs")
DOCS = [ROOT / "README.md", ROOT / "docs" / "tutorial.md"]


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: p.name)
def test_every_command_prints_what_the_doc_shows(doc: Path, tmp_path: Path) -> None:
    commands, _ = gen.parse(doc)
    assert commands, f"no commands found in {doc.name}"
    workdir = gen.make_workdir(tmp_path)
    failures = []
    for command in commands:  # in order: later commands may read what earlier ones wrote
        status, output = gen.run(command, workdir)
        if status != command.status:
            failures.append(f"{doc.name}:{command.line}: `{command.text}` exited {status}, "
                            f"the doc says {command.status}\n{output}")
        elif command.shown is not None and output != gen.normalise(command.shown):
            failures.append(f"{doc.name}:{command.line}: `{command.text}` printed\n{output}\n"
                            f"--- but the doc shows ---\n{gen.normalise(command.shown)}")
    assert not failures, ("\n\n".join(failures)
                          + "\n\n(refresh with: .venv/bin/python docs/gen_outputs.py)")


def test_the_readme_starts_with_the_two_setup_commands() -> None:
    commands, _ = gen.parse(ROOT / "README.md")
    assert [c.text for c in commands[:2]] == [
        "pip install . && mpmlc bake samples/presentations/showroom.mpml -o showroom.glb",
        "pip install '.[test]' && python -m pytest"]


def test_tutorial_blocks_are_the_tutorial_files() -> None:
    _, files = gen.parse(ROOT / "docs" / "tutorial.md")
    assert files, "the tutorial shows no documents"
    for block in files:
        assert block.text == (ROOT / block.path).read_text(encoding="utf-8"), (
            f"tutorial.md:{block.line} differs from {block.path} (run docs/gen_outputs.py)")
    text = (ROOT / "docs" / "tutorial.md").read_text(encoding="utf-8")
    for path in sorted((ROOT / "docs" / "tutorial").glob("*.mpml")):
        assert f"docs/tutorial/{path.name}" in text, f"{path.name} is not in the tutorial"


def test_pip_lines_are_checked_not_run() -> None:
    assert gen.runnable("pip install '.[test]' && python -m pytest") == ""
    assert gen.runnable("pip install . && mpmlc --version") == "mpmlc --version"
    with pytest.raises(AssertionError):
        gen.runnable("pip install '.[nosuchextra]'")


def test_normalisation() -> None:
    assert gen.normalise("a  \nreal 0.31s\n\n\n") == "a\n<time>"
    assert gen.normalise("/tmp/x/out.glb: ok", Path("/tmp/x")) == "out.glb: ok"
