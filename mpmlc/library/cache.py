"""A cache of loaded libraries on disk, so that a run does not read and resample the
footage again when nothing changed (docs/performance.md, "The fixed cost, round three").

Where: ``$XDG_CACHE_HOME/mpmlc`` (default ``~/.cache/mpmlc``), one entry per library
file (its resolved path), mpmlc version and installation; ``MPMLC_CACHE=off`` (or 0, no,
false) turns the cache off.
An entry holds the skeleton and every sample's track (cache_codec.py: JSON and raw
arrays, never pickle) under a key that is the SHA-256 of mpmlc's version, its own
modules' sizes and times, the library's path and the content of the library file and
of every file it names (`fitting.library_files`), and a seal: that stamp of the code and
each file's size, modification and change times, inode and device, recorded only when
every file was last changed 3 s or more before (`_settled`). While the seal holds, the
entry is taken without reading or hashing the files, as git and make trust a file's
times (a change of content sets its change time, which no tool can set back); when it
does not, the content key decides and a hit by content is sealed anew. Only a library
that loaded with no diagnostic at all is written, and only when its glTF files hold all
their buffers (no external .bin the key would miss); the declaration is read afresh
each time (it is cheap, and its spans are the file's). A missing, stale, corrupt,
truncated or foreign entry is loaded afresh and rewritten, atomically (mpmlc/atomic.py);
a cache that cannot be written is skipped in silence: it only ever saves time.
"""

from __future__ import annotations

import json
import os
import stat
import time
import zlib
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mpmlc.diagnostics import Sink
from mpmlc.records import dataclass

if TYPE_CHECKING:
    from collections.abc import Callable

    from mpmlc.library.decl import LibraryDecl
    from mpmlc.library.types import Library

_OFF = ("off", "0", "no", "false")
_LIMIT = 512 * 1024 * 1024  # the footage readers' own limit (gltf_footage.MAX_BYTES)
_PACKAGE = Path(__file__).resolve().parents[1]
_SETTLED_NS = 3_000_000_000  # 3 s: coarser than any file system's times (FAT's are 2 s)


@dataclass(frozen=True)
class Lookup:
    """What a lookup found: the library on a hit; else where to store it and under
    which key (None when the cache is off or the library cannot be keyed)."""

    library: Library | None = None
    entry: Path | None = None
    key: str = ""
    files: tuple[Path, ...] = ()
    seal: list[Any] | None = None  # what the entry records when it is written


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


def _code_stamp() -> str:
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
    return "\n".join(parts)


def _key(files: tuple[Path, ...], code: str) -> str | None:
    """The content key of a library's files, or None if one of them cannot be read (the
    full load reports it)."""
    import hashlib  # only here: OpenSSL's binding takes 3 to 4 ms to import

    digest = hashlib.sha256(code.encode("utf-8"))
    try:
        for file in files:
            data = _regular_bytes(file)
            if data is None:  # a pipe would block, a device never end: the loader says so
                return None
            digest.update(f"\n{file}\n{len(data)}\n".encode("utf-8", "surrogateescape"))
            digest.update(data)
    except (OSError, ValueError):
        return None
    return digest.hexdigest()


def _stamps(files: tuple[Path, ...]) -> list[list[str | int]] | None:
    """Each file's path, size, modification and change times (ns), inode and device, or
    None if one is not a regular file within the readers' limit (or cannot be read)."""
    stamps: list[list[str | int]] = []
    try:
        for file in files:
            info = file.stat()
            if not _regular_info(info):
                return None
            stamps.append([str(file), info.st_size, info.st_mtime_ns, info.st_ctime_ns,
                           info.st_ino, info.st_dev])
    except (OSError, ValueError):
        return None
    return stamps


def _settled(stamps: list[list[str | int]]) -> bool:
    """Whether every file was last changed long enough ago that a later change must give
    it another change time (git's "racily clean" rule: a file changed again within its
    file system's timestamp granularity could keep both times)."""
    now = time.time_ns()
    return all(now - max(int(s[2]), int(s[3])) >= _SETTLED_NS for s in stamps)


def _name(file: Path) -> str:
    """The entry's file name: one per library file, mpmlc version and installation (two
    that meet on a name only replace each other's entry; the key tells them apart)."""
    from mpmlc import __version__

    text = f"{__version__}\n{_PACKAGE}\n{file}".encode("utf-8", "surrogateescape")
    return f"library-{zlib.crc32(text):08x}{zlib.adler32(text):08x}.bin"


def lookup(path: Path) -> Lookup:
    """The cached library of the file at `path`, or where to store it once loaded.

    An entry whose seal (the code stamp and every file's `_stamps`, recorded when they
    were `_settled`) is today's is taken without reading the files; otherwise the files'
    content key decides, and a hit by content is sealed anew."""
    folder = cache_folder()
    if folder is None:
        return Lookup()
    from mpmlc.library.fitting import library_files
    from mpmlc.library.reader import read_library_decl

    local = Sink()
    decl = read_library_decl(path, local)
    if decl is None or local.diagnostics:  # the full load reports them
        return Lookup()
    files = tuple(dict.fromkeys([path.resolve(), *library_files(decl, unique=True)]))
    stamps = _stamps(files)  # before the content is read: a change after it unseals
    if stamps is None:
        return Lookup()
    code = _code_stamp()
    seal: list[Any] | None = [code, stamps] if _settled(stamps) else None
    keys: list[str | None] = []  # the content key, once it is needed
    sealed: list[str] = []  # the key of an entry taken by its seal

    def content_key() -> str | None:
        if not keys:
            keys.append(_key(files, code))
        return keys[0]

    def accept(header: dict[str, Any]) -> bool:
        if seal is not None and header.get("seal") == seal and type(header["key"]) is str:
            sealed.append(header["key"])
            return True
        key = content_key()
        return key is not None and header.get("key") == key

    entry = folder / _name(files[0])
    library = _read(entry, accept, decl)
    key = content_key() if library is None or keys else None
    if library is None:
        return Lookup(None, entry, key, files, seal) if key is not None else Lookup()
    if key is not None and seal is not None:  # the same content, other stamps: seal it
        store(Lookup(None, entry, key, files, seal), library)
    return Lookup(library, None, key or sealed[0], files, seal)


def _read(entry: Path, accept: Callable[[dict[str, Any]], bool],
          decl: LibraryDecl) -> Library | None:
    from mpmlc.library.cache_codec import BadEntry, read_entry
    from mpmlc.library.types import Library, Skeleton, motion_data

    try:
        data = _regular_buffer(entry)
    except (OSError, ValueError):
        return None
    if data is None:
        return None
    try:
        skeleton, tracks = read_entry(data, accept)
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
        data = entry_bytes(found.key, (library.skeleton, tracks), found.seal)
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


def _regular_info(info: os.stat_result) -> bool:
    """Whether a file's `stat` is a regular file's within the readers' size limit."""
    return stat.S_ISREG(info.st_mode) and info.st_size <= _LIMIT


def _regular(path: Path) -> bool:
    """Whether `path` is a regular file within the readers' size limit."""
    return _regular_info(path.stat())


def _regular_bytes(path: Path) -> bytes | None:
    """The bytes of a regular file within the readers' size limit, else None."""
    return path.read_bytes() if _regular(path) else None


def _regular_buffer(path: Path) -> bytearray | None:
    """`_regular_bytes` read into a bytearray (an entry's arrays are views of it, with no
    second copy)."""
    if not _regular(path):
        return None
    with path.open("rb") as handle:
        buffer = bytearray(os.fstat(handle.fileno()).st_size)
        size = handle.readinto(buffer)
        rest = handle.read()  # nothing, unless the file grew since
    del buffer[size:]
    return buffer + rest if rest else buffer
