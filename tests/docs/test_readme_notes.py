"""The README's notes for a newcomer hold: the test run says why it skips what it skips,
and the README says what the skipped tests need."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.slow  # runs pytest in a process

ROOT = Path(__file__).resolve().parents[2]


def test_the_summary_gives_every_skip_reason(tmp_path: Path) -> None:
    """issue 19: 31 tests skipped on a fresh clone, silently; -rs (in addopts) lists them."""
    (tmp_path / "test_skips.py").write_text(
        "import pytest\n\n\ndef test_needs_a_client():\n"
        "    pytest.skip('npm package three is not installed: run `npm ci` in tests/e2e')\n",
        encoding="utf-8")
    done = subprocess.run([sys.executable, "-m", "pytest", "-c", str(ROOT / "pyproject.toml"),
                           "--rootdir", str(tmp_path), str(tmp_path / "test_skips.py")],
                          check=False, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stdout + done.stderr
    reasons = [line for line in done.stdout.splitlines() if line.startswith("SKIPPED [1] ")]
    assert len(reasons) == 1 and reasons[0].endswith(
        "test_skips.py:5: npm package three is not installed: run `npm ci` in tests/e2e")


def test_the_readme_says_what_the_skipped_tests_need() -> None:
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    note = readme.split("On a fresh clone some tests skip", 1)[1].split("\n\n", 1)[0]
    for need in ("`npm ci` once in `tests/e2e`", "Blender", "`../shared/real-data`"):
        assert need in note.replace("\n", " ")
    e2e = (ROOT / "tests" / "e2e" / "e2e_support.py").read_text(encoding="utf-8")
    real = (ROOT / "tests" / "library" / "test_real_data.py").read_text(encoding="utf-8")
    assert "run `npm ci` in tests/e2e" in e2e and "../shared/real-data is absent" in real
