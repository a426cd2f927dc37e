"""The fuzz campaign's short run in the normal suite (issue 18): a few hundred mutants of
every kind through every command, each in a forked child, with every check of
fuzz_campaign.py. Deterministic: the same mutants every run (seed 18, mutants 0..N-1).
The long run (10,000 mutants) is documented in docs/security.md."""

from __future__ import annotations

import os
import random
from pathlib import Path

import fuzz_campaign  # beside this file (pytest puts its folder on sys.path)
import pytest
from fuzz_mutators import MUTATORS

SHORT = int(os.environ.get("MPMLC_FUZZ_MUTANTS", "240"))


@pytest.mark.slow
@pytest.mark.skipif(not hasattr(os, "fork"), reason="the campaign forks a child per mutant")
def test_the_short_campaign_finds_nothing() -> None:
    report = fuzz_campaign.run(seed=18, mutants=SHORT, jobs=2, validate_glbs=2)
    assert report.mutants == SHORT
    # every command and every mutation kind was exercised
    assert set(report.commands) == {"validate", "simulate", "bake", "lint-phases"}
    assert set(report.kinds) == set(MUTATORS)
    # the mutants reach past the first error: some of them succeed
    assert report.exits[0] > 0 and report.exits[1] > 0
    assert not report.findings, fuzz_campaign.summary(report)


def test_mutants_are_deterministic() -> None:
    a = fuzz_campaign.make_mutant(18, 7)
    b = fuzz_campaign.make_mutant(18, 7)
    assert a == b
    assert fuzz_campaign.make_mutant(18, 8) != a


def test_the_checks_catch_what_they_are_for(tmp_path: Path) -> None:
    """The oracle itself: a traceback, a warning, a leaked secret, a span past the end of
    the file, NaN in JSON and a stray output are each reported."""
    mutant = fuzz_campaign.Mutant(0, "byte", "validate", {}, ("validate", "doc.mpml",
                                  "--format", "json"), ("out/o.glb",), True, True)
    (tmp_path / "doc.mpml").write_bytes(b"<a>\n</a>\n")
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "o.glb").write_bytes(b"x")
    (tmp_path / "out" / ".o.glb.1234.part").write_bytes(b"x")
    report = ('[{"code": "X103", "message": "m", "span": {"file": "doc.mpml", "line": 3, '
              '"column": 1}}, {"code": "X103", "message": "m", "span": {"file": "doc.mpml", '
              '"line": 1, "column": 9, "x": NaN}}]')
    (tmp_path / ".stdout").write_text(report)
    (tmp_path / ".stderr").write_text("Traceback (most recent call last)\nRuntimeWarning: "
                                      "overflow\nhunter2\n")
    found = fuzz_campaign.check(mutant, tmp_path, 1 << 8, 0.1, 100.0)
    words = " | ".join(found)
    for expected in ("traceback", "warning reaches", "output out/o.glb written",
                     "temporary files", "JSON: stdout: NaN", "password"):
        assert expected in words, (expected, words)
    (tmp_path / ".stdout").write_text(report.replace(', "x": NaN', ""))
    words = " | ".join(fuzz_campaign.check(mutant, tmp_path, 1 << 8, 0.1, 100.0))
    assert "span line 3..3 outside doc.mpml (2 lines)" in words
    assert "span column 9 outside line 1" in words
    assert "exit 3" in " | ".join(fuzz_campaign.check(mutant, tmp_path, 3 << 8, 0.1, 10.0))
    assert "memory" in " | ".join(fuzz_campaign.check(mutant, tmp_path, 0, 0.1, 5000.0))


@pytest.mark.parametrize("kind", sorted(MUTATORS))
def test_every_kind_changes_its_seed(kind: str) -> None:
    seeds = fuzz_campaign._seeds()
    seed = {"bvh": seeds["libraries"]["clean.xml"]["footage/skel.bvh"],
            "gltf": seeds["libraries"]["clean_gltf.xml"]["footage/wave.glb"],
            "library": seeds["libraries"]["clean.xml"]["library.xml"]}.get(
                kind, fuzz_campaign.TINY)
    changed = sum(MUTATORS[kind](seed, random.Random(i)) != seed for i in range(20))
    assert changed >= 15
