"""The preview's HTTP server: the page, its static files and the current bake, nothing else.

Routes (everything else is 404, and no folder is ever listed):

    GET  /                       the page (static/index.html)
    GET  /static/<file>          a file of the static folder, from a list made at start-up
    GET  /api/state              the session's state as JSON (session.py)
    GET  /events                 server-sent events: the state, each time it changes
    GET  /bake/<serial>/<name>   scene.glb, trace.json, captions.vtt, audio.wav of the
                                 current good bake (an older serial is 404)
    POST /api/events             the page's outside events, {"events": [[name, s], ...]}

Static files are looked up by exact name in a table of the regular files found under the
folder when the server starts (symlinks are left out), so no spelling of a path (``..``,
``%2e%2e``, an absolute path, a symlink) can reach another file. Requests whose Host header
is not this server's are refused (a web page elsewhere cannot reach it by DNS rebinding),
and POST needs ``Content-Type: application/json`` (which a cross-site form cannot send).
"""

from __future__ import annotations

import base64
import hashlib
import json
import math
import os
import re
import socket
from http import HTTPStatus
from http.server import BaseHTTPRequestHandler, ThreadingHTTPServer
from pathlib import Path
from urllib.parse import unquote, urlsplit

from mpmlc.preview.session import MAX_PAGE_EVENTS, Session

STATIC = Path(__file__).resolve().parent / "static"
MAX_POST_BYTES = 64 * 1024
KEEPALIVE_SECONDS = 15.0

_TYPES = {".html": "text/html; charset=utf-8", ".js": "text/javascript; charset=utf-8",
          ".css": "text/css; charset=utf-8", ".png": "image/png", ".svg": "image/svg+xml",
          ".md": "text/markdown; charset=utf-8", ".glb": "model/gltf-binary",
          ".json": "application/json", ".vtt": "text/vtt; charset=utf-8",
          ".wav": "audio/wav"}
_BAKE_PATH = re.compile(r"/bake/([0-9]{1,9})/(scene\.glb|trace\.json|captions\.vtt|audio\.wav)")


def static_table(folder: Path) -> dict[str, Path]:
    """URL path ('/static/...') -> file, for every regular file under ``folder``; symlinks
    (to files or folders) are not followed, so nothing outside can be listed here."""
    table: dict[str, Path] = {}
    root = folder.resolve()
    for current, dirs, files in os.walk(root, followlinks=False):
        here = Path(current)
        dirs[:] = [d for d in dirs if not (here / d).is_symlink()]
        for name in files:
            path = here / name
            if path.is_symlink() or not path.is_file():
                continue
            table["/static/" + path.relative_to(root).as_posix()] = path
    return table


def _inline_script_hashes(html: str) -> list[str]:
    """CSP hashes of the page's inline scripts (its import map): every other script must
    come from this server."""
    hashes = []
    for body in re.findall(r"<script[^>]*>(.*?)</script>", html, flags=re.DOTALL):
        if body.strip():
            digest = hashlib.sha256(body.encode("utf-8")).digest()
            hashes.append("'sha256-" + base64.b64encode(digest).decode("ascii") + "'")
    return hashes


class PreviewServer(ThreadingHTTPServer):
    daemon_threads = True

    def __init__(self, address: tuple[str, int], session: Session,
                 static: Path = STATIC, check_host: bool = True) -> None:
        if ":" in address[0]:  # an IPv6 address such as ::1
            self.address_family = socket.AF_INET6
        super().__init__(address, PreviewHandler)
        self.session = session
        self.static = static_table(static)
        self.check_host = check_host
        page = self.static.get("/static/index.html")
        html = page.read_text(encoding="utf-8") if page else ""
        self.csp = ("default-src 'self'; script-src 'self' " + " ".join(
            _inline_script_hashes(html)) + "; style-src 'self'; img-src 'self' data: blob:; "
            "media-src 'self' blob:; connect-src 'self' blob: data:; object-src 'none'; "
            "base-uri 'none'; form-action 'none'; frame-ancestors 'none'")

    @property
    def port(self) -> int:
        return int(self.server_address[1])

    def host_allowed(self, header: str | None) -> bool:
        if not self.check_host:
            return True
        return header in {f"127.0.0.1:{self.port}", f"localhost:{self.port}",
                          f"[::1]:{self.port}"}


class PreviewHandler(BaseHTTPRequestHandler):
    server: PreviewServer
    server_version = "mpmlc-preview"
    sys_version = ""

    def log_message(self, format: str, *args: object) -> None:
        """Quiet: cli.py prints what an author needs (each bake), not each request."""

    def _send(self, status: int, body: bytes, content_type: str,
              cache: str = "no-store") -> None:
        self.send_response(status)
        self.send_header("Content-Type", content_type)
        self.send_header("Content-Length", str(len(body)))
        self.send_header("Cache-Control", cache)
        self.send_header("X-Content-Type-Options", "nosniff")
        self.send_header("Content-Security-Policy", self.server.csp)
        self.send_header("Referrer-Policy", "no-referrer")
        self.end_headers()
        if self.command != "HEAD":
            self.wfile.write(body)

    def _error(self, status: HTTPStatus) -> None:
        self._send(status, f"{status.value} {status.phrase}\n".encode(),
                   "text/plain; charset=utf-8")

    def _path(self) -> str | None:
        """The request's path, percent-decoded once; None when the Host is not ours."""
        if not self.server.host_allowed(self.headers.get("Host")):
            self._error(HTTPStatus.FORBIDDEN)
            return None
        return unquote(urlsplit(self.path).path, errors="strict")

    def do_HEAD(self) -> None:
        self.do_GET()

    def do_GET(self) -> None:
        try:
            path = self._path()
        except UnicodeDecodeError:
            return self._error(HTTPStatus.NOT_FOUND)
        if path is None:
            return
        session = self.server.session
        if path in ("/", "/index.html"):
            path = "/static/index.html"
        if path == "/api/state":
            return self._send(HTTPStatus.OK, session.state_bytes(), _TYPES[".json"])
        if path == "/events":
            return self._stream()
        match = _BAKE_PATH.fullmatch(path)
        if match:
            return self._bake_file(int(match.group(1)), match.group(2))
        file = self.server.static.get(path)
        if file is None:
            return self._error(HTTPStatus.NOT_FOUND)
        try:
            body = file.read_bytes()
        except OSError:
            return self._error(HTTPStatus.NOT_FOUND)
        self._send(HTTPStatus.OK, body, _TYPES.get(file.suffix, "text/plain; charset=utf-8"),
                   "no-cache")

    def _bake_file(self, serial: int, name: str) -> None:
        current, baked = self.server.session.current()
        if baked is None or serial != current:
            return self._error(HTTPStatus.NOT_FOUND)
        body = {"scene.glb": baked.glb, "trace.json": baked.trace,
                "captions.vtt": baked.captions, "audio.wav": baked.audio}[name]
        if body is None:
            return self._error(HTTPStatus.NOT_FOUND)
        self._send(HTTPStatus.OK, body, _TYPES[Path(name).suffix], "private, max-age=3600")

    def _stream(self) -> None:
        """Server-sent events: the state now, then at each change; a comment line every
        15 s keeps proxies and the browser from closing an idle stream."""
        session = self.server.session
        self.send_response(HTTPStatus.OK)
        self.send_header("Content-Type", "text/event-stream; charset=utf-8")
        self.send_header("Cache-Control", "no-store")
        self.send_header("X-Content-Type-Options", "nosniff")
        self.end_headers()
        if self.command == "HEAD":
            return
        seen = -1
        try:
            while not session.closed:
                if seen != session.version:
                    seen = session.version
                    self.wfile.write(b"event: state\ndata: " + session.state_bytes() + b"\n\n")
                else:
                    self.wfile.write(b": keepalive\n\n")
                self.wfile.flush()
                session.wait_for_version(seen, KEEPALIVE_SECONDS)
        except (BrokenPipeError, ConnectionResetError, TimeoutError):
            pass  # the page went away

    def do_POST(self) -> None:
        try:
            path = self._path()
        except UnicodeDecodeError:
            return self._error(HTTPStatus.NOT_FOUND)
        if path is None:
            return
        if path != "/api/events":
            return self._error(HTTPStatus.NOT_FOUND)
        if self.headers.get_content_type() != "application/json":
            return self._error(HTTPStatus.UNSUPPORTED_MEDIA_TYPE)
        try:
            length = int(self.headers.get("Content-Length", "-1"))
        except ValueError:
            length = -1
        if not 0 <= length <= MAX_POST_BYTES:
            return self._error(HTTPStatus.BAD_REQUEST)
        events = parse_page_events(self.rfile.read(length))
        if events is None:
            return self._error(HTTPStatus.BAD_REQUEST)
        self.server.session.set_page_events(events)
        self._send(HTTPStatus.ACCEPTED, self.server.session.state_bytes(), _TYPES[".json"])


def parse_page_events(body: bytes) -> tuple[tuple[str, float], ...] | None:
    """``{"events": [[name, seconds], ...]}`` -> events, or None when malformed.

    >>> parse_page_events(b'{"events": [["wave_seen", 2.5]]}')
    (('wave_seen', 2.5),)
    >>> parse_page_events(b'{"events": [["x", -1]]}') is None
    True
    """
    try:
        data = json.loads(body.decode("utf-8"))
    except (UnicodeDecodeError, ValueError):
        return None
    rows = data.get("events") if isinstance(data, dict) else None
    if not isinstance(rows, list) or len(rows) > MAX_PAGE_EVENTS:
        return None
    events = []
    for row in rows:
        if not (isinstance(row, list) and len(row) == 2 and isinstance(row[0], str)
                and 0 < len(row[0]) <= 200 and isinstance(row[1], (int, float))
                and not isinstance(row[1], bool) and math.isfinite(row[1]) and row[1] >= 0):
            return None
        events.append((row[0], float(row[1])))
    return tuple(events)
