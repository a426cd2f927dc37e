"""Helpers for the preview tests: a server on a free port, a headless Chromium, PNG pixels.

The browser is Debian's /usr/bin/chromium driven by /usr/bin/chromedriver through
Selenium, headless with software WebGL (SwiftShader). A missing browser skips the browser
tests, except under MPMLC_E2E_REQUIRED=1 (.ci/run), where it fails them.
"""

from __future__ import annotations

import os
import shutil
import tempfile
import threading
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from mpmlc.preview import PreviewOptions, PreviewServer, start_preview

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = ROOT / "samples" / "presentations"
GIRL = ROOT / "mpmlc" / "resources" / "girl"
CHROMIUM = Path("/usr/bin/chromium")
CHROMEDRIVER = Path("/usr/bin/chromedriver")
REQUIRED = os.environ.get("MPMLC_E2E_REQUIRED") == "1"
CHROME_FLAGS = ("--headless=new", "--no-sandbox", "--use-gl=angle", "--use-angle=swiftshader",
                "--enable-unsafe-swiftshader", "--disable-gpu",
                "--disable-background-networking", "--disable-component-update",
                "--disable-sync", "--no-first-run", "--window-size=960,640",
                "--autoplay-policy=no-user-gesture-required")


def missing(what: str) -> None:
    if REQUIRED:
        pytest.fail(f"{what} (MPMLC_E2E_REQUIRED=1: the browser is required)")
    pytest.skip(what)


@contextmanager
def serving(document: Path, poll: float = 0.05,
            events: tuple[tuple[str, float], ...] = ()) -> Iterator[PreviewServer]:
    """A preview of ``document`` on 127.0.0.1 and a free port, stopped afterwards."""
    server = start_preview(PreviewOptions(document, events=events), port=0, poll_seconds=poll)
    thread = threading.Thread(target=server.serve_forever, kwargs={"poll_interval": 0.05},
                              daemon=True)
    thread.start()
    try:
        yield server
    finally:
        server.shutdown()
        server.server_close()
        server.session.close()
        thread.join(timeout=5)


def wait_for(condition: Callable[[], Any], timeout: float = 20.0, what: str = "") -> Any:
    deadline = time.monotonic() + timeout
    while True:
        value = condition()
        if value:
            return value
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what or condition}")
        time.sleep(0.02)


@contextmanager
def chromium() -> Iterator[Any]:
    """A fresh headless Chromium (its own profile folder, removed afterwards)."""
    try:
        from selenium import webdriver
        from selenium.webdriver.chrome.service import Service
    except ImportError:
        missing("selenium is not installed (pip install '.[test]')")
    if not (CHROMIUM.exists() and CHROMEDRIVER.exists()):
        missing("Debian's chromium and chromium-driver are not installed")
    profile = tempfile.mkdtemp(prefix="mpmlc-chromium-")
    options = webdriver.ChromeOptions()
    options.binary_location = str(CHROMIUM)
    for flag in (*CHROME_FLAGS, f"--user-data-dir={profile}"):
        options.add_argument(flag)
    driver = webdriver.Chrome(options=options, service=Service(str(CHROMEDRIVER)))
    try:
        yield driver
    finally:
        driver.quit()
        shutil.rmtree(profile, ignore_errors=True)


def copy_presentation(name: str, folder: Path) -> Path:
    """A sample and a copy of the bundled girl beside it, so a test may edit either."""
    shutil.copytree(GIRL, folder / "girl")
    target = folder / name
    shutil.copy(SAMPLES / name, target)
    return target


def save(path: Path, text: str) -> None:
    """Write as an editor does: a new file renamed over the old one."""
    temp = path.with_name(path.name + ".tmp")
    temp.write_text(text, encoding="utf-8")
    os.replace(temp, path)


# The WebGL canvas as the browser composites it, read back through a 2D canvas at a
# quarter of its size (the page renders with preserveDrawingBuffer, so the last frame
# is there to read).
_READ_CANVAS = """
const view = document.getElementById('view');
const w = Math.max(1, Math.floor(view.width / 4)), h = Math.max(1, Math.floor(view.height / 4));
const c = document.createElement('canvas'); c.width = w; c.height = h;
const g = c.getContext('2d'); g.drawImage(view, 0, 0, w, h);
return [w, h, Array.from(g.getImageData(0, 0, w, h).data)];
"""


def canvas_pixels(driver: Any) -> np.ndarray:
    """(H, W, 3) uint8: what the page's canvas shows now."""
    width, height, data = driver.execute_script(_READ_CANVAS)
    return np.array(data, dtype=np.uint8).reshape(height, width, 4)[:, :, :3]
