"""Tab completion offers documents where a command takes documents (issue 19: `bake`
offered .glb, .json and .vtt files), checked through bash with click's own script."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # bash and mpmlc processes

MPMLC = Path(sys.executable).parent / "mpmlc"


def complete(words: list[str], cwd: Path) -> list[str]:
    """What bash offers after `words` (the last one being completed)."""
    script = ('eval "$(_MPMLC_COMPLETE=bash_source mpmlc)"; COMP_WORDS=(' +
              " ".join(f"'{w}'" for w in words) + f"); COMP_CWORD={len(words) - 1}; "
              '_mpmlc_completion mpmlc 2>/dev/null; printf "%s\\n" "${COMPREPLY[@]}"')
    env = dict(os.environ, PATH=f"{MPMLC.parent}{os.pathsep}{os.environ['PATH']}")
    done = subprocess.run(["bash", "-c", script], check=True, capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=60)
    return [line for line in done.stdout.splitlines() if line]


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    for name in ("talk.mpml", "Intro.MPML", "talk.glb", "talk.json", "talk.vtt",
                 "notes.txt", "sub/inner.mpml"):
        (tmp_path / name).parent.mkdir(exist_ok=True)
        (tmp_path / name).write_text("")
    return tmp_path


@pytest.mark.parametrize("command", ["bake", "validate", "simulate"])
def test_documents_are_offered_and_nothing_else(command: str, folder: Path) -> None:
    assert complete(["mpmlc", command, ""], folder) == ["Intro.MPML", "talk.mpml"]
    assert complete(["mpmlc", command, "t"], folder) == ["talk.mpml"]
    assert complete(["mpmlc", command, "sub/"], folder) == ["sub/inner.mpml"]


def test_bake_output_still_completes_any_path(folder: Path) -> None:
    done = subprocess.run([str(MPMLC)], check=True, capture_output=True, text=True,
                          cwd=folder, timeout=60,
                          env=dict(os.environ, _MPMLC_COMPLETE="bash_complete",
                                   COMP_WORDS="mpmlc bake talk.mpml -o ", COMP_CWORD="4"))
    assert done.stdout.splitlines() == ["file,"]  # the shell's own file completion
