"""Notice when a watched file changes, by polling its modification time and size.

Polling, not inotify or a library: a preview watches a handful of files (the document, a
library, its skeleton and footage), so a stat of each every 0.2 s costs microseconds,
needs no dependency, and behaves the same on every OS, on network folders and in
containers, where change notifications are missing or unreliable. 0.2 s is small
beside the bake itself (0.2 to 0.5 s for the samples).
"""

from __future__ import annotations

import os
import threading
from collections.abc import Callable, Iterable
from pathlib import Path

POLL_SECONDS = 0.2

Stamp = tuple[int, int, int] | None  # (mtime_ns, size, inode); None: missing


def stamp(path: Path) -> Stamp:
    """What a change to ``path`` changes: an editor's save in place (mtime, size) or by
    rename (inode)."""
    try:
        info = os.stat(path)
    except OSError:
        return None
    return (info.st_mtime_ns, info.st_size, info.st_ino)


class Watcher:
    """A daemon thread that calls ``on_change`` when any watched file's stamp moves."""

    def __init__(self, on_change: Callable[[], None], interval: float = POLL_SECONDS) -> None:
        self._on_change = on_change
        self._interval = interval
        self._lock = threading.Lock()
        self._stamps: dict[Path, Stamp] = {}
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, name="mpmlc-preview-watch",
                                        daemon=True)

    def watch(self, paths: Iterable[Path], stamps: dict[Path, Stamp] | None = None) -> None:
        """Watch exactly ``paths`` from now on. ``stamps`` are the ones taken before the
        bake that read them, so a save during the bake is not missed."""
        with self._lock:
            self._stamps = {p: (stamps[p] if stamps and p in stamps else stamp(p))
                            for p in paths}

    def snapshot(self, paths: Iterable[Path]) -> dict[Path, Stamp]:
        return {p: stamp(p) for p in paths}

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        if self._thread.is_alive():
            self._thread.join(timeout=2.0)

    def changed(self) -> bool:
        """True (and the new stamps kept) when a watched file moved since the last look."""
        with self._lock:
            fresh = {p: stamp(p) for p in self._stamps}
            moved = fresh != self._stamps
            self._stamps = fresh
        return moved

    def _run(self) -> None:
        while not self._stop.wait(self._interval):
            if self.changed():
                self._on_change()
