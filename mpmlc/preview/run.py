"""`mpmlc preview`'s foreground loop: start the server, report each bake, serve until
Ctrl-C or SIGTERM. cli.py parses the options; this module prints through `say`."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from mpmlc.preview import PreviewOptions, start_preview


def serve(options: PreviewOptions, host: str, port: int, open_browser: bool,
          say: Callable[[str], None]) -> int:
    """Serve the preview of `options` on host:port until interrupted; the exit status
    (2 when the port cannot be taken)."""
    if host != "127.0.0.1":
        say(f"warning: --host {host} shows the preview, and the document, to other "
            "machines that can reach this address\n")
    try:
        server = start_preview(options, host, port)
    except OSError as exc:
        say(f"mpmlc: cannot listen on {host}:{port}: {exc.strerror or exc}\n")
        return 2

    def report(session: Any, outcome: Any) -> None:
        state = (f"bake {session.serial} in {outcome.seconds:.2f} s" if outcome.baked
                 else "errors: the page keeps the last good bake")
        say(f"{outcome.diagnostics_text}{options.document}: {state}\n")
    server.session.on_outcome = report
    shown_host = f"[{host}]" if ":" in host else host
    url = f"http://{shown_host}:{server.port}/"
    say(f"mpmlc preview: {url} (Ctrl-C to stop)\n")
    if open_browser:
        import webbrowser

        webbrowser.open(url)
    try:
        server.serve_forever(poll_interval=0.2)
    except KeyboardInterrupt:
        say("mpmlc: preview stopped\n")
    finally:
        server.server_close()
        server.session.close()
    return 0
