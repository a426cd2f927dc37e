"""The preview page in a real browser (headless Chromium, software WebGL): the model
loads, the animation lasts as long as the trace, the canvas shows it, seeking moves the
playhead and the caption, a perception button re-bakes with that event, and a save on
disk (a gesture replaced, then broken, then fixed) reaches the page.

The expectations come from `mpmlc simulate` and `mpmlc bake --captions` run on the same
file, not from the page's own code."""

from __future__ import annotations

import json
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from preview_support import canvas_pixels, chromium, copy_presentation, save, serving, wait_for
from test_preview_watch import simulate

BACKGROUND = np.array([0x2B, 0x30, 0x40])

pytestmark = pytest.mark.slow  # a real browser, whole bakes


@pytest.fixture(scope="module")
def browser() -> Iterator[Any]:
    with chromium() as driver:
        yield driver


def status(driver: Any, name: str) -> str:
    value: str = driver.find_element("id", "status").get_attribute(f"data-{name}") or ""
    return value


def wait_serial(driver: Any, serial: int) -> None:
    wait_for(lambda: status(driver, "serial") == str(serial), timeout=30,
             what=f"bake {serial} in the page")


def captions(path: Path, tmp: Path, *options: str) -> list[tuple[float, float, str]]:
    """The cues `mpmlc bake --captions` writes: (start, end, 'voice: text')."""
    import subprocess
    import sys

    vtt = tmp / "expected.vtt"
    subprocess.run([sys.executable, "-m", "mpmlc", "bake", str(path), "-o",
                    str(tmp / "expected.glb"), "--captions", str(vtt), *options],
                   check=True, capture_output=True, timeout=60)
    cues = []
    for block in vtt.read_text(encoding="utf-8").split("\n\n")[1:]:
        lines = block.strip().splitlines()
        start, end = (sum(float(p) * 60 ** i for i, p in enumerate(reversed(s.split(":"))))
                      for s in lines[1].split(" --> "))
        voice, text = lines[2].removeprefix("<v ").split(">", 1)
        cues.append((start, end, f"{voice}: {text}"))
    return cues


def click_strip_at(driver: Any, seconds: float, duration: float) -> None:
    """Click the timeline strip where ``seconds`` is, as a user does."""
    from selenium.webdriver.common.action_chains import ActionChains

    lane = driver.find_element("css selector", "#strip .lane")
    width = lane.rect["width"]
    x = seconds / duration * width - width / 2  # offsets are from the element's centre
    ActionChains(driver).move_to_element_with_offset(lane, round(x), 0).click().perform()


def lane_labels(driver: Any, entity: str, lane: str) -> list[str]:
    items = driver.find_elements(
        "css selector", f'#strip .lane[data-entity="{entity}"][data-lane="{lane}"] .item')
    return [item.get_attribute("data-label") for item in items]


def test_plays_seeks_and_fires_a_perception(browser: Any, tmp_path: Path) -> None:
    document = copy_presentation("interruption.mpml", tmp_path)
    expected = simulate(document)
    with serving(document) as server:
        browser.get(f"http://127.0.0.1:{server.port}/")
        wait_serial(browser, 1)
        assert float(status(browser, "clip-duration")) == pytest.approx(
            expected["duration"], abs=1e-4)
        assert status(browser, "entities") == "yuki ken"

        # the canvas shows something besides the background, and the pose moves it
        seek_times = (0.2, 2.6)  # yuki at rest, then waving to ken
        pictures = []
        for seconds in seek_times:
            click_strip_at(browser, seconds, expected["duration"])
            wait_for(lambda s=seconds: abs(float(status(browser, "time")) - s) < 0.05,
                     what=f"the playhead at {seconds}")
            browser.execute_script("return new Promise(r => requestAnimationFrame(() => "
                                   "requestAnimationFrame(r)))")
            pictures.append(canvas_pixels(browser).astype(int))
        for picture in pictures:
            # the floor grid is at most 48 levels off the background: this is the figures
            differs = np.abs(picture - BACKGROUND).max(axis=2) > 64
            assert differs.mean() > 0.01, differs.mean()
        moved = np.abs(pictures[0] - pictures[1]).max(axis=2) > 24
        assert moved.sum() > 50, moved.sum()

        # seek: the playhead sits at the click, the caption is the one of that time
        seconds = 4.5
        click_strip_at(browser, seconds, expected["duration"])
        lane = browser.find_element("css selector", "#strip .lane")
        per_pixel = expected["duration"] / lane.rect["width"]
        wait_for(lambda: abs(float(status(browser, "time")) - seconds) <= 1.5 * per_pixel,
                 what="the playhead at the click")
        time = float(status(browser, "time"))
        head = browser.find_element("css selector", "#strip .playhead")
        centre = head.rect["x"] + head.rect["width"] / 2
        assert centre == pytest.approx(lane.rect["x"] + time / per_pixel, abs=1.5)
        cue = [text for start, end, text in captions(document, tmp_path)
               if start <= time < end]
        assert cue == ["yuki: Just a second, Ken."]
        assert browser.find_element("id", "caption").text == cue[0]

        # a perception button re-bakes with NAME@<playhead time>: the new timeline shows
        assert "greet_user" not in lane_labels(browser, "yuki", "task")
        browser.find_element("css selector", 'button[data-perception="user_waves"]').click()
        wait_serial(browser, 2)
        fired = simulate(document, "--event", f"user_waves@{round(time, 3)}")
        tasks = [e["task"] for e in fired["events"]
                 if e["entity"] == "yuki" and e["event"] in ("start", "resumed")
                 and e["action"] is None]
        assert lane_labels(browser, "yuki", "task") == tasks
        assert "greet_user" in tasks
        assert float(status(browser, "clip-duration")) == pytest.approx(
            fired["duration"], abs=1e-4)
        assert float(status(browser, "time")) == pytest.approx(time, abs=1e-3)  # kept
        marks = browser.find_elements("css selector", "#strip .page-event")
        assert [m.text for m in marks] == ["user_waves"]
        # no failed request, no script error, no content-security-policy violation
        severe = [e for e in browser.get_log("browser") if e["level"] == "SEVERE"]
        assert severe == []


def test_a_save_on_disk_reaches_the_page(browser: Any, tmp_path: Path) -> None:
    document = copy_presentation("interruption.mpml", tmp_path)
    original = document.read_text(encoding="utf-8")
    with serving(document) as server:
        browser.get(f"http://127.0.0.1:{server.port}/")
        wait_serial(browser, 1)
        assert "show_size" in lane_labels(browser, "yuki", "action")

        edited = original.replace('yuki.gesture("show_size", 1.0)', 'yuki.gesture("point")')
        save(document, edited)
        wait_serial(browser, 2)
        expected = simulate(document)
        labels = lane_labels(browser, "yuki", "action")
        assert "point" in labels and "show_size" not in labels
        actions = [e for e in expected["events"] if e["entity"] == "yuki"
                   and e["event"] == "start" and e["action"] is not None]
        assert len(labels) == len(actions)

        save(document, edited.replace('yuki.gesture("point")', 'yuki.gesture("piont")'))
        panel = browser.find_element("id", "diagnostics")
        wait_for(panel.is_displayed, timeout=30, what="the diagnostics in the page")
        line = next(n for n, text in enumerate(edited.splitlines(), 1)
                    if 'yuki.gesture("point")' in text)
        column = edited.splitlines()[line - 1].index('"point"') + 1
        item = browser.find_element("css selector", "#diagnostic-list li")
        assert item.text.startswith(f"interruption.mpml:{line}:{column}: error[")
        assert "piont" in item.text and "hint:" in item.text
        assert status(browser, "serial") == "2"  # the last good bake keeps playing
        assert status(browser, "ok") == "false"
        assert "point" in lane_labels(browser, "yuki", "action")

        save(document, edited)
        wait_serial(browser, 3)
        wait_for(lambda: not panel.is_displayed(), what="the diagnostics to go")
        assert json.loads(browser.execute_script(
            "return JSON.stringify(document.getElementById('status').dataset.ok)")) == "true"
        playback(browser, expected["duration"])


def playback(browser: Any, duration: float) -> None:
    """Play advances the playhead, Pause holds it; at the end it wraps with loop on and
    stops with loop off."""
    import time

    from selenium.webdriver.support.ui import Select

    play = browser.find_element("id", "play")
    Select(browser.find_element("id", "speed")).select_by_value("2")
    click_strip_at(browser, 1.0, duration)
    wait_for(lambda: abs(float(status(browser, "time")) - 1.0) < 0.05, what="seek to 1 s")
    play.click()
    wait_for(lambda: float(status(browser, "time")) > 1.3, what="playback to advance")
    play.click()
    held = float(status(browser, "time"))
    time.sleep(0.3)
    assert float(status(browser, "time")) == held and play.text == "Play"
    click_strip_at(browser, duration - 0.2, duration)
    play.click()  # loop is on: past the end, back to the start
    wait_for(lambda: float(status(browser, "time")) < 1.0, what="the loop to wrap")
    play.click()
    browser.find_element("id", "loop").click()
    click_strip_at(browser, duration - 0.2, duration)
    play.click()
    wait_for(lambda: play.text == "Play", what="playback to stop at the end")
    assert float(status(browser, "time")) == pytest.approx(duration, abs=1e-3)
