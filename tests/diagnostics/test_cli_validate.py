"""`mpmlc validate` and `mpmlc schema` as a user sees them: text, json, sarif, options,
exit status, masking of secrets, no tracebacks."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from mpmlc.diagnostics import CODES

BROKEN = """<MPML3D version="1.0">
  <Head>
    <Scene>
      <Entity type="human" name="yuki" resourcePath="girl">
        <Property name="agent_pwd">hunter2secret</Property>
      </Entity>
      <Entity type="human" name="ken" resourcePath="girl"/>
    </Scene>
  </Head>
  <Body startImmediately="main">
    <Task name="main">
      <Action>yuko.gesture("beat")</Action>
      <Action>yuki.dance()</Action>
      <Action>ken.speak(42)</Action>
    </Task>
  </Body>
</MPML3D>
"""


@pytest.fixture
def broken(tmp_path: Path) -> Path:
    path = tmp_path / "talk.mpml"
    path.write_text(BROKEN, encoding="utf-8")
    return path


def _run(*args: str, env: dict[str, str] | None = None) -> tuple[int, str, str]:
    result = CliRunner().invoke(main, list(args), env=env)
    return result.exit_code, result.stdout, result.stderr


def test_text_format_as_cli_md_shows(broken: Path) -> None:
    code, _, err = _run("validate", str(broken), "--no-color")
    assert code == 1
    assert f"{broken}:12:15: error[S201]: unknown entity 'yuko' in action call\n" \
           "   12 |       <Action>yuko.gesture(\"beat\")</Action>\n" \
           "      |               ^^^^\n" \
           "  hint: did you mean 'yuki'? (entities: yuki, ken)\n" in err
    assert "hunter2secret" not in err and "*************" in err  # masked in the source line
    assert err.rstrip().endswith("2 errors, 2 warnings")
    assert "Traceback" not in err


def test_no_color_environment(broken: Path) -> None:
    _, _, err = _run("validate", str(broken), env={"NO_COLOR": "1"})
    assert "\x1b[" not in err


def test_json_format(broken: Path) -> None:
    code, out, _ = _run("validate", str(broken), "--format", "json")
    rows = json.loads(out)
    assert code == 1
    assert [r["code"] for r in rows] == ["S241", "S201", "S211", "S213"]
    assert rows[1]["span"] == {"file": str(broken), "line": 12, "column": 15,
                               "end_line": 12, "end_column": 19}
    assert all("hunter2secret" not in json.dumps(r) for r in rows)


def test_sarif_has_the_required_structure(broken: Path) -> None:
    _, out, _ = _run("validate", str(broken), "--format", "sarif")
    log = json.loads(out)
    assert log["version"] == "2.1.0" and len(log["runs"]) == 1
    run = log["runs"][0]
    assert run["tool"]["driver"]["name"] == "mpmlc"
    rules = run["tool"]["driver"]["rules"]
    for result in run["results"]:
        assert result["message"]["text"]
        assert result["level"] in ("error", "warning", "note", "none")
        assert rules[result["ruleIndex"]]["id"] == result["ruleId"]
        location = result["locations"][0]["physicalLocation"]
        assert location["artifactLocation"]["uri"].startswith("file:///")
        assert location["region"]["startLine"] >= 1 and location["region"]["startColumn"] >= 1


def test_strict_quiet_and_max_errors(tmp_path: Path, broken: Path) -> None:
    warn = tmp_path / "warn.mpml"
    warn.write_text(BROKEN.replace("yuko", "yuki").replace("speak(42)", 'speak("hi")'),
                    encoding="utf-8")
    assert _run("validate", str(warn))[0] == 0
    assert _run("validate", str(warn), "--strict")[0] == 1
    code, _, err = _run("validate", str(broken), "--quiet", "--no-color")
    assert code == 1 and "warning[" not in err and "errors," not in err
    _, _, err = _run("validate", str(broken), "--max-errors", "1", "--no-color")
    assert err.count("error[") == 1 and "showing the first 1 error)" in err


def test_usage_errors_exit_2(broken: Path) -> None:
    assert _run("validate")[0] == 2
    assert _run("validate", str(broken), "--format", "xml")[0] == 2
    assert _run("schema", "nonsense")[0] == 2


def test_schema_command() -> None:
    code, out, _ = _run("schema")
    assert code == 0 and out.strip().endswith("mpml3d.xsd") and Path(out.strip()).is_file()
    code, out, err = _run("schema", "library")
    assert "Traceback" not in out + err
    assert code == 0 and out.strip().endswith("motion-library.xsd")


def test_every_code_is_documented() -> None:
    docs = (Path(__file__).resolve().parents[2] / "docs" / "diagnostics.md").read_text(
        encoding="utf-8")
    missing = [code for code in CODES if f"### {code}" not in docs]
    assert missing == []


def test_an_unknown_verb_is_reported_once_when_simulating() -> None:
    """Bound once in the front end: S211 there, and no second report from the timeline
    (it was T307 too); the action is skipped, as the trace says."""
    doc = Path(__file__).resolve().parents[1] / "data" / "documents" / "s211_unknown_verb.mpml"
    result = CliRunner().invoke(main, ["simulate", str(doc), "--format", "json"])
    assert result.exit_code == 0, result.output
    trace = json.loads(result.stdout)
    assert [e["event"] for e in trace["events"] if e.get("detail", {}).get("verb") == "dance"
            or e["event"] == "skipped"] == ["skipped"]
    assert "warning[S211]" in result.stderr and "T307" not in result.stderr
    assert result.stderr.strip().endswith("0 errors, 1 warning")
