"""Shared pytest options. Keep it small: each package's tests own their fixtures."""

from __future__ import annotations

import atexit
import os
import shutil
import tempfile
from pathlib import Path

import pytest


def pytest_addoption(parser: pytest.Parser) -> None:
    parser.addoption("--update-golden", action="store_true", default=False,
                     help="rewrite golden files under tests/golden/ from the current output")


@pytest.fixture
def update_golden(request: pytest.FixtureRequest) -> bool:
    """True when the run was asked to refresh golden files (never done by hand)."""
    return bool(request.config.getoption("--update-golden"))


# The library cache (mpmlc/library/cache.py) of every test run, CLI children included, is
# a folder of its own: the suite never reads or writes the user's ~/.cache/mpmlc.
os.environ["XDG_CACHE_HOME"] = tempfile.mkdtemp(prefix="mpmlc-test-cache-")
os.environ.pop("MPMLC_CACHE", None)
atexit.register(shutil.rmtree, os.environ["XDG_CACHE_HOME"], True)

# Property tests are derandomized, so a CI run is reproducible: a failure is the code's,
# not the seed's. HYPOTHESIS_PROFILE=explore searches afresh (and longer) on demand.
# Hypothesis keeps its files outside the repository.
from hypothesis import settings  # noqa: E402
from hypothesis.configuration import set_hypothesis_home_dir  # noqa: E402

set_hypothesis_home_dir(Path(tempfile.gettempdir()) / "mpmlc-hypothesis")
settings.register_profile("ci", derandomize=True, deadline=None, database=None)
settings.register_profile("explore", max_examples=2000, deadline=None, database=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))
