"""The `mpmlc` process (mpmlc/entry.py) leaves with os._exit once a command is done: its
whole output still arrives, through a pipe too, with the command's exit status; and it
exits as usual when something waits for the normal exit."""

from __future__ import annotations

import atexit
import os
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from mpmlc.entry import _nothing_waits

ROOT = Path(__file__).resolve().parents[1]
SHOWROOM = ROOT / "samples" / "presentations" / "showroom.mpml"
MISTAKE = ROOT / "docs" / "tutorial" / "03_mistake.mpml"


def process(*args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "MPMLC_ESPEAK": "none", "NO_COLOR": "1"}
    return subprocess.run([sys.executable, "-m", "mpmlc", *args], capture_output=True,
                          text=True, env=env)


@pytest.mark.parametrize(("args", "status"), [
    (["simulate", str(SHOWROOM)], 0),
    (["simulate", str(SHOWROOM), "--format", "json"], 0),
    (["validate", str(MISTAKE)], 1),
    (["simulate"], 2),
])
def test_the_process_prints_all_and_keeps_the_status(args: list[str], status: int,
                                                     monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setenv("MPMLC_ESPEAK", "none")
    monkeypatch.setenv("NO_COLOR", "1")
    expected = CliRunner().invoke(main, args, prog_name="python -m mpmlc")
    done = process(*args)
    assert (done.returncode, done.stdout, done.stderr) == \
        (status, expected.stdout, expected.stderr)


def test_the_quick_exit_waits_for_atexit_callbacks_and_threads() -> None:
    atexit.register(print)
    try:
        assert not _nothing_waits()
    finally:
        atexit.unregister(print)
    code = ("import atexit, sys\n"
            "atexit.register(lambda: print('cleaned up'))\n"
            "sys.argv = ['mpmlc', '--version']\n"
            "from mpmlc.entry import run\nrun()\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0 and done.stdout.splitlines()[-1] == "cleaned up"


def test_the_process_collects_cyclic_garbage_less_often_but_still() -> None:
    """The CLI process raises the young generation's threshold (entry.GC_YOUNG_THRESHOLD):
    the collector stays on, and a cycle left behind is freed once enough is allocated."""
    code = ("import gc, sys, weakref\n"
            "import mpmlc.cli\n"
            "class Node:\n    pass\n"
            "def work():\n"
            "    a = Node(); a.me = a; ref = weakref.ref(a); del a\n"
            "    for _ in range(200_000):\n        b = Node(); b.me = b\n"
            "    print(gc.isenabled(), gc.get_threshold()[0], ref() is None)\n"
            "    sys.exit(0)\n"
            "mpmlc.cli.main = work\n"
            "from mpmlc.entry import run\nrun()\n")
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert done.stdout.split() == ["True", "50000", "True"]
