"""`mpmlc simulate`: the table, and `--format json` equal to what `bake --trace` writes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest
from click.testing import CliRunner

from mpmlc.cli import main

SAMPLES = Path(__file__).resolve().parents[1] / "samples" / "presentations"


def test_simulate_json_is_the_bake_trace(tmp_path: Path) -> None:
    sample = str(SAMPLES / "interruption.mpml")
    runner = CliRunner()
    simulated = runner.invoke(main, ["simulate", sample, "--format", "json",
                                     "--event", "user_waves@2.0"])
    assert simulated.exit_code == 0, simulated.output
    trace = tmp_path / "trace.json"
    baked = runner.invoke(main, ["bake", sample, "-o", str(tmp_path / "out.glb"),
                                 "--trace", str(trace), "--event", "user_waves@2.0"])
    assert baked.exit_code == 0, baked.output
    assert json.loads(simulated.stdout) == json.loads(trace.read_text())


def test_simulate_table_shows_the_interruption() -> None:
    result = CliRunner().invoke(main, ["simulate", str(SAMPLES / "interruption.mpml"),
                                       "--no-color", "--event", "user_waves@2.0"])
    assert result.exit_code == 0, result.output
    assert "interrupted" in result.stdout and "transition" in result.stdout
    assert "user_waves" in result.stdout


def test_simulate_sarif_prints_only_the_sarif_log() -> None:
    result = CliRunner().invoke(main, ["simulate", str(SAMPLES / "showroom.mpml"),
                                       "--format", "sarif"])
    assert result.exit_code == 0, result.output
    log = json.loads(result.stdout)  # the whole of stdout is one JSON document
    assert log["version"] == "2.1.0" and log["runs"][0]["results"] == []


def test_the_trace_shows_the_adverbs_a_gesture_starts_with() -> None:
    """showroom binds beat volume to extraversion (8x + 1) and ramps it 0.3 -> 0.9 over
    3 s: the first beat starts mid-ramp, the second after it, at 8 * 0.9 + 1."""
    result = CliRunner().invoke(main, ["simulate", str(SAMPLES / "showroom.mpml"),
                                       "--format", "json"])
    assert result.exit_code == 0, result.output
    beats = [e for e in json.loads(result.stdout)["events"]
             if e["event"] == "start" and e.get("verb") == "gesture" and "adverb:volume" in e]
    assert len(beats) == 2
    assert 8 * 0.3 + 1 < beats[0]["adverb:volume"] < 8 * 0.9 + 1
    assert abs(beats[1]["adverb:volume"] - (8 * 0.9 + 1)) < 1e-9
    show_size = next(e for e in json.loads(result.stdout)["events"] if "adverb:size" in e)
    assert show_size["adverb:size"] == 0.9  # the literal argument


LONG_SPEECH = ("This sentence is long enough that a table of 160 columns has to wrap its "
               "cell onto continuation rows, and grep would lose the end of it.")


def _long_document(tmp_path: Path) -> Path:
    path = tmp_path / "long.mpml"
    path.write_text('<?xml version="1.0" encoding="UTF-8"?>\n<MPML3D version="1.0">\n'
                    '  <Head><Scene name="s"><Entity type="human" name="yuki" '
                    'resourcePath="girl"/></Scene></Head>\n'
                    '  <Body startImmediately="t"><Task name="t" priority="0">\n'
                    f'    <Action>yuki.speak("{LONG_SPEECH}")</Action>\n'
                    '  </Task></Body>\n</MPML3D>\n', encoding="utf-8")
    return path


@pytest.mark.slow  # real processes
def test_off_a_terminal_every_event_is_one_whole_line(tmp_path: Path) -> None:
    """issue 19: piped into grep, the table's wrapped cells lost their ends."""
    import subprocess
    import sys

    path = _long_document(tmp_path)
    mpmlc = str(Path(sys.executable).parent / "mpmlc")
    done = subprocess.run([mpmlc, "simulate", str(path)], check=False, capture_output=True,
                          text=True, timeout=60)
    assert done.returncode == 0, done.stderr
    trace = json.loads(subprocess.run([mpmlc, "simulate", str(path), "--format", "json"],
                                      check=True, capture_output=True, text=True,
                                      timeout=60).stdout)
    lines = done.stdout.splitlines()
    assert lines[0] == f"timeline: {trace['duration']:.2f} s"
    assert lines[1].split() == ["time", "entity", "task", "action", "event", "detail"]
    assert len(lines) == 2 + len(trace["events"])  # one line per event, no continuation
    speak = [line for line in lines if f"text={LONG_SPEECH}, words=" in line]
    assert len(speak) == 1 and "  speak  " in speak[0]
    for line, event in zip(lines[2:], trace["events"]):
        assert line.split()[0] == f"{event['time']:.3f}" and event["event"] in line.split()
    tsv = subprocess.run([mpmlc, "simulate", str(path), "--format", "tsv"], check=True,
                         capture_output=True, text=True, timeout=60).stdout.splitlines()
    assert tsv[0] == "time\tentity\ttask\taction\tevent\tdetail"
    cells = [row.split("\t") for row in tsv[1:]]
    assert all(len(c) == 6 for c in cells) and len(cells) == len(trace["events"])
    assert [c[4] for c in cells] == [e["event"] for e in trace["events"]]


@pytest.mark.slow  # real processes
def test_on_a_terminal_it_is_the_table(tmp_path: Path) -> None:
    import os
    import pty
    import subprocess
    import sys

    path = _long_document(tmp_path)
    leader, follower = pty.openpty()
    process = subprocess.Popen([str(Path(sys.executable).parent / "mpmlc"), "simulate",
                                str(path), "--no-color"], stdout=follower,
                               stderr=subprocess.DEVNULL)
    os.close(follower)
    output = b""
    while True:
        try:
            chunk = os.read(leader, 65536)
        except OSError:  # the terminal closed: the child is done
            break
        if not chunk:
            break
        output += chunk
    os.close(leader)
    assert process.wait(timeout=60) == 0
    import re

    text = re.sub(r"\x1b\[[0-9;]*m", "", output.decode("utf-8"))  # rich's styles
    assert "┏" in text and "┃ action" in text  # rich's box
    assert f"text={LONG_SPEECH}" not in text  # its long cells wrap on a terminal


def test_an_outside_event_after_the_end_is_a_warning() -> None:
    """issue 19: `--event user_waves@500` on an 11 s presentation stretched it to 503 s
    without a word."""
    sample = str(SAMPLES / "interruption.mpml")
    runner = CliRunner()
    alone = json.loads(runner.invoke(main, ["simulate", sample, "--format", "json"]).stdout)
    late = runner.invoke(main, ["simulate", sample, "--event", "user_waves@500", "--no-color",
                                "--format", "json"])
    assert late.exit_code == 0
    assert json.loads(late.stdout)["duration"] > 500
    end = alone["duration"]
    assert (f"mpmlc: warning[T310]: outside event 'user_waves@500' comes after everything "
            f"has ended (at {end:.3f} s): the presentation waits {500 - end:.3f} s for it"
            in late.stderr)
    strict = runner.invoke(main, ["simulate", sample, "--event", "user_waves@500", "--strict",
                                  "--no-color"])
    assert strict.exit_code == 1
    inside = runner.invoke(main, ["simulate", sample, "--event", f"user_waves@{end - 0.2:.3f}",
                                  "--no-color"])
    assert inside.exit_code == 0 and "T310" not in inside.stderr


def test_cli_asks_for_one_blas_thread_unless_told() -> None:
    # numpy's OpenBLAS would start a thread per core at import (0.1 s CPU a run, for
    # nothing: the arrays are tiny matrices); a user's own setting is kept
    code = "import os, mpmlc.cli; print(os.environ['OPENBLAS_NUM_THREADS'])"
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "1"
    out = subprocess.run([sys.executable, "-c", code], env={**env, "OPENBLAS_NUM_THREADS": "3"},
                         capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "3"
