"""docs/gestures.md is generated from the bundled libraries (docs/gen_gestures.py), is up
to date, links every picture of docs/images/gestures/, and says what the library files
say (read here with ElementTree, not with mpmlc's reader); `mpmlc describe` prints the
same text in the terminal."""

from __future__ import annotations

import os
import re
import subprocess
import sys
import xml.etree.ElementTree as ET
from itertools import pairwise
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # runs the generator and mpmlc describe as processes

ROOT = Path(__file__).resolve().parents[2]
PAGE = ROOT / "docs" / "gestures.md"
GIRL = ROOT / "mpmlc" / "resources" / "girl" / "library.xml"


def test_gestures_md_is_up_to_date() -> None:
    done = subprocess.run([sys.executable, str(ROOT / "docs" / "gen_gestures.py"), "--check"],
                          check=False, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr


def test_every_picture_is_linked_and_every_link_exists() -> None:
    text = PAGE.read_text(encoding="utf-8")
    linked = set(re.findall(r"\]\((images/gestures/[^)]+)\)", text))
    pictures = {f"images/gestures/{p.name}" for p in (ROOT / "docs/images/gestures").glob("*.png")}
    assert pictures and linked == pictures


def _section(text: str, motion: str) -> str:
    return text.split(f"### `{motion}`\n", 1)[1].split("\n### ", 1)[0]


def test_every_motion_says_what_library_xml_says() -> None:
    text = PAGE.read_text(encoding="utf-8")
    motions = ET.parse(GIRL).getroot().findall("Motion")
    assert len(motions) == 8
    for motion in motions:
        section = _section(text, motion.get("name", ""))
        for adverb in motion.findall("Adverb"):
            low, high = float(adverb.get("min", "")), float(adverb.get("max", ""))
            row = next(r for r in section.splitlines() if r.startswith(f"| `{adverb.get('name')}`"))
            assert f"| {low:g} .. {high:g} | {float(adverb.get('default', '')):g} |" in row
        phases = motion.findall("Phase")
        for phase in phases:
            flags = [f for f in ("vital", "hold") if phase.get(f) == "true"]
            shown = f"`{phase.get('name')}`" + (f" ({', '.join(flags)})" if flags else "")
            assert shown in section.split("- phases: ", 1)[1].splitlines()[0]
        for sample in motion.findall("Sample"):
            times = [float(b.get("time", "")) for b in sample.findall("Boundary")]
            row = next(r for r in section.splitlines() if r.startswith(f"| `{sample.get('name')}`"))
            cells = [c.strip() for c in row.strip("|").split("|")]
            durations = [float(c.removesuffix(" s")) for c in cells[2:]]
            expected = [b - a for a, b in pairwise(times)] + [times[-1] - times[0]]
            assert len(durations) == len(phases) + 1
            assert all(abs(d - e) <= 5e-5 for d, e in zip(durations, expected)), (row, expected)


def test_fold_arms_flags_and_show_size_meaning() -> None:
    text = PAGE.read_text(encoding="utf-8")
    assert ("- phases: `prepare`, `wind` (vital), `folded` (vital, hold), `unwind` (vital), "
            "`return`") in _section(text, "fold_arms")
    samples = [s for m in ET.parse(GIRL).getroot().findall("Motion")
               if m.get("name") == "show_size" for s in m.findall("Sample")]
    ends = sorted(samples, key=lambda s: float(s.get("position", "")))
    low, high = ends[0], ends[-1]

    def short(v: str) -> str:
        return f"{float(v):.4f}".rstrip("0").rstrip(".")
    assert (f"towards {short(low.get('position', ''))}: `{low.get('name')}`; towards "
            f"{short(high.get('position', ''))}: `{high.get('name')}`") in text
    assert "| [`beat`](#beat) | `volume` 0..10, `tempo` 0..1 |" in text


def test_describe_prints_the_page_text_without_pictures() -> None:
    env = dict(os.environ, NO_COLOR="1")
    mpmlc = str(Path(sys.executable).parent / "mpmlc")
    done = subprocess.run([mpmlc, "describe", "girl"], check=False, capture_output=True, text=True,
                          env=env, timeout=60)
    assert done.returncode == 0, done.stderr
    page = PAGE.read_text(encoding="utf-8").split("## `girl`", 1)[1]
    without_pictures = re.sub(r"!\[[^]]*\]\([^)]*\)\n\n", "", page)
    assert done.stdout == "## `girl`" + without_pictures
    by_path = subprocess.run([mpmlc, "describe", str(GIRL)], check=False, capture_output=True,
                             text=True, env=env, timeout=60)
    assert by_path.stdout == done.stdout


def test_describe_of_a_missing_library_is_a_diagnostic() -> None:
    done = subprocess.run([str(Path(sys.executable).parent / "mpmlc"), "describe",
                           "no/such/library.xml"], check=False, capture_output=True, text=True,
                          timeout=60)
    assert done.returncode == 1 and "error[LP001]" in done.stderr and not done.stdout
