"""A cache of loaded libraries on disk, so that a run does not read and resample the
footage again when nothing changed (docs/performance.md, "The fixed cost, round three").

Where: ``$XDG_CACHE_HOME/mpmlc`` (default ``~/.cache/mpmlc``), one entry per library
file (its resolved path), mpmlc version and installation; ``MPMLC_CACHE=off`` (or 0, no,
false) turns the cache off.
An entry holds the skeleton and every sample's track (cache_codec.py: JSON and raw
arrays, never pickle) under a key that is the SHA-256 of mpmlc's version, its own
modules' sizes and times, the library's path and the content of the library file and
of every file it names (`fitting.library_files`). Only a library that loaded with no
diagnostic at all is written, and only when its glTF files hold all their buffers
(no external .bin the key would miss); the declaration is read afresh each time (it is
cheap, and its spans are the file's). A missing, stale, corrupt, truncated or foreign
entry is loaded afresh and rewritten, atomically (mpmlc/atomic.py); a cache that cannot
be written is skipped in silence: it only ever saves time.
"""

from __future__ import annotations

import hashlib
import json
import os
import stat
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from mpmlc.diagnostics import Sink

if TYPE_CHECKING:
    from mpmlc.library.decl import LibraryDecl
    from mpmlc.library.types import Library

_OFF = ("off", "0", "no", "false")
_LIMIT = 512 * 1024 * 1024  # the footage readers' own limit (gltf_footage.MAX_BYTES)
_PACKAGE = Path(__file__).resolve().parents[1]


@dataclass(frozen=True)
class Lookup:
    """What a lookup found: the library on a hit; else where to store it and under
    which key (None when the cache is off or the library cannot be keyed)."""

    library: Library | None = None
    entry: Path | None = None
    key: str = ""
    files: tuple[Path, ...] = ()


def cache_folder() -> Path | None:
    """The cache's folder, or None when ``MPMLC_CACHE`` turns it off (or there is no
    home to put it in)."""
    if os.environ.get("MPMLC_CACHE", "").strip().lower() in _OFF:
        return None
    base = os.environ.get("XDG_CACHE_HOME", "")
    if not os.path.isabs(base):  # the XDG spec: a relative value is ignored
        try:
            base = str(Path.home() / ".cache")
        except RuntimeError:
            return None
    return Path(base) / "mpmlc"


def _code_stamp() -> bytes:
    """mpmlc's version and the size and time of each of its modules: a changed loader
    (an upgrade, or a checkout being worked on) never reads an older one's entries."""
    from mpmlc import __version__

    parts = [__version__]
    for folder in ("library", "motion", "vrm", "."):
        with os.scandir(_PACKAGE / folder) as entries:
            for entry in sorted(entries, key=lambda e: e.name):
                if entry.name.endswith(".py"):
                    stat = entry.stat()
                    parts.append(f"{folder}/{entry.name}:{stat.st_size}:{stat.st_mtime_ns}")
    return "\n".join(parts).encode("utf-8")


def _key(path: Path, decl: LibraryDecl) -> tuple[str, tuple[Path, ...]] | None:
    """The content key of a library and the files it covers, or None if one of them
    cannot be read (the full load reports it)."""
    from mpmlc.library.fitting import library_files

    files = tuple(dict.fromkeys([path.resolve(), *library_files(decl, unique=True)]))
    digest = hashlib.sha256(_code_stamp())
    try:
        for file in files:
            data = _regular_bytes(file)
            if data is None:  # a pipe would block, a device never end: the loader says so
                return None
            digest.update(f"\n{file}\n{len(data)}\n".encode("utf-8", "surrogateescape"))
            digest.update(data)
    except (OSError, ValueError):
        return None
    return digest.hexdigest(), files


def lookup(path: Path) -> Lookup:
    """The cached library of the file at `path`, or where to store it once loaded."""
    folder = cache_folder()
    if folder is None:
        return Lookup()
    from mpmlc.library.reader import read_library_decl

    local = Sink()
    decl = read_library_decl(path, local)
    if decl is None or local.diagnostics:  # the full load reports them
        return Lookup()
    keyed = _key(path, decl)
    if keyed is None:
        return Lookup()
    key, files = keyed
    from mpmlc import __version__

    name = hashlib.sha256(f"{__version__}\n{_PACKAGE}\n{files[0]}".encode(
        "utf-8", "surrogateescape")).hexdigest()[:40]
    entry = folder / f"library-{name}.bin"
    library = _read(entry, key, decl)
    return Lookup(library, None if library is not None else entry, key, files)


def _read(entry: Path, key: str, decl: LibraryDecl) -> Library | None:
    from mpmlc.library.cache_codec import BadEntry, read_entry
    from mpmlc.library.types import Library, Skeleton, motion_data

    try:
        data = _regular_bytes(entry)
    except (OSError, ValueError):
        return None
    if data is None:
        return None
    try:
        skeleton, tracks = read_entry(data, key)
        if not isinstance(skeleton, Skeleton) or not isinstance(tracks, dict):
            return None
        return Library(decl, skeleton, {m.name: motion_data(m, tracks) for m in decl.motions})
    except (BadEntry, ValueError, TypeError, KeyError):
        return None


def store(found: Lookup, library: Library) -> None:
    """Write the loaded library's entry (skipped when it cannot be cached exactly)."""
    from mpmlc.atomic import write_all
    from mpmlc.library.cache_codec import Uncacheable, entry_bytes

    if found.entry is None or library.skeleton.avatar is not None or \
            not all(_self_contained(f) for f in found.files):
        return
    tracks = {(m.name, s.name): t for m in library.motions.values()
              for s, t in zip(m.decl.samples, m.tracks, strict=True)}
    try:
        data = entry_bytes(found.key, (library.skeleton, tracks))
    except Uncacheable:
        return
    try:
        found.entry.parent.mkdir(parents=True, exist_ok=True)
        write_all([(found.entry, data)])
    except OSError:
        pass


def _self_contained(file: Path) -> bool:
    """Whether a library file reads no other file: BVH, and glTF whose buffers are all
    in the file (GLB chunk or data: URI)."""
    if file.suffix.lower() not in (".gltf", ".glb", ".vrm"):
        return True
    try:
        data = _regular_bytes(file)
        if data is None:
            return False
        if data[:4] == b"glTF":
            size = int.from_bytes(data[12:16], "little")
            data = data[20:20 + size]
        raw = json.loads(data.decode("utf-8-sig"))
        buffers = raw.get("buffers", [])
        return all(not isinstance(b, dict) or b.get("uri") is None
                   or str(b["uri"]).startswith("data:") for b in buffers)
    except (OSError, ValueError, AttributeError, TypeError):
        return False


def _regular_bytes(path: Path) -> bytes | None:
    """The bytes of a regular file within the readers' size limit, else None."""
    info = path.stat()
    if not stat.S_ISREG(info.st_mode) or info.st_size > _LIMIT:
        return None
    return path.read_bytes()
