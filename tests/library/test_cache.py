"""The library cache on disk (mpmlc/library/cache.py): a hit is the library a fresh load
gives, array for array and bit for bit; a changed file, a corrupt or foreign entry, or a
library that cannot be cached exactly is loaded afresh; MPMLC_CACHE=off writes nothing."""

from __future__ import annotations

import dataclasses
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from mpmlc.diagnostics import Sink
from mpmlc.library import cache, load_library
from mpmlc.library import load as fresh
from mpmlc.library.cache import cache_folder, lookup
from mpmlc.library.cache_codec import BadEntry, Uncacheable, entry_bytes, read_entry
from mpmlc.library.types import Library
from mpmlc.paths import bundled_resources

ROOT = Path(__file__).resolve().parents[2]
GIRL = bundled_resources() / "girl" / "library.xml"
DATA = ROOT / "tests" / "data" / "libraries"
SHOWROOM = ROOT / "samples" / "presentations" / "showroom.mpml"


@pytest.fixture(autouse=True)
def cache_home(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> Path:
    home = tmp_path / "cache-home"
    monkeypatch.setenv("XDG_CACHE_HOME", str(home))
    monkeypatch.delenv("MPMLC_CACHE", raising=False)
    return home / "mpmlc"


def assert_same(a: Any, b: Any, where: str = "library") -> None:
    """Equal values of the same types; arrays of the same dtype, shape, bytes and
    writeability; dicts with the same keys in the same order."""
    assert type(a) is type(b), where
    if isinstance(a, np.ndarray):
        assert (a.dtype, a.shape, a.flags.writeable) == (b.dtype, b.shape, b.flags.writeable), where
        assert a.tobytes() == b.tobytes(), where
    elif dataclasses.is_dataclass(a):
        for f in dataclasses.fields(a):
            assert_same(getattr(a, f.name), getattr(b, f.name), f"{where}.{f.name}")
    elif isinstance(a, dict):
        assert list(a) == list(b), where
        for k in a:
            assert_same(a[k], b[k], f"{where}[{k!r}]")
    elif isinstance(a, (tuple, list)):
        assert len(a) == len(b), where
        for i, (x, y) in enumerate(zip(a, b)):
            assert_same(x, y, f"{where}[{i}]")
    else:
        assert a == b, where


def load(path: Path) -> tuple[Library | None, list[str]]:
    sink = Sink()
    library = load_library(path, sink)
    return library, [repr(d) for d in sink.diagnostics]


def no_fresh_load(monkeypatch: pytest.MonkeyPatch) -> None:
    def refuse(*args: object) -> None:
        raise AssertionError("the library was read afresh, not from the cache")
    monkeypatch.setattr(fresh, "load_library", refuse)


def copy_data_library(tmp_path: Path, name: str = "clean.xml") -> Path:
    folder = tmp_path / "lib"
    shutil.copytree(DATA / "footage", folder / "footage")
    shutil.copyfile(DATA / name, folder / "library.xml")
    return folder / "library.xml"


def entries(folder: Path) -> list[Path]:
    return sorted(folder.glob("library-*.bin")) if folder.is_dir() else []


@pytest.mark.parametrize("library", [GIRL, DATA / "clean.xml", DATA / "clean_gltf.xml"],
                         ids=["girl", "bvh", "glb"])
def test_a_hit_is_the_fresh_load_array_for_array(library: Path, cache_home: Path,
                                                 monkeypatch: pytest.MonkeyPatch) -> None:
    reference = fresh.load_library(library, Sink())
    assert reference is not None
    first, said = load(library)
    assert said == [] and len(entries(cache_home)) == 1
    no_fresh_load(monkeypatch)
    hit, said = load(library)
    assert said == [] and hit is not None and hit is not first
    assert_same(hit, reference)
    assert_same(first, reference)


def test_a_changed_footage_file_is_read_again(tmp_path: Path, cache_home: Path) -> None:
    library = copy_data_library(tmp_path)
    before, _ = load(library)
    bvh = library.parent / "footage" / "nod.bvh"
    lines = bvh.read_text().splitlines()
    frame = lines.index("MOTION") + 4  # the second frame: the hips turn 3 degrees
    values = lines[frame].split()
    values[3] = "3.000000"
    lines[frame] = " ".join(values)
    bvh.write_text("\n".join(lines) + "\n")
    after, said = load(library)
    reference = fresh.load_library(library, Sink())
    assert said == [] and before is not None and after is not None and reference is not None
    assert_same(after, reference)
    assert not np.array_equal(after.motions["nod"].tracks[0].rotations,
                              before.motions["nod"].tracks[0].rotations)
    assert len(entries(cache_home)) == 1  # one entry per library: the old one replaced


def _corrupt(data: bytes, how: str) -> bytes:
    if how == "flipped":
        middle = len(data) // 2
        return data[:middle] + bytes([data[middle] ^ 0x10]) + data[middle + 1:]
    if how == "truncated":
        return data[:len(data) // 2]
    if how == "empty":
        return b""
    if how == "garbage":
        return b"\x80not a cache entry\x00" * 100
    if how == "other key":  # a whole entry, of another content
        return entry_bytes("0" * 64, ("skeleton", {}))
    raise AssertionError(how)


@pytest.mark.parametrize("how", ["flipped", "truncated", "empty", "garbage", "other key"])
def test_a_corrupt_entry_is_ignored_and_rewritten(tmp_path: Path, cache_home: Path,
                                                  how: str) -> None:
    library = copy_data_library(tmp_path)
    load(library)
    [entry] = entries(cache_home)
    entry.write_bytes(_corrupt(entry.read_bytes(), how))
    again, said = load(library)
    assert said == [] and again is not None
    assert_same(again, fresh.load_library(library, Sink()))
    assert lookup(library).library is not None  # the entry was written anew


def test_an_entry_with_the_right_key_but_wrong_values_is_ignored(tmp_path: Path,
                                                                 cache_home: Path) -> None:
    library = copy_data_library(tmp_path)
    load(library)
    [entry] = entries(cache_home)
    found = lookup(library)
    assert found.library is not None
    entry.write_bytes(entry_bytes(found.key, ("not a skeleton", {("nod", "nod"): 1})))
    again, said = load(library)
    assert said == [] and again is not None
    assert_same(again, fresh.load_library(library, Sink()))


def test_a_library_with_errors_is_never_cached(tmp_path: Path, cache_home: Path) -> None:
    library = copy_data_library(tmp_path, "lp002_missing_footage.xml")
    first, said = load(library)
    again, said_again = load(library)
    assert first is None and again is None and said and said == said_again
    assert entries(cache_home) == []


def test_external_buffers_are_not_cached(tmp_path: Path, cache_home: Path) -> None:
    """A .gltf names its .bin: the key does not cover it, so the library is not cached."""
    library = copy_data_library(tmp_path, "clean_gltf.xml")
    footage = library.parent / "footage"
    data = (footage / "skel.glb").read_bytes()
    size = int.from_bytes(data[12:16], "little")
    raw = json.loads(data[20:20 + size])
    binary = data[20 + size + 8:]
    raw["buffers"][0]["uri"] = "skel.bin"
    (footage / "skel.bin").write_bytes(binary[:raw["buffers"][0]["byteLength"]])
    (footage / "skel.gltf").write_text(json.dumps(raw))
    library.write_text(library.read_text().replace('skeleton="footage/skel.glb"',
                                                   'skeleton="footage/skel.gltf"'))
    loaded, said = load(library)
    assert loaded is not None and said == []
    assert entries(cache_home) == []


def test_off_writes_nothing(monkeypatch: pytest.MonkeyPatch, cache_home: Path) -> None:
    monkeypatch.setenv("MPMLC_CACHE", "off")
    assert cache_folder() is None
    library, said = load(GIRL)
    assert library is not None and said == [] and not cache_home.exists()


def test_the_cache_lives_under_xdg_cache_home_or_home(monkeypatch: pytest.MonkeyPatch,
                                                      tmp_path: Path) -> None:
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "x"))
    assert cache_folder() == tmp_path / "x" / "mpmlc"
    monkeypatch.setenv("XDG_CACHE_HOME", "relative/ignored")  # the XDG spec
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_folder() == tmp_path / "home" / ".cache" / "mpmlc"


def test_the_codec_refuses_what_it_cannot_write_exactly() -> None:
    for value in (float("nan"), np.arange(6.0)[::2], np.zeros(2, dtype=np.complex128),
                  [1, 2], {1, 2}, object()):
        with pytest.raises(Uncacheable):
            entry_bytes("k", value)
    value = (np.arange(3.0), {("a", "b"): (1, "x", None, True, Path("/p"))})
    back = read_entry(entry_bytes("k", value), "k")
    assert_same(back, value)
    with pytest.raises(BadEntry):
        read_entry(entry_bytes("k", value), "another key")


def test_simulate_prints_the_same_from_the_cache(monkeypatch: pytest.MonkeyPatch,
                                                 cache_home: Path) -> None:
    monkeypatch.setenv("MPMLC_ESPEAK", "none")
    runs = []
    for setting in ("off", "", ""):  # no cache, a miss that writes, a hit
        monkeypatch.setenv("MPMLC_CACHE", setting)
        result = CliRunner().invoke(main, ["simulate", str(SHOWROOM)])
        runs.append((result.exit_code, result.output))
    assert runs[0][0] == 0 and runs[0] == runs[1] == runs[2]
    assert len(entries(cache_home)) == 1


def test_simulate_from_the_cache_reads_no_gltf_and_starts_no_speech(cache_home: Path) -> None:
    """What a run of a cached library leaves out: the glTF and BVH readers, pygltflib, the
    lint rules, the speech worker (nobody speaks through eSpeak), what the CLI needs
    only on a crash or a write (traceback, secrets), and hashlib (the girl's entry is
    sealed: her files are not hashed)."""
    code = ("import sys, os\nfrom mpmlc.cli import main\n"
            f"sys.argv=['mpmlc','simulate',{str(SHOWROOM)!r}]\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "heavy=('pygltflib','mpmlc.library.gltf_footage','mpmlc.library.gltf_light',"
            "'mpmlc.library.skeleton','mpmlc.library.bvh','mpmlc.library.rules',"
            "'mpmlc.library.load','mpmlc.motion.retarget','mpmlc.speech.worker',"
            "'mpmlc.vrm.avatar','traceback','secrets','subprocess','hashlib')\n"
            "print([m for m in heavy if m in sys.modules], file=sys.stderr)\n")
    env = {**os.environ, "XDG_CACHE_HOME": str(cache_home.parent), "MPMLC_ESPEAK": "none"}
    first = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                           env=env, check=True)
    assert "mpmlc.library.gltf_footage" in first.stderr  # a miss reads the footage
    second = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            env=env, check=True)
    assert second.stderr.strip().splitlines()[-1] == "[]"
    assert second.stdout == first.stdout


def test_a_pipe_for_footage_or_entry_never_blocks(tmp_path: Path, cache_home: Path) -> None:
    """The key reads every file a library names: a FIFO in place of the footage (or of
    the cache entry) must not block it; the loader then says what it always says."""
    library = copy_data_library(tmp_path)
    load(library)
    [entry] = entries(cache_home)
    entry.unlink()
    os.mkfifo(entry)
    code = ("import sys\nfrom pathlib import Path\nfrom mpmlc.diagnostics import Sink\n"
            "from mpmlc.library import load_library\n"
            f"sink = Sink()\nlib = load_library(Path({str(library)!r}), sink)\n"
            "print(lib is not None, sink.codes())\n")
    env = {**os.environ, "XDG_CACHE_HOME": str(cache_home.parent)}
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=60, check=True)
    assert done.stdout.split() == ["True", "[]"]
    footage = library.parent / "footage" / "nod.bvh"
    footage.unlink()
    os.mkfifo(footage)
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=env, timeout=60, check=True)
    assert done.stdout.strip() == "False ['LP002']"


def _header(entry: Path) -> dict[str, Any]:
    data = entry.read_bytes()
    start = len(b"mpmlc library cache 1\n") + 4
    size = int.from_bytes(data[start:start + 8], "little")
    header: dict[str, Any] = json.loads(data[start + 8:start + 8 + size])
    return header


def test_a_sealed_entry_is_taken_without_reading_the_files(
        cache_home: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The girl's files are old: her entry is sealed when written, and a later hit reads
    and hashes none of them; it is the fresh load array for array."""
    reference = fresh.load_library(GIRL, Sink())
    load(GIRL)
    [entry] = entries(cache_home)
    seal = _header(entry)["seal"]
    assert seal is not None and seal[1][0][0] == str(GIRL.resolve())
    no_fresh_load(monkeypatch)

    def no_key(*args: object) -> None:
        raise AssertionError("the files were hashed")
    monkeypatch.setattr(cache, "_key", no_key)
    hit, said = load(GIRL)
    assert said == [] and hit is not None
    assert_same(hit, reference)
    assert lookup(GIRL).key == _header(entry)["key"]


def test_a_fresh_file_is_keyed_by_content_until_it_settles(
        tmp_path: Path, cache_home: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A file changed less than 3 s ago could change again with the same times: no seal
    then; once the files have settled, a hit by content seals the entry anew."""
    library = copy_data_library(tmp_path)
    reference = fresh.load_library(library, Sink())
    load(library)
    [entry] = entries(cache_home)
    assert _header(entry)["seal"] is None
    hashed: list[object] = []
    content_key = cache._key
    monkeypatch.setattr(cache, "_key", lambda *a: hashed.append(a) or content_key(*a))
    no_fresh_load(monkeypatch)
    load(library)
    assert len(hashed) == 1 and _header(entry)["seal"] is None
    monkeypatch.setattr(cache, "_SETTLED_NS", 0)
    load(library)  # by content, then sealed
    assert len(hashed) == 2 and _header(entry)["seal"] is not None
    hit, said = load(library)  # by the seal
    assert len(hashed) == 2 and said == [] and hit is not None
    assert_same(hit, reference)


def test_a_file_changed_under_its_old_times_breaks_the_seal(
        tmp_path: Path, cache_home: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """The same size, the modification time set back: the change time still moved, so the
    content decides (and the changed frame is read); touching a file without changing it
    unseals the entry too, and the content finds it the same (negative control)."""
    monkeypatch.setattr(cache, "_SETTLED_NS", 0)
    library = copy_data_library(tmp_path)
    before, _ = load(library)
    [entry] = entries(cache_home)
    assert _header(entry)["seal"] is not None
    bvh = library.parent / "footage" / "nod.bvh"
    times = bvh.stat()
    text = bvh.read_text()
    lines = text.splitlines()
    frame = lines.index("MOTION") + 4  # the second frame: the hips turn 3 degrees
    values = lines[frame].split()
    values[3] = "3.000000"
    lines[frame] = " ".join(values)
    changed = "\n".join(lines) + "\n"
    assert changed != text and len(changed) == len(text)
    bvh.write_text(changed)
    os.utime(bvh, ns=(times.st_atime_ns, times.st_mtime_ns))
    assert bvh.stat().st_mtime_ns == times.st_mtime_ns and bvh.stat().st_size == times.st_size
    after, said = load(library)
    assert said == [] and after is not None and before is not None
    assert_same(after, fresh.load_library(library, Sink()))
    assert any(not np.array_equal(a.rotations, b.rotations) or
               not np.array_equal(a.translations, b.translations)
               for m in after.motions for a, b in zip(after.motions[m].tracks,
                                                      before.motions[m].tracks, strict=True))
    hashed: list[object] = []
    content_key = cache._key
    monkeypatch.setattr(cache, "_key", lambda *a: hashed.append(a) or content_key(*a))
    no_fresh_load(monkeypatch)
    os.utime(bvh)
    load(library)
    assert len(hashed) == 1  # the seal no longer held; the content was the same
