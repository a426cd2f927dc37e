"""The state of one preview: the last good bake, the last outcome, the page's events.

One worker thread bakes; a save (from the watcher) or a perception button (from the page)
only asks for a bake, so requests that arrive during a bake fold into one more bake.
The start of a bake and its outcome bump ``version`` and wake the server-sent-event
streams (so the page says "baking" as soon as a save is seen); every outcome bumps
``outcomes``; only a good bake bumps ``serial`` and replaces the bytes the page plays.
"""

from __future__ import annotations

import json
import tempfile
import threading
from pathlib import Path
from typing import Any

from mpmlc.preview.rebake import Baked, Outcome, PreviewOptions, rebake
from mpmlc.preview.watcher import Watcher

MAX_PAGE_EVENTS = 100


class Session:
    def __init__(self, options: PreviewOptions, poll_seconds: float = 0.2) -> None:
        self.options = options
        self._changed = threading.Condition()
        self._pending = True  # the first bake
        self._closed = False
        self._busy = False
        self.version = 0
        self.outcomes = 0
        self.serial = 0
        self.baked: Baked | None = None
        self.outcome: Outcome | None = None
        self.page_events: tuple[tuple[str, float], ...] = ()
        self._watched: frozenset[Path] = frozenset({options.document.resolve()})
        self._workdir: tempfile.TemporaryDirectory[str] | None = None  # made by start()
        self.watcher = Watcher(self.request_bake, poll_seconds)
        from mpmlc.batch import LibraryCache

        self._libraries = LibraryCache()  # one load while its files are unchanged
        self._worker = threading.Thread(target=self._run, name="mpmlc-preview-bake",
                                        daemon=True)
        self.on_outcome: Any = None  # cli.py's reporter: called with (session, outcome)

    def start(self) -> None:
        self._workdir = tempfile.TemporaryDirectory(prefix="mpmlc-preview-")
        self.watcher.watch(self._watched)
        self.watcher.start()
        self._worker.start()

    def close(self) -> None:
        with self._changed:
            self._closed = True
            self._changed.notify_all()
        self.watcher.stop()
        if self._worker.is_alive():
            self._worker.join(timeout=10.0)
        if self._workdir is not None:
            self._workdir.cleanup()

    def request_bake(self) -> None:
        with self._changed:
            self._pending = True
            self._changed.notify_all()

    def set_page_events(self, events: tuple[tuple[str, float], ...]) -> None:
        with self._changed:
            self.page_events = events
            self._pending = True
            self._changed.notify_all()

    def wait_for_version(self, seen: int, timeout: float) -> int:
        """Block until ``version`` differs from ``seen`` (or the timeout, or close)."""
        with self._changed:
            self._changed.wait_for(lambda: self.version != seen or self._closed, timeout)
            return self.version

    def current(self) -> tuple[int, Baked | None]:
        """The serial and bytes of the last good bake, read together."""
        with self._changed:
            return self.serial, self.baked

    @property
    def closed(self) -> bool:
        return self._closed

    def _run(self) -> None:
        while True:
            with self._changed:
                self._changed.wait_for(lambda: self._pending or self._closed)
                if self._closed:
                    return
                self._pending = False
                self._busy = True
                self.version += 1
                self._changed.notify_all()
                events = self.page_events
            stamps = self.watcher.snapshot(self._watched)
            try:
                assert self._workdir is not None
                outcome = rebake(self.options, events, Path(self._workdir.name),
                                 self._libraries)
            except Exception as exc:  # a bug in mpmlc: report it and keep serving
                outcome = Outcome(None, (), f"mpmlc: internal error ({type(exc).__name__}) "
                                  "while baking; run `mpmlc bake --debug` for the traceback\n",
                                  (), self._watched, 0.0)
            # keep watching what the last good bake read: a broken library still matters
            watched = outcome.watched if outcome.baked else outcome.watched | self._watched
            self.watcher.watch(watched, stamps)
            with self._changed:
                self._watched = watched
                self.outcome = outcome
                if outcome.baked is not None:
                    self.baked = outcome.baked
                    self.serial += 1
                self.outcomes += 1
                self.version += 1
                self._busy = False
                self._changed.notify_all()
            if self.on_outcome is not None:
                self.on_outcome(self, outcome)

    def state(self) -> dict[str, Any]:
        """What the page reads (GET /api/state and every server-sent event)."""
        with self._changed:
            outcome, baked = self.outcome, self.baked
            state: dict[str, Any] = {
                "version": self.version, "outcomes": self.outcomes, "serial": self.serial,
                "document": self.options.document.name,
                "baking": self._pending or self._busy,
                "ok": outcome is not None and outcome.baked is not None,
                "bakeSeconds": round(outcome.seconds, 4) if outcome else None,
                "diagnostics": list(outcome.diagnostics) if outcome else [],
                "diagnosticsText": outcome.diagnostics_text if outcome else "",
                "perceptions": list(outcome.perceptions) if outcome else [],
                "commandEvents": [list(e) for e in self.options.events],
                "pageEvents": [list(e) for e in self.page_events],
                "duration": baked.duration if baked else None,
                "audio": bool(baked and baked.audio),
            }
        return state

    def state_bytes(self) -> bytes:
        return json.dumps(self.state(), ensure_ascii=False).encode("utf-8")
