"""The preview server serves the page, its static files and the current bake, and nothing
else of the disk; it binds 127.0.0.1; the CLI starts and stops it cleanly."""

from __future__ import annotations

import http.client
import json
import os
import re
import signal
import subprocess
import sys
from collections.abc import Iterator
from pathlib import Path

import pytest
from preview_support import ROOT, SAMPLES, serving, wait_for

from mpmlc.preview import PreviewOptions, PreviewServer, Session
from mpmlc.preview.server import STATIC

PACKAGE = ROOT / "mpmlc" / "preview"


def get(port: int, path: str, host: str | None = None,
        method: str = "GET", body: bytes | None = None,
        headers: dict[str, str] | None = None) -> tuple[int, dict[str, str], bytes]:
    """One raw request: the path goes on the wire exactly as given (no normalising)."""
    connection = http.client.HTTPConnection("127.0.0.1", port, timeout=10)
    try:
        connection.putrequest(method, path, skip_host=True, skip_accept_encoding=True)
        connection.putheader("Host", host or f"127.0.0.1:{port}")
        for name, value in (headers or {}).items():
            connection.putheader(name, value)
        if body is not None:
            connection.putheader("Content-Length", str(len(body)))
        connection.endheaders(body)
        response = connection.getresponse()
        return response.status, dict(response.getheaders()), response.read()
    finally:
        connection.close()


@pytest.fixture(scope="module")
def server() -> Iterator[PreviewServer]:
    with serving(SAMPLES / "interruption.mpml") as running:
        wait_for(lambda: running.session.serial >= 1, what="the first bake")
        yield running


def test_binds_localhost_by_default(server: PreviewServer) -> None:
    assert server.socket.getsockname()[0] == "127.0.0.1"


def test_page_and_static_files(server: PreviewServer) -> None:
    status, headers, body = get(server.port, "/")
    assert status == 200 and headers["Content-Type"].startswith("text/html")
    assert b'<script type="importmap">' in body
    policy = headers["Content-Security-Policy"]
    assert "default-src 'self'" in policy and "script-src 'self' 'sha256-" in policy
    status, headers, body = get(server.port, "/static/vendor/three/three.module.js")
    assert status == 200 and headers["Content-Type"].startswith("text/javascript")
    assert body == (STATIC / "vendor/three/three.module.js").read_bytes()


@pytest.mark.parametrize("path", [
    "/static/../rebake.py",
    "/static/%2e%2e/rebake.py",
    "/static/%2E%2E%2Fsession.py",
    "/static/..%2fserver.py",
    "/static/vendor/three/../../../server.py",
    "/static/vendor/%2e%2e/%2e%2e/__init__.py",
    "/%2e%2e/%2e%2e/%2e%2e/pyproject.toml",
    "/../../../pyproject.toml",
    "/static/%252e%252e/rebake.py",
    "//etc/passwd",
    "/etc/passwd",
    "/static//etc/passwd",
    "/static/%2fetc%2fpasswd",
    "/static/" + str(ROOT / "pyproject.toml"),
    "/static/" + str(PACKAGE / "rebake.py"),
    "/static/%00index.html",
    "/static/index.html%00.js",
    "/static/\\..\\rebake.py",
    "/static/vendor/three/",
    "/static/vendor/three",
    "/static/",
    "/static",
    "/bake/",
    "/bake/1/",
    "/bake/1/../../rebake.py",
    "/bake/1/%2e%2e/trace.json",
    "/bake/999/scene.glb",
    "/bake/1/other.bin",
    "/api/",
    "/events/../../rebake.py",
])
def test_nothing_else_of_the_disk(server: PreviewServer, path: str) -> None:
    status, _, body = get(server.port, path)
    assert status == 404, (path, status)
    assert b"import " not in body and b"root:" not in body and b"[project]" not in body


def test_absolute_form_request_target(server: PreviewServer) -> None:
    status, _, _ = get(server.port, f"http://127.0.0.1:{server.port}/static/../rebake.py")
    assert status == 404


def test_a_symlink_out_of_the_static_folder_is_404(tmp_path: Path) -> None:
    outside = tmp_path / "outside"
    outside.mkdir()
    (outside / "secret.txt").write_text("secret\n")
    static = tmp_path / "static"
    static.mkdir()
    (static / "index.html").write_text("<!doctype html><title>t</title>\n")
    (static / "app.js").write_text("// app\n")
    (static / "link.js").symlink_to(outside / "secret.txt")
    (static / "linked").symlink_to(outside, target_is_directory=True)
    session = Session(PreviewOptions(SAMPLES / "interruption.mpml"))  # never started
    server = PreviewServer(("127.0.0.1", 0), session, static)
    import threading

    thread = threading.Thread(target=server.serve_forever, daemon=True)
    thread.start()
    try:
        assert get(server.port, "/static/app.js")[0] == 200
        for path in ("/static/link.js", "/static/linked/secret.txt", "/static/linked/",
                     "/static/linked"):
            status, _, body = get(server.port, path)
            assert status == 404 and b"secret" not in body, path
    finally:
        server.shutdown()
        server.server_close()
        thread.join(timeout=5)


def test_another_host_header_is_refused(server: PreviewServer) -> None:
    """A page elsewhere that rebinds its name to 127.0.0.1 sends its own Host."""
    assert get(server.port, "/api/state", host=f"evil.example:{server.port}")[0] == 403
    assert get(server.port, "/api/state", host=f"localhost:{server.port}")[0] == 200


def test_the_current_bake_only(server: PreviewServer) -> None:
    serial = server.session.serial
    status, headers, body = get(server.port, f"/bake/{serial}/scene.glb")
    assert status == 200 and body[:4] == b"glTF"
    assert headers["Content-Type"] == "model/gltf-binary"
    trace = json.loads(get(server.port, f"/bake/{serial}/trace.json")[2])
    assert trace["entities"] == ["yuki", "ken"]
    assert get(server.port, f"/bake/{serial}/captions.vtt")[2].startswith(b"WEBVTT")
    assert get(server.port, f"/bake/{serial + 1}/scene.glb")[0] == 404


@pytest.mark.parametrize(("content_type", "body", "status"), [
    ("text/plain", b'{"events": []}', 415),  # what a cross-site form could send
    ("application/x-www-form-urlencoded", b"events=x", 415),
    ("application/json", b"{not json", 400),
    ("application/json", b'{"events": [["user_waves", -1]]}', 400),
    ("application/json", b'{"events": [["user_waves", "NaN"]]}', 400),
    ("application/json", b'{"events": [["", 1]]}', 400),
    ("application/json", b'{"events": "user_waves@1"}', 400),
    ("application/json", b'[1, 2]', 400),
    ("application/json", b'{"events": [["x", 1]]}' + b" " * 70000, 400),
])
def test_bad_posts(server: PreviewServer, content_type: str, body: bytes, status: int) -> None:
    before = server.session.outcomes
    got = get(server.port, "/api/events", method="POST", body=body,
              headers={"Content-Type": content_type})[0]
    assert got == status
    assert server.session.outcomes == before and server.session.page_events == ()


def test_state_lists_the_perceptions(server: PreviewServer) -> None:
    state = json.loads(get(server.port, "/api/state")[2])
    assert state["ok"] is True and state["perceptions"] == ["ken_calls", "user_waves"]
    assert state["diagnostics"] == []
    simulated = subprocess.run([sys.executable, "-m", "mpmlc", "simulate",
                                str(SAMPLES / "interruption.mpml"), "--format", "json"],
                               check=True, capture_output=True, text=True, timeout=60)
    assert state["duration"] == pytest.approx(json.loads(simulated.stdout)["duration"], abs=1e-6)


@pytest.mark.slow  # a real process
def test_cli_serves_on_localhost_and_stops_on_sigterm(tmp_path: Path) -> None:
    before = set(Path(os.environ.get("TMPDIR", "/tmp")).glob("mpmlc-preview-*"))
    process = subprocess.Popen(
        [sys.executable, "-m", "mpmlc", "preview", str(SAMPLES / "minimal_published.mpml"),
         "--port", "0"], stderr=subprocess.PIPE, text=True, cwd=tmp_path)
    try:
        assert process.stderr is not None
        line = process.stderr.readline()
        match = re.search(r"http://127\.0\.0\.1:(\d+)/", line)
        assert match, line
        port = int(match.group(1))
        state = wait_for(lambda: json.loads(get(port, "/api/state")[2])["ok"] and True,
                         what="the CLI's first bake")
        assert state
        assert "bake 1 in" in process.stderr.readline()
        process.send_signal(signal.SIGTERM)
        assert process.wait(timeout=10) == 0
        assert "preview stopped" in process.stderr.read()
    finally:
        if process.poll() is None:
            process.kill()
            process.wait()
        assert process.stderr is not None
        process.stderr.close()
    assert set(Path(os.environ.get("TMPDIR", "/tmp")).glob("mpmlc-preview-*")) <= before
    assert list(tmp_path.iterdir()) == []  # nothing written beside the caller


@pytest.mark.slow  # a real process
def test_cli_warns_off_localhost() -> None:
    process = subprocess.Popen(
        [sys.executable, "-m", "mpmlc", "preview", str(SAMPLES / "minimal_published.mpml"),
         "--host", "127.0.0.2", "--port", "0"], stderr=subprocess.PIPE, text=True)
    try:
        assert process.stderr is not None
        warning = process.stderr.readline()
        assert warning.startswith("warning: --host 127.0.0.2 shows the preview")
        assert "http://127.0.0.2:" in process.stderr.readline()
    finally:
        process.send_signal(signal.SIGTERM)
        process.wait(timeout=10)
        assert process.stderr is not None
        process.stderr.close()


@pytest.mark.slow  # a real process
def test_cli_refuses_a_bad_event() -> None:
    result = subprocess.run(
        [sys.executable, "-m", "mpmlc", "preview", str(SAMPLES / "interruption.mpml"),
         "--event", "user_waves"], check=False, capture_output=True, text=True, timeout=30)
    assert result.returncode == 2 and "NAME@SECONDS" in result.stderr


@pytest.mark.slow  # a real process
def test_cli_says_when_the_port_is_taken() -> None:
    import socket

    with socket.socket() as taken:
        taken.bind(("127.0.0.1", 0))
        taken.listen()
        port = taken.getsockname()[1]
        result = subprocess.run(
            [sys.executable, "-m", "mpmlc", "preview", str(SAMPLES / "interruption.mpml"),
             "--port", str(port)], check=False, capture_output=True, text=True, timeout=30)
    assert result.returncode == 2
    assert result.stderr.startswith(f"mpmlc: cannot listen on 127.0.0.1:{port}: ")
    assert "Traceback" not in result.stderr


def test_head_of_the_event_stream_does_not_hang(server: PreviewServer) -> None:
    status, headers, body = get(server.port, "/events", method="HEAD")
    assert status == 200 and headers["Content-Type"].startswith("text/event-stream")
    assert body == b""
