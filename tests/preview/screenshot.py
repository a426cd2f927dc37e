"""The screenshot of the preview page in README.md and docs/tutorial.md, taken by the same
headless Chromium as the browser tests. Run: .venv/bin/python tests/preview/screenshot.py

It previews samples/presentations/interruption.mpml, fires `user_waves` from the page at
6.5 s, and photographs the page at 7.3 s: yuki greeting the user, the strip with the
interruptions and the fired event, the caption, the perception buttons.
"""

from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

from preview_support import CHROME_FLAGS, ROOT, SAMPLES, chromium, serving, wait_for
from test_preview_browser import click_strip_at, status

OUTPUT = ROOT / "docs" / "images" / "preview" / "preview.png"


def main() -> None:
    assert "--window-size=960,640" in CHROME_FLAGS
    with serving(SAMPLES / "interruption.mpml") as server, chromium() as browser:
        browser.set_window_size(1280, 860)
        browser.get(f"http://127.0.0.1:{server.port}/")
        wait_for(lambda: status(browser, "serial") == "1", what="the first bake")
        duration = float(status(browser, "trace-duration"))
        click_strip_at(browser, 6.5, duration)
        wait_for(lambda: abs(float(status(browser, "time")) - 6.5) < 0.03)
        browser.find_element("css selector", 'button[data-perception="user_waves"]').click()
        wait_for(lambda: status(browser, "serial") == "2", what="the bake with the event")
        click_strip_at(browser, 7.3, float(status(browser, "trace-duration")))
        wait_for(lambda: abs(float(status(browser, "time")) - 7.3) < 0.03)
        browser.execute_script("return new Promise(r => requestAnimationFrame(() => "
                               "requestAnimationFrame(r)))")
        OUTPUT.parent.mkdir(parents=True, exist_ok=True)
        OUTPUT.write_bytes(browser.get_screenshot_as_png())
    print(OUTPUT)


if __name__ == "__main__":
    main()
