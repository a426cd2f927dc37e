"""Atomic output: each file appears whole or not at all (cli.md). The one writer of
files: bake's outputs and `validate --fix-typography`'s rewrite.

Every output is first written to a temporary file in its own folder (so `os.replace` is
a rename on one file system), flushed and synced; only when all of them are complete are
they moved into place. On any error, Ctrl-C or SIGTERM (which the CLI turns into
KeyboardInterrupt) every temporary file is removed and existing outputs are untouched.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path


def _mode() -> int:
    """The permissions a plain ``open(path, "w")`` would give (0666 minus the umask)."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


def _existing_mode(path: Path) -> int:
    """The permission bits of the file at ``path``, or a new file's when it is gone."""
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        return _mode()


def _temporary(path: Path) -> Path:
    """A fresh hidden name beside ``path`` (created with O_EXCL by the caller)."""
    folder = path.parent if str(path.parent) else Path(".")
    return folder / f".{path.name}.{os.urandom(6).hex()}.part"  # secrets.token_hex's


@contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold Ctrl-C and SIGTERM while the outputs are renamed into place, so a signal
    cannot leave some outputs new and others old; it is delivered right after."""
    import signal  # here, not at the top: a simulate or validate writes nothing

    mask = getattr(signal, "pthread_sigmask", None)
    if mask is None:
        yield
        return
    old = mask(signal.SIG_BLOCK, {signal.SIGINT, signal.SIGTERM})
    try:
        yield
    finally:
        mask(signal.SIG_SETMASK, old)


def terminate_as_interrupt() -> None:
    """SIGTERM unwinds like Ctrl-C, so atomic writers remove their temporary files (the
    CLI installs this before it bakes or serves)."""
    import signal

    def handler(signum: int, frame: object) -> None:
        raise KeyboardInterrupt
    signal.signal(signal.SIGTERM, handler)


def write_all(files: list[tuple[Path, bytes]], keep_mode: bool = False) -> None:
    """Write every ``(path, data)`` atomically; raises OSError with nothing left behind.

    A new file gets the permissions ``open(path, "w")`` would give; with `keep_mode`, a
    file that exists keeps its own (a rewrite in place)."""
    staged: list[tuple[str, Path]] = []
    target = files[0][0] if files else Path(".")
    try:
        for path, data in files:
            target = path
            temp = str(_temporary(path))
            staged.append((temp, path))  # before it exists: an interrupt cannot leak it
            fd = os.open(temp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
            with os.fdopen(fd, "wb") as handle:
                handle.write(data)
                handle.flush()
                os.fsync(handle.fileno())
            os.chmod(temp, _existing_mode(path) if keep_mode else _mode())
        with _signals_deferred():
            while staged:
                temp, path = staged[0]
                target = path
                os.replace(temp, path)
                staged.pop(0)
    except OSError as exc:  # name the output, not its temporary file
        raise OSError(exc.errno, exc.strerror or str(exc), str(target)) from exc
    finally:
        for temp, _ in staged:
            with contextlib.suppress(OSError):  # never created, or already renamed
                os.unlink(temp)
