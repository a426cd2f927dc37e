"""Many documents at once: `bake FILE... --out-dir DIR --jobs N` and `validate FILE...
--jobs N`, through the installed command: outputs, one line per failure, the worst exit
status, the same bytes as one document at a time, and no partial files on SIGTERM."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from tests.bench.generate import write_small_documents

pytestmark = pytest.mark.slow  # real processes: batch bakes, a pool, SIGTERM

ROOT = Path(__file__).resolve().parents[2]
MPMLC = str(Path(sys.executable).parent / "mpmlc")
MISTAKE = ROOT / "docs" / "tutorial" / "03_mistake.mpml"


def run(*args: str, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([MPMLC, *args, "--no-color"], check=False, capture_output=True,
                          text=True, timeout=300, cwd=cwd)


@pytest.fixture(scope="module")
def documents(tmp_path_factory: pytest.TempPathFactory) -> list[Path]:
    return write_small_documents(tmp_path_factory.mktemp("docs"), 4)


def test_bake_many_writes_each_and_reports_each_failure_once(documents: list[Path],
                                                             tmp_path: Path) -> None:
    broken = tmp_path / "broken.mpml"
    broken.write_text(documents[0].read_text().replace('gesture("hello")', 'gesture("wave")', 1))
    out = tmp_path / "out"
    done = run("bake", *map(str, documents), str(broken), str(MISTAKE), "--out-dir", str(out),
               "--jobs", "2")
    assert done.returncode == 1
    lines = done.stderr.splitlines()
    assert lines == [
        (f"{broken}:10:28: error[S220]: the motion library of 'yuki' has no motion 'wave' "
         "[1 error, 0 warnings]"),
        (f"{MISTAKE}:23:27: error[S220]: the motion library of 'ken' has no motion 'wave' "
         "[2 errors, 0 warnings]"),
        f"baked 4 of 6 documents into {out}; 2 failed"]
    # each document speaks: its audio track beside its GLB (docs/speech.md)
    assert sorted(p.name for p in out.iterdir()) == sorted(
        p.stem + ext for p in documents for ext in (".glb", ".wav"))


def test_each_output_is_the_bytes_of_a_bake_on_its_own(documents: list[Path],
                                                       tmp_path: Path) -> None:
    one_at_a_time = {}
    for path in documents:
        target = tmp_path / f"alone_{path.stem}.glb"
        assert run("bake", str(path), "-o", str(target)).returncode == 0
        one_at_a_time[path.stem] = target.read_bytes()
    for jobs in ("1", "2"):
        out = tmp_path / f"jobs{jobs}"
        done = run("bake", *map(str, documents), "--out-dir", str(out), "--jobs", jobs,
                   "--fps", "30")
        assert done.returncode == 0 and done.stderr == f"baked 4 of 4 documents into {out}\n"
        for path in documents:
            assert (out / f"{path.stem}.glb").read_bytes() == one_at_a_time[path.stem], jobs


def test_exit_status_is_the_worst(documents: list[Path], tmp_path: Path,
                                  monkeypatch: pytest.MonkeyPatch) -> None:
    """A bug in mpmlc on one document (exit 3) outranks an input error (1); the other
    documents are still baked."""
    import mpmlc.pipeline

    real = mpmlc.pipeline.bake

    def buggy(path: Path, *args: object, **kwargs: object) -> object:
        if path == documents[1]:
            raise RuntimeError("a bug")
        return real(path, *args, **kwargs)  # type: ignore[arg-type]
    monkeypatch.setattr(mpmlc.pipeline, "bake", buggy)
    out = tmp_path / "out"
    result = CliRunner().invoke(main, ["bake", *map(str, documents), str(MISTAKE),
                                       "--out-dir", str(out), "--jobs", "1", "--no-color"])
    assert result.exit_code == 3
    assert f"mpmlc: internal error on {documents[1]}; run again with --debug" in result.stderr
    assert f"{MISTAKE}:23:27: error[S220]" in result.stderr
    assert sorted(p.name for p in out.iterdir()) == sorted(
        p.stem + ext for p in documents if p != documents[1] for ext in (".glb", ".wav"))


def test_usage_errors(documents: list[Path], tmp_path: Path) -> None:
    a, b = map(str, documents[:2])
    assert run("bake", a, b, "-o", str(tmp_path / "x.glb")).returncode == 2
    assert run("bake", a).returncode == 2
    twin = tmp_path / "twin"
    twin.mkdir()
    (twin / documents[0].name).write_text(documents[0].read_text())
    clash = run("bake", a, str(twin / documents[0].name), "--out-dir", str(tmp_path / "o"))
    assert clash.returncode == 2 and "would both write" in clash.stderr
    traced = run("bake", a, b, "--out-dir", str(tmp_path / "o"), "--trace", "t.json")
    assert traced.returncode == 2 and "one at a time" in traced.stderr
    assert not (tmp_path / "o").exists()


def test_validate_many_with_jobs_prints_what_one_process_prints(documents: list[Path]) -> None:
    files = [*map(str, documents), str(MISTAKE), str(ROOT / "samples/presentations/showroom.mpml")]
    alone = run("validate", *files, "--jobs", "1")
    together = run("validate", *files, "--jobs", "2")
    assert alone.returncode == together.returncode == 1
    assert together.stderr == alone.stderr and together.stderr.endswith("2 errors, 0 warnings\n")
    assert run("validate", *files[:4], "-j", "2").returncode == 0


def test_sigterm_leaves_no_partial_output(tmp_path: Path) -> None:
    documents = write_small_documents(tmp_path / "many", 40)
    out = tmp_path / "out"
    process = subprocess.Popen([MPMLC, "bake", *map(str, documents), "--out-dir", str(out),
                                "--jobs", "2", "--fps", "120"], stderr=subprocess.PIPE,
                               text=True)
    deadline = time.monotonic() + 60
    while time.monotonic() < deadline and not (out.is_dir() and any(out.glob("*.glb"))):
        time.sleep(0.05)
    process.send_signal(signal.SIGTERM)
    _, err = process.communicate(timeout=60)
    assert process.returncode == 130 and err.endswith("mpmlc: interrupted\n"), err
    names = os.listdir(out)
    # no temporary files: only whole GLBs and their audio tracks
    assert names and all(n.endswith((".glb", ".wav")) for n in names), names
    assert len([n for n in names if n.endswith(".glb")]) < 40


def test_the_library_cache_watches_the_rest_pose_footage(tmp_path: Path) -> None:
    """A <RestPose> footage changed between two documents of a chunk is read again
    (the cache used to stamp only the library, skeleton and sample footage)."""
    from mpmlc.batch import LibraryCache
    from mpmlc.diagnostics import Sink

    data = ROOT / "tests" / "data" / "libraries"
    (tmp_path / "footage").mkdir()
    for name in ("skel.bvh", "nod.bvh"):
        (tmp_path / "footage" / name).write_bytes((data / "footage" / name).read_bytes())
    rest = tmp_path / "footage" / "rest.bvh"
    rest.write_bytes((data / "footage" / "nod.bvh").read_bytes())
    (tmp_path / "lib.xml").write_text((data / "lp005_rest_pose.xml").read_text().replace(
        'footage/nod.bvh" frame="5000"', 'footage/rest.bvh" frame="0"'))
    cache = LibraryCache()
    first = cache(tmp_path / "lib.xml", Sink())
    assert first is not None and cache(tmp_path / "lib.xml", Sink()) is first
    os.utime(rest, ns=(rest.stat().st_atime_ns, rest.stat().st_mtime_ns + 10**9))
    again = cache(tmp_path / "lib.xml", Sink())
    assert again is not None and again is not first


def test_a_chunk_loads_a_library_once_while_its_files_are_unchanged(tmp_path: Path) -> None:
    import shutil

    from mpmlc.batch import LibraryCache
    from mpmlc.diagnostics import Sink

    girl = tmp_path / "girl"
    shutil.copytree(ROOT / "mpmlc" / "resources" / "girl", girl)
    cache = LibraryCache()
    first = cache(girl / "library.xml", Sink())
    assert first is not None and cache(girl / "library.xml", Sink()) is first
    footage = girl / "footage.glb"
    os.utime(footage, ns=(footage.stat().st_atime_ns, footage.stat().st_mtime_ns + 10**9))
    again = cache(girl / "library.xml", Sink())
    assert again is not None and again is not first  # re-read after the footage changed
    (girl / "library.xml").write_text("<MotionLibrary/>")
    sink = Sink()
    assert cache(girl / "library.xml", sink) is None and sink.has_errors
