"""The page plays the bake's speech track in sync with the animation: the WAV the server
serves is the one `mpmlc bake` writes, the page's <audio> element has its duration,
follows a seek, and plays along with the playhead."""

from __future__ import annotations

import io
import subprocess
import sys
import time
import wave
from collections.abc import Iterator
from dataclasses import fields
from pathlib import Path
from typing import Any

import pytest
from preview_support import chromium, copy_presentation, serving, wait_for
from test_preview_browser import click_strip_at, status, wait_serial
from test_preview_server import get

from mpmlc.bake.options import BakeOptions

pytestmark = pytest.mark.slow  # a real browser, whole bakes

if "audio" not in {f.name for f in fields(BakeOptions)}:
    pytest.skip("this mpmlc bakes no speech track (bake --audio, issue 14)",
                allow_module_level=True)


def audio_state(driver: Any) -> dict[str, Any]:
    state: dict[str, Any] = driver.execute_script(
        "const a = document.getElementById('audio');"
        "return {src: a.currentSrc, duration: a.duration, time: a.currentTime,"
        " paused: a.paused, ready: a.readyState,"
        " playhead: Number(document.getElementById('status').dataset.time)};")
    return state


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    with chromium() as driver:
        yield driver


def test_speech_plays_in_sync(browser: Any, tmp_path: Path) -> None:
    document = copy_presentation("interruption.mpml", tmp_path)
    expected = tmp_path / "expected.glb"
    subprocess.run([sys.executable, "-m", "mpmlc", "bake", str(document), "-o",
                    str(expected)], check=True, capture_output=True, timeout=120)
    with serving(document) as server:
        browser.get(f"http://127.0.0.1:{server.port}/")
        wait_serial(browser, 1)
        served = get(server.port, "/bake/1/audio.wav")
        assert served[0] == 200 and served[1]["Content-Type"] == "audio/wav"
        assert served[2] == expected.with_suffix(".wav").read_bytes()
        with wave.open(io.BytesIO(served[2])) as track:
            seconds = track.getnframes() / track.getframerate()
        assert status(browser, "audio") == "true"
        wait_for(lambda: audio_state(browser)["ready"] >= 1, what="the audio's metadata")
        assert audio_state(browser)["duration"] == pytest.approx(seconds, abs=0.01)

        duration = float(status(browser, "trace-duration"))
        click_strip_at(browser, 2.0, duration)
        wait_for(lambda: abs(float(status(browser, "time")) - 2.0) < 0.05, what="the seek")
        wait_for(lambda: abs(audio_state(browser)["time"]
                             - float(status(browser, "time"))) < 0.01, what="audio seek")
        browser.find_element("id", "play").click()
        wait_for(lambda: not audio_state(browser)["paused"], what="the audio to play")
        heard = 0.0
        for _ in range(5):
            time.sleep(0.2)
            state = audio_state(browser)
            assert not state["paused"] and state["time"] > heard, state
            heard = state["time"]
            # the playhead is the last frame drawn: within a frame or two of the audio
            assert abs(state["time"] - state["playhead"]) < 0.15, state
        browser.find_element("id", "play").click()
        wait_for(lambda: audio_state(browser)["paused"], what="the audio to pause")
