"""Hostile input, round two (issue 18): what a 36,000-mutant fuzz campaign found.

Each finding runs through the CLI and must give a precise diagnostic with exit 1 (or
work), never exit 3, a traceback, a numpy warning on stderr or a bad output file.
Hangs and memory findings run as real processes with a timeout (and a memory reading).
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pytest
from click.testing import CliRunner, Result

from mpmlc.cli import main

ROOT = Path(__file__).resolve().parents[2]
LIBRARIES = ROOT / "tests" / "data" / "libraries"


def cli(*args: str) -> Result:
    """The CLI in-process; exceptions are not caught, so a bug fails the test loudly."""
    result = CliRunner().invoke(main, [*args, "--no-color"], catch_exceptions=False)
    text = result.stdout + result.stderr
    assert "Traceback" not in text and "internal error" not in text, text[-3000:]
    assert "RuntimeWarning" not in text and "Warning:" not in text, text[-3000:]
    return result


def codes(result: Result) -> list[str]:
    """The diagnostic codes a text report shows, in order."""
    import re

    return re.findall(r"(?:error|warning|note)\[([A-Z]+\d+)\]", result.stderr)


def bvh_library(folder: Path, name: str = "clean.xml") -> Path:
    """A copy of a lint-clean BVH library (its footage too) in `folder`."""
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copytree(LIBRARIES / "footage", folder / "footage")
    path = folder / "library.xml"
    shutil.copyfile(LIBRARIES / name, path)
    return path


DOC = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0"><Head><Scene name="L">
  <Entity type="human" name="yuki"><Resource type="motions">lib/library.xml</Resource>
  </Entity>
</Scene></Head>
<Body startImmediately="main"><Task name="main" priority="0">
  <Action>yuki.gesture("wave", 0.7)</Action><Action>yuki.wait(0.5)</Action>
</Task></Body></MPML3D>
"""


def bvh_document(folder: Path) -> tuple[Path, Path]:
    """A document whose one agent uses a BVH library at folder/lib (no model: capsules)."""
    library = bvh_library(folder / "lib")
    doc = folder / "doc.mpml"
    doc.write_text(DOC, encoding="utf-8")
    return doc, library


def replace_in(path: Path, old: str, new: str, count: int = 1) -> None:
    text = path.read_text(encoding="utf-8")
    assert old in text, old
    path.write_text(text.replace(old, new, count), encoding="utf-8")


# --- internal errors (exit 3) ---------------------------------------------------------

def test_bvh_end_site_with_two_braces_is_lp002(tmp_path: Path) -> None:
    library = bvh_library(tmp_path)
    skel = tmp_path / "footage" / "skel.bvh"
    text = skel.read_text()
    at = text.index("End Site")
    brace = text.index("{", at)
    skel.write_text(text[:brace] + "{\n{" + text[brace + 1:])
    result = cli("lint-phases", str(library))
    assert result.exit_code == 1
    assert "LP002" in codes(result)
    assert "skel.bvh line 24" in result.stderr  # the second "{", on its own line


LONG = "x" * 300


@pytest.mark.parametrize("where", ["footage", "skeleton"])
def test_a_300_character_footage_name_is_lp002(tmp_path: Path, where: str) -> None:
    library = bvh_library(tmp_path)
    old = 'footage="footage/nod.bvh"' if where == "footage" else 'skeleton="footage/skel.bvh"'
    replace_in(library, old, old.split("=")[0] + f'="footage/{LONG}.bvh"')
    result = cli("lint-phases", str(library))
    assert result.exit_code == 1
    assert "LP002" in codes(result)
    assert "name is too long" in result.stderr


@pytest.mark.parametrize("resource", [
    f'<Resource type="motions">{LONG}.xml</Resource>',
    f'<Resource type="model">{LONG}.glb</Resource>',
    f'<Resource type="model">{LONG}</Resource>',
    f'<Resource type="model">dir/{LONG}/girl.glb</Resource>',
])
def test_a_300_character_resource_name_is_s250(tmp_path: Path, resource: str) -> None:
    doc = tmp_path / "doc.mpml"
    doc.write_text(DOC.replace('<Resource type="motions">lib/library.xml</Resource>',
                               resource), encoding="utf-8")
    result = cli("validate", str(doc))
    assert result.exit_code == 1
    assert codes(result)[0] == "S250"
    assert "name is too long" in result.stderr


def test_a_short_unknown_name_still_says_where_it_was_looked_for(tmp_path: Path) -> None:
    doc = tmp_path / "doc.mpml"
    doc.write_text(DOC.replace('name="yuki">', 'name="yuki" resourcePath="boy">'),
                   encoding="utf-8")
    result = cli("validate", str(doc))
    assert "S250" in codes(result)
    assert "the model 'boy' is not found" in result.stderr
    assert "too long" not in result.stderr and "hint: looked for" in result.stderr


def test_a_300_character_bare_model_name_is_s250(tmp_path: Path) -> None:
    doc = tmp_path / "doc.mpml"
    doc.write_text(DOC.replace('name="yuki">', f'name="yuki" resourcePath="{LONG}">'),
                   encoding="utf-8")
    result = cli("validate", str(doc))
    assert result.exit_code == 1
    assert "S250" in codes(result)
    assert "name is too long" in result.stderr


@pytest.mark.parametrize("number", ["1e", "1E+", "1e-", "1.e", ".e1"])
@pytest.mark.parametrize("where", ["time", "transitionRate", "skeletonScale", "scale"])
def test_library_numbers_python_cannot_read_are_lp001(tmp_path: Path, number: str,
                                                      where: str) -> None:
    library = bvh_library(tmp_path)
    if where == "time":
        replace_in(library, '<Boundary time="0.5"/>', f'<Boundary time="{number}"/>')
    elif where == "scale":
        replace_in(library, 'footage="footage/nod.bvh"',
                   f'footage="footage/nod.bvh" scale="{number}"')
    elif where == "skeletonScale":
        replace_in(library, 'transitionRate="0.5"',
                   f'transitionRate="0.5" skeletonScale="{number}"')
    else:
        replace_in(library, 'transitionRate="0.5"', f'transitionRate="{number}"')
    result = cli("lint-phases", str(library))
    assert result.exit_code == 1, result.stderr
    assert codes(result)[0] == "LP001"
    assert f"'{number}'" in result.stderr


STATE_DOC = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0"><Head><Scene name="T">
<Entity type="human" name="yuki" resourcePath="girl">
<StateParameter name="arousal" type="{type}" min="{min}" max="{max}" default="{default}">
<BindParameter type="gesture" name="beat" slot="tempo" mapping="{mapping}"/>
</StateParameter>
</Entity></Scene></Head>
<Body startImmediately="main"><Task name="main" priority="0">
<Action>yuki.setStateParameter("arousal", {to}, 2)</Action>
<Action>yuki.gesture("beat")</Action>
</Task></Body></MPML3D>
"""


def state_doc(folder: Path, type: str = "float", min: str = "0", max: str = "1",
              default: str = "0", to: str = "1", mapping: str = "0, 1") -> Path:
    path = folder / "state.mpml"
    path.write_text(STATE_DOC.format(type=type, min=min, max=max, default=default, to=to,
                                     mapping=mapping), encoding="utf-8")
    return path


@pytest.mark.parametrize("type", ["int", "float"])
@pytest.mark.parametrize("bound", ["1.8e308", "1e309", "9" * 5000, "-1e309"])
def test_a_state_parameter_bound_beyond_float_range_is_s216(tmp_path: Path, type: str,
                                                             bound: str) -> None:
    lo, hi = (bound, "1") if bound.startswith("-") else ("0", bound)
    result = cli("validate", str(state_doc(tmp_path, type, lo, hi, to="0")))
    assert result.exit_code == 1, result.stderr
    assert "S216" in codes(result)
    assert "finite" in result.stderr


def test_a_ramp_across_the_whole_float_range_stays_finite(tmp_path: Path) -> None:
    doc = state_doc(tmp_path, min="-1e308", max="1e308", default="-1e308", to="1e308")
    result = cli("simulate", str(doc))
    assert result.exit_code == 0, result.stderr
    assert "nan" not in result.stdout and "inf" not in result.stdout
    result = cli("simulate", str(doc), "--format", "json")
    assert result.exit_code == 0, result.stderr
    rows = json.loads(result.stdout, parse_constant=lambda c: pytest.fail(c))
    start = next(r for r in rows["events"] if r["event"] == "start" and r.get("verb") ==
                 "gesture")
    # the beat's tempo adverb: mapping 0 * x + 1 at every state value, finite
    assert start["adverb:tempo"] == 1.0
    out = tmp_path / "o.glb"
    result = cli("bake", str(doc), "-o", str(out), "--fps", "5", "--trace",
                 str(tmp_path / "t.json"))
    assert result.exit_code == 0, result.stderr
    json.loads((tmp_path / "t.json").read_text(), parse_constant=lambda c: pytest.fail(c))


def test_a_ramp_between_huge_values_through_a_polynomial_mapping(tmp_path: Path) -> None:
    doc = state_doc(tmp_path, min="-1e308", max="1e308", default="-1e308", to="1e308",
                    mapping="1, 0, 0")  # tempo = value squared: overflows float64
    result = cli("simulate", str(doc), "--format", "json")
    assert result.exit_code == 0, result.stderr
    json.loads(result.stdout, parse_constant=lambda c: pytest.fail(c))


def one_joint_bvh(scale: float = 1.0) -> str:
    return ("HIERARCHY\nROOT Hips\n{\n  OFFSET 0 0 0\n  CHANNELS 3 Zrotation Xrotation "
            "Yrotation\n  End Site\n  {\n    OFFSET 0 10 0\n  }\n}\nMOTION\nFrames: 2\n"
            "Frame Time: 1\n0 0 0\n0 0 0\n")


@pytest.mark.parametrize("case", ["one_joint", "tiny_bones"])
def test_a_skeleton_without_any_visible_bone_bakes(tmp_path: Path, case: str) -> None:
    doc, library = bvh_document(tmp_path)
    if case == "one_joint":
        (library.parent / "footage" / "one.bvh").write_text(one_joint_bvh())
        library.write_text(
            '<?xml version="1.0" encoding="UTF-8"?>\n<MotionLibrary version="1.0" '
            'skeleton="footage/one.bvh">\n<Motion name="wave" kind="gesture">\n'
            '<Adverb name="size" min="0" max="1" default="0.5"/>\n<Phase name="a"/>'
            '<Phase name="b"/><Phase name="c"/>\n<Sample name="s" footage="footage/one.bvh"'
            ' position="0.5">\n<Boundary time="0"/><Boundary time="0.3"/><Boundary '
            'time="0.6"/><Boundary time="1"/></Sample></Motion></MotionLibrary>\n')
    else:
        replace_in(library, 'transitionRate="0.5"', 'transitionRate="0.5" '
                   'skeletonScale="1e-6"')
    lint = cli("lint-phases", str(library))
    out = tmp_path / "o.glb"
    result = cli("bake", str(doc), "-o", str(out), "--fps", "5")
    if lint.exit_code == 0:
        assert result.exit_code == 0, result.stderr
        data = out.read_bytes()
        assert data[:4] == b"glTF"
        length = int.from_bytes(data[12:16], "little")
        gltf = json.loads(data[20:20 + length])
        assert gltf["skins"] and gltf["meshes"][0]["primitives"]  # a marker capsule
        issues = khronos(out)
        assert issues["numErrors"] == 0, issues["messages"]
    else:
        assert result.exit_code == 1 and not out.exists()


def khronos(path: Path) -> dict:
    """The Khronos glTF validator's issues for a file (skipped when it is not installed)."""
    node = shutil.which("node")
    e2e = ROOT / "tests" / "e2e"
    if node is None or not (e2e / "node_modules" / "gltf-validator").is_dir():
        pytest.skip("the Khronos glTF validator is not installed (npm ci in tests/e2e)")
    proc = subprocess.run([node, str(e2e / "validate.mjs"), str(path)], capture_output=True,
                          text=True, timeout=120, cwd=e2e, check=True)
    issues: dict = json.loads(proc.stdout)["issues"]
    return issues


# --- glTF footage -----------------------------------------------------------------

def gltf_library(folder: Path) -> Path:
    folder.mkdir(parents=True, exist_ok=True)
    shutil.copytree(LIBRARIES / "footage", folder / "footage")
    path = folder / "library.xml"
    shutil.copyfile(LIBRARIES / "clean_gltf.xml", path)
    return path


def glb_parts(data: bytes) -> tuple[dict, bytes]:
    length = int.from_bytes(data[12:16], "little")
    doc = json.loads(data[20:20 + length])
    return doc, data[20 + length + 8:]


def glb(doc: dict, binary: bytes) -> bytes:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    binary += b"\0" * (-len(binary) % 4)
    total = 12 + 8 + len(text) + 8 + len(binary)
    return (b"glTF" + (2).to_bytes(4, "little") + total.to_bytes(4, "little")
            + len(text).to_bytes(4, "little") + b"JSON" + text
            + len(binary).to_bytes(4, "little") + b"BIN\0" + binary)


def edit_glb(path: Path, change: object) -> None:
    doc, binary = glb_parts(path.read_bytes())
    change(doc)  # type: ignore[operator]
    path.write_bytes(glb(doc, binary))


@pytest.mark.parametrize("count", [2 ** 31, 2 ** 64, True, 1.5, -1])
def test_a_gltf_accessor_count_that_is_huge_or_not_an_integer_is_lp002(
        tmp_path: Path, count: object) -> None:
    library = gltf_library(tmp_path)

    def change(doc: dict) -> None:
        for accessor in doc["accessors"]:
            accessor["count"] = count
    edit_glb(tmp_path / "footage" / "wave.glb", change)
    result = cli("lint-phases", str(library))
    assert result.exit_code == 1, result.stderr
    assert "LP002" in codes(result)
    assert "count" in result.stderr


@pytest.mark.parametrize("where", ["buffers", "nodes", "accessors", "channels", "target"])
def test_a_gltf_list_holding_null_is_lp002(tmp_path: Path, where: str) -> None:
    """Found by the campaign (mutants 1970 and 5429 of seed 18): exit 3 before."""
    library = gltf_library(tmp_path)

    def change(doc: dict) -> None:
        if where == "channels":
            doc["animations"][0]["channels"][0] = None
        elif where == "target":
            doc["animations"][0]["channels"][0]["target"] = [1]
        else:
            doc[where][0] = None
    edit_glb(tmp_path / "footage" / "wave.glb", change)
    result = cli("lint-phases", str(library))
    assert result.exit_code == 1, result.stderr
    assert "LP002" in codes(result)
    assert "not a list of objects" in result.stderr or "not an object" in result.stderr


def test_gltf_nodes_that_are_each_others_child_are_lp002(tmp_path: Path) -> None:
    library = gltf_library(tmp_path)
    path = tmp_path / "footage" / "skel.glb"
    doc, binary = glb_parts(path.read_bytes())
    skin_root = doc["skins"][0]["joints"][0]
    a, b = len(doc["nodes"]), len(doc["nodes"]) + 1
    doc["nodes"] += [{"name": "A", "children": [b]}, {"name": "B", "children": [a, skin_root]}]
    path.write_bytes(glb(doc, binary))
    started = time.monotonic()
    result = cli("lint-phases", str(library))
    assert time.monotonic() - started < 20
    assert result.exit_code == 1, result.stderr
    assert "LP002" in codes(result)
    assert "cycle" in result.stderr


# --- hangs and memory (real processes) -----------------------------------------------

# Linux counts the resident set of the process a child is forked from into the child's
# ru_maxrss (exec keeps the high-water mark of the mm it replaces): forked from this test
# run, hundreds of MB late in the suite, mpmlc would seem to use as much. So a small
# launcher forks it and writes its peak (kB) to a file.
_LAUNCH = ("import os, subprocess, sys\n"
           "child = subprocess.Popen(sys.argv[2:])\n"
           "_, status, usage = os.wait4(child.pid, 0)\n"
           "with open(sys.argv[1], 'w') as f:\n"
           "    f.write(str(usage.ru_maxrss))\n"
           "sys.exit(os.waitstatus_to_exitcode(status) % 256)\n")


def run_process(args: list[str], timeout: float) -> tuple[int, str, float, float]:
    """(exit code, stderr, seconds, peak resident MB) of `python -m mpmlc ARGS`."""
    import signal
    import tempfile
    import threading

    fd, peak_file = tempfile.mkstemp(suffix=".maxrss")
    os.close(fd)
    started = time.monotonic()
    process = subprocess.Popen([sys.executable, "-c", _LAUNCH, peak_file, sys.executable, "-m",
                                "mpmlc", *args, "--no-color"],
                               stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                               env={**os.environ, "COLUMNS": "200"}, start_new_session=True)
    assert process.stderr is not None
    timer = threading.Timer(timeout, os.killpg, (process.pid, signal.SIGKILL))
    timer.start()
    try:
        with process.stderr:
            stderr = process.stderr.read().decode()
        process.wait()
    finally:
        timer.cancel()
        peak = Path(peak_file).read_text()
        os.unlink(peak_file)
    seconds = time.monotonic() - started
    if process.returncode == -9 and seconds >= timeout:
        pytest.fail(f"{args[0]} still running after {timeout} s")
    return process.returncode, stderr, seconds, int(peak or 0) / 1024


def test_the_peak_is_mpmlc_s_own_not_the_test_run_s() -> None:
    ballast = bytearray(300 * 1024 * 1024)
    ballast[::4096] = b"\1" * len(ballast[::4096])  # resident, not just reserved
    code, stderr, _seconds, peak = run_process(["describe", "girl"], timeout=60)
    assert code == 0, stderr
    assert peak < 150, peak  # it was the test run's size: more than 300 MB
    del ballast


def signalling_storm(tasks: int, per_task: int, wait: float = 0.001) -> str:
    """`tasks` tasks, each waking `per_task` others and then waiting `wait` seconds."""
    perceptions = "".join(f'<Perception name="p{i}"/>' for i in range(tasks))
    bodies = []
    for i in range(tasks):
        calls = "".join(f'<Action>yuki.signal("p{(i + k) % tasks}")</Action>'
                        for k in range(1, per_task + 1))
        bodies.append(f'<Task name="t{i}" priority="{i}" startOn="p{i}">{calls}'
                      f'<Action>yuki.wait({wait})</Action></Task>')
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<MPML3D version="1.0"><Head>'
            '<Scene name="S"><Entity type="human" name="yuki" resourcePath="girl"/></Scene>'
            '</Head><Body startImmediately="t0">' + "".join(bodies) + perceptions +
            "</Body></MPML3D>\n")


@pytest.mark.slow
@pytest.mark.parametrize("tasks, per_task, wait, limit", [(30, 3, 1, "3600"),
                                                         (60, 2, 20, "86400"),
                                                         (60, 8, 0.001, "86400")])
def test_a_signalling_storm_fails_fast(tmp_path: Path, tasks: int, per_task: int,
                                       wait: float, limit: str) -> None:
    doc = tmp_path / "storm.mpml"
    doc.write_text(signalling_storm(tasks, per_task, wait), encoding="utf-8")
    code, stderr, seconds, peak = run_process(["simulate", str(doc), "--max-duration", limit],
                                              timeout=60)
    assert code == 1, stderr[-2000:]
    assert "T30" in stderr and "Traceback" not in stderr
    assert seconds < 10, seconds  # on a loaded 2-core machine; it took up to 40 s
    assert peak < 400, peak


def long_bake_document(agents: int, seconds: int) -> str:
    entities = "".join(f'<Entity type="human" name="a{i}" resourcePath="girl"/>'
                       for i in range(agents))
    tasks = "".join(f'<Task name="t{i}" priority="0"><Action>a{i}.wait({seconds})</Action>'
                    "</Task>" for i in range(agents))
    start = " ".join(f"t{i}" for i in range(agents))
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<MPML3D version="1.0"><Head><Scene '
            f'name="S">{entities}</Scene></Head><Body startImmediately="{start}">'
            f"{tasks}</Body></MPML3D>\n")


@pytest.mark.slow
def test_a_long_multi_agent_bake_stays_under_1_gb(tmp_path: Path) -> None:
    doc = tmp_path / "long.mpml"
    doc.write_text(long_bake_document(4, 3590), encoding="utf-8")
    out = tmp_path / "o.glb"
    code, stderr, _seconds, peak = run_process(["bake", str(doc), "-o", str(out)],
                                              timeout=300)
    assert peak < 1024, peak
    if code == 0:
        assert out.stat().st_size < 256 * 1024 * 1024
    else:
        assert code == 1 and "G504" in stderr and not out.exists(), stderr[-2000:]


@pytest.mark.slow
def test_a_long_bake_at_240_fps_is_refused_before_it_starts(tmp_path: Path) -> None:
    doc = tmp_path / "long.mpml"
    doc.write_text(long_bake_document(4, 3590), encoding="utf-8")
    out = tmp_path / "o.glb"
    code, stderr, _seconds, peak = run_process(["bake", str(doc), "-o", str(out),
                                               "--fps", "240"], timeout=120)
    assert code == 1 and "G504" in stderr, stderr[-2000:]
    assert "GB" in stderr or "MB" in stderr  # the limit is said in memory and size
    assert not out.exists()
    assert peak < 1024, peak


# --- wrong outputs and exit statuses ------------------------------------------------

TINY = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0"><Head><Scene name="T">
<Entity type="human" name="yuki" resourcePath="girl"/></Scene></Head>
<Body startImmediately="main"><Task name="main" priority="0">
<Action>yuki.speak("hello there")</Action>{extra}</Task>{task}</Body></MPML3D>
"""


@pytest.mark.parametrize("flags", [("-o", "o.glb", "--captions", "o.glb"),
                                   ("-o", "o.glb", "--trace", "o.glb"),
                                   ("-o", "o.glb", "--trace", "t.json", "--captions",
                                    "./t.json"),
                                   ("-o", "o.gltf", "--captions", "doc.mpml"),
                                   ("-o", "o.glb", "--trace", "doc.mpml")])
def test_two_outputs_on_one_path_or_on_the_input_is_a_usage_error(
        tmp_path: Path, flags: tuple[str, ...], monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.chdir(tmp_path)
    doc = tmp_path / "doc.mpml"
    doc.write_text(TINY.format(extra="", task=""), encoding="utf-8")
    before = doc.read_bytes()
    result = cli("bake", "doc.mpml", *flags)
    assert result.exit_code == 2, result.stderr
    assert "same file" in result.stderr or "the input" in result.stderr
    assert doc.read_bytes() == before
    assert sorted(p.name for p in tmp_path.iterdir()) == ["doc.mpml"]


def test_an_output_on_the_input_through_another_spelling(tmp_path: Path) -> None:
    doc = tmp_path / "doc.gltf.mpml"
    doc.write_text(TINY.format(extra="", task=""), encoding="utf-8")
    (tmp_path / "sub").mkdir()
    result = cli("bake", str(doc), "-o", str(tmp_path / "o.glb"), "--trace",
                 str(tmp_path / "sub" / ".." / "doc.gltf.mpml"))
    assert result.exit_code == 2
    assert not (tmp_path / "o.glb").exists()


def test_strict_bake_with_a_warning_writes_nothing(tmp_path: Path) -> None:
    doc = tmp_path / "doc.mpml"
    # an adverb beyond its range: S222, a warning (S211 was one until #19 made it an error)
    doc.write_text(TINY.format(extra='<Action>yuki.gesture("show_size", 1.5)</Action>',
                               task=""), encoding="utf-8")
    out, trace, captions = tmp_path / "o.glb", tmp_path / "t.json", tmp_path / "c.vtt"
    trace.write_text("old trace")
    args = ["bake", str(doc), "-o", str(out), "--trace", str(trace), "--captions",
            str(captions), "--fps", "5"]
    plain = cli(*args)
    assert plain.exit_code == 0 and out.exists(), plain.stderr
    assert codes(plain) == ["S222"]
    out.unlink()
    captions.unlink()
    trace.write_text("old trace")
    strict = cli(*args, "--strict")
    assert strict.exit_code == 1
    assert codes(strict) == ["S222"]
    assert not out.exists() and not captions.exists()
    assert trace.read_text() == "old trace"


@pytest.mark.parametrize("scale", ["1e300", "1e308", "1e38"])
def test_a_sample_scale_whose_metres_overflow_float32_is_an_error(tmp_path: Path,
                                                                   scale: str) -> None:
    doc, library = bvh_document(tmp_path)
    replace_in(library, 'footage="footage/wave_small.bvh"',
               f'footage="footage/wave_small.bvh" scale="{scale}"')
    lint = cli("lint-phases", str(library))
    assert lint.exit_code == 1, lint.stderr
    assert "LP041" in codes(lint)
    assert "float32" in lint.stderr
    simulate = cli("simulate", str(doc))
    assert simulate.exit_code == 1
    assert "T302" not in codes(simulate)
    assert "LP041" in codes(simulate) or "S252" in codes(simulate)
    out = tmp_path / "o.glb"
    assert cli("bake", str(doc), "-o", str(out)).exit_code == 1 and not out.exists()


def test_a_skeleton_scale_whose_metres_overflow_float32_is_an_error(tmp_path: Path) -> None:
    library = bvh_library(tmp_path)
    replace_in(library, 'transitionRate="0.5"', 'transitionRate="0.5" skeletonScale="1e37"')
    lint = cli("lint-phases", str(library))
    assert lint.exit_code == 1, lint.stderr
    assert "float32" in lint.stderr


# --- positions and secrets ---------------------------------------------------------

BROKEN = ['<?xml version="1.0" encoding="UTF-8"?>', '<MPML3D version="1.0">', "<Head>",
          '<Scene name="x">', '<Entity type="human" name="yuki" resourcePath="girl">',
          '<Property name="color">blue</Propertyy>', "</Entity></Scene></Head>",
          "<Body/></MPML3D>", ""]


@pytest.mark.parametrize("end", ["\n", "\r\n", "\r"])
def test_x103_line_and_column_for_every_line_end(tmp_path: Path, end: str) -> None:
    doc = tmp_path / "doc.mpml"
    doc.write_bytes(end.join(BROKEN).encode())
    result = cli("validate", str(doc))
    assert result.exit_code == 1
    assert f"doc.mpml:6:{len(BROKEN[5]) + 1}: error[X103]" in result.stderr, result.stderr
    assert "    6 | <Property name=\"color\">blue</Propertyy>\n" in result.stderr


@pytest.mark.parametrize("end", ["\n", "\r\n", "\r"])
def test_x102_line_for_every_line_end(tmp_path: Path, end: str) -> None:
    doc = tmp_path / "doc.mpml"
    lines = [line.encode() for line in BROKEN]
    lines[5] = b'<Property name="color">bl\xffue</Property>'
    doc.write_bytes(end.encode().join(lines))
    result = cli("validate", str(doc))
    assert result.exit_code == 1
    assert "doc.mpml:6:26: error[X102]" in result.stderr, result.stderr


@pytest.mark.parametrize("end", ["\n", "\r\n", "\r"])
def test_lp001_line_for_every_line_end(tmp_path: Path, end: str) -> None:
    library = bvh_library(tmp_path)
    lines = library.read_text().split("\n")
    lines[5] = lines[5].replace('<Phase name="prepare"/>', '<Phase name="prepare">')
    library.write_bytes(end.join(lines).encode())
    result = cli("lint-phases", str(library))
    assert result.exit_code == 1
    assert codes(result) == ["LP001"]
    header = next(line for line in result.stderr.splitlines() if "error[LP001]" in line)
    line_number = int(header.split("library.xml:")[1].split(":")[0])
    # an unclosed <Phase> is reported where libxml2 notices: the </Motion> of line 16
    assert line_number == 16, result.stderr
    assert "\n   16 |   </Motion>\n" in result.stderr, result.stderr


@pytest.mark.parametrize("end", ["\n", "\r\n", "\r"])
def test_a_bvh_error_line_for_every_line_end(tmp_path: Path, end: str) -> None:
    library = bvh_library(tmp_path)
    skel = tmp_path / "footage" / "skel.bvh"
    lines = skel.read_text().split("\n")
    assert "CHANNELS 3" in lines[8]
    lines[8] = lines[8].replace("CHANNELS 3", "CHANNELS 4")
    skel.write_bytes(end.join(lines).encode())
    result = cli("lint-phases", str(library))
    assert result.exit_code == 1
    assert "skel.bvh line 9:" in result.stderr, result.stderr


@pytest.mark.parametrize("char", ["\u2028", "\u2029", "\u0085", "\x0b", "\x0c", "\x1c",
                                  "\x1d", "\x1e"])
def test_the_source_line_under_a_diagnostic_after_odd_separators(tmp_path: Path,
                                                                  char: str) -> None:
    lines = list(BROKEN)
    lines[2] = f"<Head><!-- a{char}b -->"
    doc = tmp_path / "doc.mpml"
    doc.write_bytes("\n".join(lines).encode())
    result = cli("validate", str(doc))
    assert result.exit_code == 1
    header = next(line for line in result.stderr.splitlines() if "error[" in line)
    number = int(header.split("doc.mpml:")[1].split(":")[0])
    if char < " ":  # XML 1.0 forbids the C0 controls: the comment's line is wrong
        assert number == 3
        assert "    3 | <Head><!-- a" in result.stderr
    else:
        assert number == 6
        assert "    6 | <Property name=\"color\">blue</Propertyy>\n" in result.stderr


@pytest.mark.parametrize("end", ["\n", "\r"])
def test_a_password_is_masked_in_a_document_that_does_not_parse(tmp_path: Path,
                                                                 end: str) -> None:
    lines = list(BROKEN)
    lines[5] = '<Property name="agent_pwd">hunter2</Propertyy>'
    doc = tmp_path / "doc.mpml"
    doc.write_bytes(end.join(lines).encode())
    for fmt in ("text", "json", "sarif"):
        result = cli("validate", str(doc), "--format", fmt)
        assert result.exit_code == 1
        assert "hunter2" not in result.stdout + result.stderr
    assert "*******" in cli("validate", str(doc)).stderr


def test_a_password_is_masked_in_a_document_that_is_not_utf8(tmp_path: Path) -> None:
    """Found by the campaign (mutant 129 of seed 18): X102 showed the line in clear."""
    lines = [line.encode() for line in BROKEN]
    lines[5] = b'<Property name="agent_pwd">hunter2</Property><x>\xff</x>'
    doc = tmp_path / "doc.mpml"
    doc.write_bytes(b"\n".join(lines))
    result = cli("validate", str(doc))
    assert result.exit_code == 1 and codes(result) == ["X102"]
    assert "hunter2" not in result.stderr and "*******" in result.stderr


def test_a_password_attribute_spelling_is_masked_before_the_parse(tmp_path: Path) -> None:
    lines = list(BROKEN)
    lines[5] = "<Property name='Secret_Token' >s3cr3t&amp;x</Property><x"
    doc = tmp_path / "doc.mpml"
    doc.write_bytes("\n".join(lines).encode())
    result = cli("validate", str(doc))
    assert result.exit_code == 1
    assert "s3cr3t" not in result.stderr


def test_premature_end_points_into_the_file(tmp_path: Path) -> None:
    doc = tmp_path / "doc.mpml"
    doc.write_text("\n".join(BROKEN[:4]) + "\n", encoding="utf-8")
    result = cli("validate", str(doc))
    assert result.exit_code == 1
    assert f"doc.mpml:4:{len(BROKEN[3]) + 1}: error[X103]" in result.stderr, result.stderr
    assert '    4 | <Scene name="x">' in result.stderr


def test_lp001_messages_are_reworded_and_one_line(tmp_path: Path) -> None:
    library = bvh_library(tmp_path)
    text = library.read_text()
    library.write_text(text.replace('<Phase name="up"/>', '<Phase name="up" x="1" x="2"/>'))
    result = cli("lint-phases", str(library), "--format", "json")
    assert result.exit_code == 1
    diagnostics = json.loads(result.stdout)
    messages = [d["message"] for d in diagnostics]
    assert messages == ["the XML is not well-formed: the attribute 'x' is given twice"]
    library.write_bytes(b"<MotionLibrary>\n<a>\x01secret-content\n</a>\n")
    result = cli("lint-phases", str(library), "--format", "json")
    message = json.loads(result.stdout)[0]["message"]
    assert "\n" not in message and "secret-content" not in message, message
