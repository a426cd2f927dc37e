"""Atomic output under signals (issue 8): a bake interrupted by SIGINT or SIGTERM exits
non-zero, leaves no output and no temporary file, and an existing output keeps its bytes;
a bake that succeeds replaces it with a complete new file. Real processes, real signals."""

from __future__ import annotations

import os
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pytest

from tests.bench.generate import long_presentation

pytestmark = pytest.mark.slow  # real processes baking long documents

OLD = b"the previous, complete output"


@pytest.fixture(scope="module")
def long_doc(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """A minute and a half of two agents: at 120 fps the bake takes a second or two and
    writes megabytes, so a signal can land while computing and while writing."""
    path = tmp_path_factory.mktemp("long") / "long.mpml"
    path.write_text(long_presentation(1.5), encoding="utf-8")
    return path


def start(doc: Path, out: Path, *extra: str) -> subprocess.Popen[bytes]:
    return subprocess.Popen([sys.executable, "-m", "mpmlc", "bake", str(doc), "-o", str(out),
                             "--fps", "120", "--no-color", *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)


def leftovers(folder: Path) -> list[str]:
    return sorted(p.name for p in folder.iterdir() if p.name.endswith(".part"))


def wait_for_temporary(proc: subprocess.Popen[bytes], folder: Path, limit: float) -> bool:
    """Poll until the writer's temporary file exists (True), or the bake ends (False)."""
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline and proc.poll() is None:
        if leftovers(folder):
            return True
        time.sleep(0.0005)
    return False


def wait_for_handler(proc: subprocess.Popen[bytes], limit: float) -> bool:
    """Poll until the bake has installed its SIGTERM handler (the kernel's SigCgt mask of
    the process, Linux), which it does right before it runs the pipeline: a condition to
    wait for, not a guessed sleep. False when the bake ended first or after `limit` s."""
    status = Path(f"/proc/{proc.pid}/status")
    bit = 1 << (signal.SIGTERM - 1)
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline and proc.poll() is None:
        try:
            caught = next(line for line in status.read_text().splitlines()
                          if line.startswith("SigCgt:"))
        except (OSError, StopIteration):
            return False
        if int(caught.split()[1], 16) & bit:
            return True
        time.sleep(0.001)
    return False


def finish(proc: subprocess.Popen[bytes]) -> tuple[int, str]:
    _, err = proc.communicate(timeout=60)
    return proc.returncode, err.decode("utf-8", "replace")


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["INT", "TERM"])
def test_a_signal_while_computing_leaves_the_old_output(tmp_path: Path, long_doc: Path,
                                                        signum: int) -> None:
    out = tmp_path / "talk.glb"
    out.write_bytes(OLD)
    proc = start(long_doc, out, "--trace", str(tmp_path / "t.json"))
    if not Path("/proc/self/status").is_file():
        proc.kill()
        pytest.skip("no /proc to see when the bake has its handler (not Linux)")
    assert wait_for_handler(proc, 60), "the bake ended before its handler was installed"
    assert proc.poll() is None, "the bake ended before the signal; make the document longer"
    proc.send_signal(signum)
    code, err = finish(proc)
    assert code != 0 and "Traceback" not in err
    assert out.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["talk.glb"]


@pytest.mark.parametrize("signum", [signal.SIGINT, signal.SIGTERM], ids=["INT", "TERM"])
def test_a_signal_while_writing_leaves_no_temporary(tmp_path: Path, long_doc: Path,
                                                    signum: int) -> None:
    out = tmp_path / "talk.glb"
    out.write_bytes(OLD)
    for _ in range(3):  # the write phase is short: catch it (almost always the first time)
        proc = start(long_doc, out)
        caught = wait_for_temporary(proc, tmp_path, 60)
        if caught:
            proc.send_signal(signum)
        code, err = finish(proc)
        if caught:
            break
        assert code == 0, err
        out.write_bytes(OLD)
    else:
        pytest.skip("never caught the writer with its temporary file open")
    assert "Traceback" not in err
    assert leftovers(tmp_path) == []
    if code == 0:  # the signal landed after the rename: the new output is complete
        data = out.read_bytes()
        assert data[:4] == b"glTF" and struct.unpack_from("<I", data, 8)[0] == len(data)
    else:
        assert out.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["talk.glb"]


def test_a_failing_bake_leaves_the_old_output(tmp_path: Path) -> None:
    doc = tmp_path / "bad.mpml"
    doc.write_text('<MPML3D version="1.0"><Head><Scene><Entity type="human" name="yuki" '
                   'resourcePath="girl"/></Scene></Head><Body startImmediately="t">'
                   '<Task name="t"><Action>yuki.wait(86400)</Action>'
                   '<Action>yuki.wait(86400)</Action></Task></Body></MPML3D>')
    out = tmp_path / "talk.glb"
    out.write_bytes(OLD)
    code, err = finish(start(doc, out))
    assert code == 1 and "T300" in err
    assert out.read_bytes() == OLD
    assert sorted(p.name for p in tmp_path.iterdir()) == ["bad.mpml", "talk.glb"]


def test_a_successful_bake_replaces_the_output_whole(tmp_path: Path) -> None:
    doc = tmp_path / "ok.mpml"
    doc.write_text('<MPML3D version="1.0"><Head><Scene><Entity type="human" name="yuki" '
                   'resourcePath="girl"/></Scene></Head><Body startImmediately="t">'
                   '<Task name="t"><Action>yuki.gesture("hello")</Action></Task></Body>'
                   "</MPML3D>")
    out = tmp_path / "talk.glb"
    out.write_bytes(OLD)
    os.chmod(out, 0o644)
    code, err = finish(start(doc, out))
    assert code == 0, err
    data = out.read_bytes()
    assert data[:4] == b"glTF" and struct.unpack_from("<I", data, 8)[0] == len(data)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["ok.mpml", "talk.glb"]
