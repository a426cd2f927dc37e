"""`mpmlc lint-phases` through the CLI: text, json, sarif; exit codes 0/1/2; --strict."""

from __future__ import annotations

import json
from pathlib import Path

from click.testing import CliRunner

from mpmlc.cli import main

DATA = Path(__file__).resolve().parents[1] / "data" / "libraries"


def run(*args: str) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, ["lint-phases", "--no-color", *args])
    return result.exit_code, result.stdout, result.stderr


def test_clean_library_exits_0() -> None:
    code, _out, err = run(str(DATA / "clean.xml"), str(DATA / "clean_gltf.xml"), "--strict")
    assert code == 0, err


def test_errors_exit_1_with_file_line_and_message() -> None:
    path = DATA / "lp010_boundary_count.xml"
    code, _out, err = run(str(path))
    assert code == 1
    assert f"{path}:13" in err and "LP010" in err and "4 boundaries" in err


def test_warnings_exit_0_unless_strict() -> None:
    path = str(DATA / "lp012_short_phase.xml")
    assert run(path)[0] == 0
    code, _, err = run(path, "--strict")
    assert code == 1 and "LP012" in err


def test_usage_error_exits_2() -> None:
    assert run()[0] == 2
    assert run("--format", "xml", str(DATA / "clean.xml"))[0] == 2


def test_json_output() -> None:
    path = DATA / "lp030_hold_moves.xml"
    code, out, _ = run("--format", "json", str(path))
    assert code == 1
    found = json.loads(out)
    text = json.dumps(found)
    assert "LP030" in text and "RightForeArm" in text and str(path) in text


def test_sarif_output() -> None:
    path = DATA / "lp022_hole.xml"
    code, out, _ = run("--format", "sarif", str(path))
    assert code == 0
    sarif = json.loads(out)
    results = sarif["runs"][0]["results"]
    assert [r["ruleId"] for r in results] == ["LP022"]
    region = results[0]["locations"][0]["physicalLocation"]["region"]
    assert region["startLine"] == 4


def test_bundled_library_is_lint_clean_even_strict() -> None:
    """The library the published examples rely on passes every LP rule (issue 4)."""
    from mpmlc.paths import bundled_resources

    code, _out, err = run(str(bundled_resources() / "girl" / "library.xml"), "--strict")
    assert code == 0, err
    assert err == ""


def test_the_human_motion_rules_are_warnings_that_strict_gates() -> None:
    code, _, err = run(str(DATA / "lp063_still_body.xml"))
    assert code == 0 and "warning[LP063]" in err
    code, _, err = run(str(DATA / "lp063_still_body.xml"), "--strict")
    assert code == 1
