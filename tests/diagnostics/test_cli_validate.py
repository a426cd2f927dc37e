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
    assert err.rstrip().endswith("3 errors, 1 warning")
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
    warn.write_text(BROKEN.replace("yuko", "yuki").replace("speak(42)", 'speak("hi")')
                    .replace("dance()", "wait(1)"), encoding="utf-8")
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


def test_a_misspelt_verb_is_an_error_and_nothing_is_baked(tmp_path: Path) -> None:
    """issue 19: `aiko.speek(...)` was a warning, the bake exited 0 without the speech."""
    doc = tmp_path / "speek.mpml"
    doc.write_text('<?xml version="1.0" encoding="UTF-8"?>\n<MPML3D version="1.0">\n'
                   '  <Head><Scene name="s"><Entity type="human" name="aiko" '
                   'resourcePath="girl"/></Scene></Head>\n'
                   '  <Body startImmediately="t"><Task name="t" priority="0">\n'
                   '    <Action>aiko.speek("Hello")</Action>\n'
                   '  </Task></Body>\n</MPML3D>\n', encoding="utf-8")
    out = tmp_path / "speek.glb"
    code, _, err = _run("bake", str(doc), "-o", str(out), "--no-color")
    assert code == 1 and not out.exists()
    assert f"{doc}:5:18: error[S211]: unknown verb 'speek'\n" in err
    assert "hint: did you mean 'speak'?" in err
    assert err.rstrip().endswith("1 error, 0 warnings")


TYPOGRAPHIC = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name=\u201cs\u201d>
      <Entity type="human" name="yuki" resourcePath="girl"/>
    </Scene>
  </Head>
  <!\u2013 a comment \u2013>
  <Body startImmediately="t">
    <Task name="t" priority="0">
      <Action>yuki.speak(\u201cHello\u201d)</Action>
    </Task>
  </Body>
</MPML3D>
"""


def test_fix_typography_always_says_what_and_where(tmp_path: Path) -> None:
    """issue 19: the rewrite said nothing without -v; now it counts and locates."""
    path = tmp_path / "typo.mpml"
    path.write_text(TYPOGRAPHIC, encoding="utf-8")
    places = [f"{n}:{line.index(ch, start) + 1}"
              for n, line in enumerate(TYPOGRAPHIC.splitlines(), 1)
              for ch in "\u201c\u201d\u2013" for start in range(len(line))
              if line.find(ch, start) == start]
    assert len(places) == 6
    code, _, err = _run("validate", "--fix-typography", str(path), "--no-color")
    assert code == 0
    order = sorted(places, key=lambda p: tuple(int(x) for x in p.split(":")))
    assert (f"{path}:4:17: note[X107]: rewrote 6 typographic characters to ASCII, at "
            f"{', '.join(order)} (line:column)\n") in err
    assert "\u201c" not in path.read_text(encoding="utf-8")
    code, _, err = _run("validate", "--fix-typography", str(path), "--no-color")
    assert code == 0 and "X107" not in err  # nothing left to rewrite, nothing said
    path.write_text(TYPOGRAPHIC, encoding="utf-8")
    _, _, quiet = _run("validate", "--fix-typography", "-q", str(path), "--no-color")
    assert quiet == ""


def test_hints_name_what_an_installed_mpmlc_has(tmp_path: Path) -> None:
    """issue 19: hints sent users to "docs/language.md, section 1" (no numbered sections,
    and docs/ is not in the wheel); now they say the fix, or name a command."""
    golden = Path(__file__).resolve().parents[1] / "golden"
    hints = [line for path in golden.rglob("*.txt")
             for line in path.read_text(encoding="utf-8").splitlines()
             if line.lstrip().startswith("hint:")]
    assert len(hints) > 50
    assert not [h for h in hints if "docs/" in h or ".md" in h or "section" in h]
    library = tmp_path / "library.xml"
    library.write_text('<MotionLibrary version="1.0" skeleton="s.bvh" transitionRate="0.5">'
                       '<Motion name="m" kind="dance"/></MotionLibrary>', encoding="utf-8")
    _, _, err = _run("lint-phases", str(library), "--no-color")
    assert "error[LP001]" in err and "docs/" not in err
    assert "hint: the library format is `mpmlc schema library`" in err


UNCLOSED = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="s">
      <Entity type="human" name="yuki" resourcePath="girl"/>
    </Scene>
  </Head>
  <Body startImmediately="a">
    <Task name="a" priority="0">
      <Action>yuki.speak("one")</Action>
    <!-- the end tag of task a belongs here -->
    <Task name="b" priority="0">
      <Action>yuki.speak("two")</Action>
    </Task>
  </Body>
</MPML3D>
"""


def test_a_missing_end_tag_is_pointed_at_where_it_belongs(tmp_path: Path) -> None:
    """issue 19: the hint at </Body> said "write </Task> first", and doing so gave a
    second error at the line where the end tag belonged. Now the error is there, and
    following the hint once gives a valid document."""
    path = tmp_path / "unclosed.mpml"
    path.write_text(UNCLOSED, encoding="utf-8")
    code, _, err = _run("validate", str(path), "--no-color")
    assert code == 1
    assert err.splitlines()[0] == (
        f"{path}:12:5: error[X103]: the XML is not well-formed: <Task>, opened on line 9, "
        "is not closed before <Task> on line 12, which it cannot hold (the parser noticed "
        "at </Body>)")
    assert "  hint: write </Task> here, before <Task>" in err
    lines = UNCLOSED.splitlines(keepends=True)
    lines[11] = lines[11][:4] + "</Task>\n" + lines[11]  # at 12:5, as the hint says
    path.write_text("".join(lines), encoding="utf-8")
    assert _run("validate", str(path), "--no-color") == (0, "", "")


def test_a_missing_end_tag_of_a_text_element_stays_at_the_mismatch(tmp_path: Path) -> None:
    path = tmp_path / "action.mpml"
    path.write_text(UNCLOSED.replace('speak("one")</Action>', 'speak("one")')
                    .replace("<!-- the end tag of task a belongs here -->", "</Task>"),
                    encoding="utf-8")
    _, _, err = _run("validate", str(path), "--no-color")
    assert err.startswith(f"{path}:11:12: error[X103]: the XML is not well-formed: </Task> "
                          "closes <Action>, which was opened on line 10; write </Action> first")


def test_an_unknown_verb_is_reported_once_when_simulating() -> None:
    """Bound once in the front end: S211 there (an error since issue 19), and no second
    report from the timeline (it was T307 too)."""
    doc = Path(__file__).resolve().parents[1] / "data" / "documents" / "s211_unknown_verb.mpml"
    result = CliRunner().invoke(main, ["simulate", str(doc), "--format", "json"])
    assert result.exit_code == 1 and result.stdout == ""
    assert result.stderr.count("error[S211]") == 1 and "T307" not in result.stderr
    assert result.stderr.strip().endswith("1 error, 0 warnings")
