"""`mpmlc preview`: a local page that plays the bake and re-bakes on every save.

    watcher (polls the document, libraries, footage) --> session (one bake worker,
    the last good bake in memory) --> server (the page, its static files, the bake,
    server-sent events) --> static/ (three.js page: view, captions, timeline strip)

Modules: `rebake` (one bake through the pipeline API), `watcher`, `session`, `server`.
Nothing here prints: cli.py reports each bake and the address.
"""

from __future__ import annotations

from mpmlc.preview.rebake import Outcome, PreviewOptions
from mpmlc.preview.server import STATIC, PreviewServer
from mpmlc.preview.session import Session

LOCALHOST = "127.0.0.1"

__all__ = ["LOCALHOST", "Outcome", "PreviewOptions", "PreviewServer", "Session",
           "start_preview"]


def start_preview(options: PreviewOptions, host: str = LOCALHOST, port: int = 0,
                  poll_seconds: float = 0.2) -> PreviewServer:
    """Bind the server (port 0: a free one), start the watcher and the first bake.

    The caller runs ``server.serve_forever()`` (in a thread, in tests) and, at the end,
    ``server.shutdown()``, ``server.server_close()`` and ``server.session.close()``.
    Raises OSError when the address cannot be bound.
    """
    session = Session(options, poll_seconds)
    server = PreviewServer((host, port), session, STATIC,
                           check_host=host in (LOCALHOST, "localhost", "::1"))
    session.start()
    return server
