"""A seeded, deterministic fuzz campaign over validate, simulate, bake and lint-phases
(issue 18; docs/security.md, "Fuzzing").

Mutant i of seed S is a pure function of (S, i): its target (a document, or a library with
its BVH or glTF footage), its mutation kind, its command and its options. The campaign
imports mpmlc once and runs each mutant in a forked child (os.fork: no interpreter start,
and a crash, a hang or a leak stays in the child), with its stdout and stderr in files,
an alarm for time and an address-space limit. Each run is checked for:

- exit status 0 or 1 (never 3, a signal or anything else), no traceback, no
  "internal error";
- time (the alarm) and peak memory (the child's own ru_maxrss, from wait4);
- warnings on stderr (a numpy RuntimeWarning reaching the user);
- output files: present exactly after exit 0, and no temporary `.part` file left;
- spans: every diagnostic of a `--format json` report points inside its file (line,
  column and end, counted with CR, LF and CR LF as line ends, independently of mpmlc);
- JSON strictness: every JSON printed or written (reports, SARIF, `simulate --format json`,
  `--trace`, the glTF's JSON) parses without NaN or Infinity;
- leaked secrets: when the mutant still holds the password property, its value is in no
  output at all (stdout, stderr, files);
- the Khronos validator's verdict on baked GLBs, where cheap (a sample, after the run).

    .venv/bin/python tests/fuzz/fuzz_campaign.py --mutants 10000 --seed 18 --jobs 2

prints the mutants per command and kind, the wall time and the findings (each saved
with its files under --keep for replay).
"""

from __future__ import annotations

import argparse
import io
import json
import os
import random
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fuzz_mutators import MUTATORS  # beside this file (its folder is on sys.path)
from lxml import etree

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = sorted((ROOT / "samples" / "presentations").glob("*.mpml"))
LIBRARIES = ROOT / "tests" / "data" / "libraries"
SECRET = "hunter2"
TIME_LIMIT = 30  # seconds per mutant, on a loaded 2-core machine
MEMORY_LIMIT_MB = 1024  # peak resident set per mutant
ADDRESS_SPACE = 4 * 2**30  # above the parent's own: a runaway allocation fails, not the host

TINY = f"""<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="Tiny">
      <Entity type="human" name="yuki" resourcePath="girl">
        <Property name="position">0, 0, 0</Property>
        <Property name="agent_pwd">{SECRET}</Property>
        <StateParameter name="arousal" type="float" min="0" max="1" default="0.3">
          <BindParameter type="gesture" name="beat" slot="tempo" mapping="0.8, 0.1"/>
        </StateParameter>
      </Entity>
    </Scene>
  </Head>
  <Body startImmediately="main">
    <Task name="main" priority="0">
      <Action id="s1">yuki.speak("Hi there, look.")</Action>
      <Action start="s1:w2">yuki.gesture("beat", 0.5)</Action>
      <Action>yuki.setStateParameter("arousal", 0.9, 0.5)</Action>
      <Action>yuki.wait(0.2)</Action>
    </Task>
    <Task name="later" priority="5" startOn="poke">
      <Action>yuki.gesture("point")</Action>
    </Task>
    <Perception name="poke"/>
  </Body>
</MPML3D>
""".encode()

LIBRARY_DOC = b"""<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0"><Head><Scene name="L">
  <Entity type="human" name="yuki"><Resource type="motions">lib/library.xml</Resource>
  </Entity>
</Scene></Head>
<Body startImmediately="main"><Task name="main" priority="0">
  <Action>yuki.gesture("wave", 0.7)</Action><Action>yuki.wait(0.3)</Action>
</Task></Body></MPML3D>
"""

# what a mutant mutates: (target, file in the target, mutation kinds that fit it)
DOCUMENT_KINDS = ["byte", "xml", "action", "timeline"]
LIBRARY_FILES = {"clean.xml": {"library.xml": ["library", "byte", "xml"],
                               "footage/skel.bvh": ["bvh", "byte"],
                               "footage/wave_small.bvh": ["bvh", "byte"],
                               "footage/nod.bvh": ["bvh"]},
                 "clean_gltf.xml": {"library.xml": ["library", "byte"],
                                    "footage/wave.glb": ["gltf", "byte"],
                                    "footage/skel.glb": ["gltf", "byte"]}}


# a mutator that trips over its own seed (XML it cannot parse, JSON of the wrong shape)
# falls back to byte mutation, deterministically
_MUTATOR_ERRORS = (etree.XMLSyntaxError, ValueError, TypeError, AttributeError, KeyError,
                   IndexError)


@dataclass(frozen=True)
class Mutant:
    index: int
    kind: str  # the mutation kind
    command: str
    files: dict[str, bytes]  # relative path -> bytes, written into a fresh folder
    args: tuple[str, ...]
    outputs: tuple[str, ...]  # the output files the command is asked to write
    secret: bool  # the document still holds the password property intact
    json_stdout: bool  # stdout is a JSON document (report, SARIF, trace)


@dataclass
class Finding:
    mutant: Mutant
    check: str
    detail: str


@dataclass
class Report:
    mutants: int = 0
    commands: Counter[str] = field(default_factory=Counter)
    kinds: Counter[str] = field(default_factory=Counter)
    exits: Counter[int] = field(default_factory=Counter)
    findings: list[Finding] = field(default_factory=list)
    seconds: float = 0.0
    validated: int = 0  # GLBs given to the Khronos validator
    glbs: list[Path] = field(default_factory=list)


_INTACT_SECRET = re.compile(
    r"<Property\s+name=\"[^\"]*(?:password|passwd|pwd|secret|token)[^\"]*\"\s*>\s*"
    + SECRET + r"\s*</Property>", re.IGNORECASE)


def _library_files(name: str) -> dict[str, bytes]:
    files = {"library.xml": (LIBRARIES / name).read_bytes()}
    for path in sorted((LIBRARIES / "footage").iterdir()):
        files[f"footage/{path.name}"] = path.read_bytes()
    return files


_SEEDS: dict[str, Any] = {}


def _seeds() -> dict[str, Any]:
    if not _SEEDS:
        _SEEDS["documents"] = [TINY, *(p.read_bytes() for p in SAMPLES)]
        _SEEDS["libraries"] = {name: _library_files(name) for name in LIBRARY_FILES}
    return _SEEDS


def make_mutant(seed: int, index: int) -> Mutant:
    """Mutant `index` of campaign `seed`: the same every time."""
    rng = random.Random(f"mpmlc-fuzz:{seed}:{index}")
    seeds = _seeds()
    fmt = rng.choice(["text", "json", "sarif"])
    if rng.random() < 0.6:  # a document through validate, simulate or bake
        kind = rng.choice(DOCUMENT_KINDS)
        source = rng.choice(seeds["documents"][:1] * 3 + seeds["documents"][1:])
        try:
            data = MUTATORS[kind](source, rng)
        except _MUTATOR_ERRORS:
            kind, data = "byte", MUTATORS["byte"](source, rng)
        files = {"doc.mpml": data}
        command = rng.choice(["validate", "validate", "simulate", "bake", "bake"])
    else:  # a library (or its footage) through lint-phases or a bake that uses it
        name = rng.choice(sorted(LIBRARY_FILES))
        files = {f"lib/{k}": v for k, v in seeds["libraries"][name].items()}
        which = rng.choice(sorted(LIBRARY_FILES[name]))
        kind = rng.choice(LIBRARY_FILES[name][which])
        try:
            files[f"lib/{which}"] = MUTATORS[kind](files[f"lib/{which}"], rng)
        except _MUTATOR_ERRORS:
            kind = "byte"
            files[f"lib/{which}"] = MUTATORS["byte"](files[f"lib/{which}"], rng)
        files["doc.mpml"] = LIBRARY_DOC
        command = rng.choice(["lint-phases", "lint-phases", "bake"])
    outputs: tuple[str, ...] = ()
    json_stdout = False
    if command == "validate":
        args = ("validate", "doc.mpml", "--format", fmt)
        json_stdout = fmt != "text"
    elif command == "lint-phases":
        args = ("lint-phases", "lib/library.xml", "--format", fmt)
        json_stdout = fmt != "text"
    elif command == "simulate":
        fmt = rng.choice(["text", "json"])
        args = ("simulate", "doc.mpml", "--format", fmt, "--max-duration", "4000",
                "--event", "poke@0.5")
        json_stdout = fmt == "json"
    else:
        out = rng.choice(["out/o.glb", "out/o.glb", "out/o.gltf"])
        outputs = (out,)
        args = ("bake", "doc.mpml", "-o", out, "--fps", rng.choice(["2", "5"]),
                "--max-duration", "4000", "--event", "poke@0.5")
        if rng.random() < 0.5:
            outputs += ("out/t.json", "out/c.vtt")
            args += ("--trace", "out/t.json", "--captions", "out/c.vtt")
        if rng.random() < 0.2:
            args += ("--strict",)
        if rng.random() < 0.2:
            args += ("--tolerance", "0.01")
    secret = bool(_INTACT_SECRET.search(files["doc.mpml"].decode("utf-8", errors="replace")))
    return Mutant(index, kind, command, files, (*args, "--no-color", "--debug"), outputs,
                  secret, json_stdout)


# --- running a mutant in a forked child ------------------------------------------------

def _child(mutant: Mutant, folder: Path) -> None:
    """In the forked child: run the command with its streams in files; never returns."""
    code = 70
    try:
        os.chdir(folder)
        for fd, name in ((1, "stdout"), (2, "stderr")):
            handle = os.open(folder / f".{name}", os.O_WRONLY | os.O_CREAT | os.O_TRUNC, 0o600)
            os.dup2(handle, fd)
            os.close(handle)
        devnull = os.open(os.devnull, os.O_RDONLY)
        os.dup2(devnull, 0)
        sys.stdout = io.TextIOWrapper(io.FileIO(1, "w", closefd=False), encoding="utf-8")
        sys.stderr = io.TextIOWrapper(io.FileIO(2, "w", closefd=False), encoding="utf-8")
        sys.stdin = io.TextIOWrapper(io.FileIO(0, "r", closefd=False), encoding="utf-8")
        import warnings

        warnings.resetwarnings()
        warnings.simplefilter("default")  # a warning is printed, as a user would see it
        signal.signal(signal.SIGALRM, signal.SIG_DFL)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.SIG_DFL)
        signal.alarm(TIME_LIMIT)
        pages = int(Path("/proc/self/statm").read_text().split()[0])
        limit = pages * resource.getpagesize() + ADDRESS_SPACE
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
        from mpmlc.cli import main

        main.main(args=list(mutant.args), prog_name="mpmlc", standalone_mode=True)
        code = 0
    except SystemExit as exc:
        code = exc.code if isinstance(exc.code, int) else 1
    except BaseException:
        import traceback

        traceback.print_exc()
        code = 71
    finally:
        try:
            sys.stdout.flush()
            sys.stderr.flush()
        finally:
            os._exit(code)


def _lines(data: bytes) -> list[bytes]:
    """Lines ended by CR LF, LF or a lone CR (XML's line ends), without the final empty
    one: the independent count a span must fit."""
    lines = re.split(rb"\r\n|\r|\n", data)
    if lines and lines[-1] == b"":
        lines.pop()
    return lines


def _strict_json(text: str | bytes, what: str) -> Any:
    def refuse(constant: str) -> Any:
        raise ValueError(f"{what}: {constant} is not JSON")
    return json.loads(text, parse_constant=refuse)


def _check_spans(report: Any, folder: Path, mutant: Mutant, found: list[str]) -> None:
    diagnostics = report if isinstance(report, list) else []
    for d in diagnostics:
        span = d.get("span") or {}
        line = span.get("line") or 0
        if line <= 0:
            continue
        path = Path(span["file"])
        path = path if path.is_absolute() else folder / path
        try:
            data = path.read_bytes()
        except OSError:
            continue  # a file the command could not read (its span names only the file)
        lines = _lines(data)
        end_line, column = span.get("end_line") or line, span.get("column") or 1
        end_column = span.get("end_column") or column
        if line > max(len(lines), 1) or end_line > max(len(lines), 1) or end_line < line:
            found.append(f"span line {line}..{end_line} outside {path.name} "
                         f"({len(lines)} lines): {d['code']} {d['message'][:100]}")
            continue
        text = lines[line - 1] if lines else b""
        width = len(text.decode("utf-8", errors="replace"))
        if not 1 <= column <= max(width, len(text)) + 1:
            found.append(f"span column {column} outside line {line} of {path.name} "
                         f"({width} characters): {d['code']} {d['message'][:100]}")
        end_text = lines[end_line - 1] if lines else b""
        if end_column > max(len(end_text.decode("utf-8", errors="replace")),
                            len(end_text)) + 2:
            found.append(f"span end column {end_column} outside line {end_line} of "
                         f"{path.name}: {d['code']}")


def _gltf_json(data: bytes, name: str) -> Any:
    if name.endswith(".gltf"):
        return _strict_json(data, name)
    length = int.from_bytes(data[12:16], "little")
    return _strict_json(data[20:20 + length], name)


def check(mutant: Mutant, folder: Path, status: int, seconds: float, peak_mb: float
          ) -> list[str]:
    """Every check of the module docstring on one finished run; the failures, in words."""
    found: list[str] = []
    stdout = (folder / ".stdout").read_bytes()
    stderr = (folder / ".stderr").read_bytes()
    text = (stdout + stderr).decode("utf-8", errors="replace")
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        found.append("hang: still running after the time limit" if sig == signal.SIGALRM
                     else f"killed by signal {signal.Signals(sig).name}")
        return found
    code = os.WEXITSTATUS(status)
    if code not in (0, 1):
        found.append(f"exit {code}: {text[-1500:]}")
    if "Traceback" in text or "internal error" in text:
        found.append(f"traceback: {text[-1500:]}")
    warning = re.search(r"\b\w*Warning\b.*", stderr.decode("utf-8", errors="replace"))
    if warning:
        found.append(f"a warning reaches the user: {warning.group(0)[:200]}")
    if seconds > TIME_LIMIT:
        found.append(f"slow: {seconds:.1f} s")
    if peak_mb > MEMORY_LIMIT_MB:
        found.append(f"memory: {peak_mb:.0f} MB at the peak")
    for name in mutant.outputs:
        if (folder / name).exists() != (code == 0):
            found.append(f"output {name} {'missing after exit 0' if code == 0 else 'written'}"
                         f" (exit {code})")
    out = folder / "out"
    if out.is_dir():
        left = [p.name for p in out.iterdir() if p.name.endswith(".part") or ".part" in p.name]
        if left:
            found.append(f"temporary files left: {left}")
    try:
        if mutant.json_stdout and (code == 0 or stdout.strip()):
            report = _strict_json(stdout, "stdout")
            if mutant.args[0] != "simulate":
                if "--format" in mutant.args and mutant.args[mutant.args.index("--format")
                                                             + 1] == "sarif":
                    report = [{"code": r.get("ruleId"), "message": r["message"]["text"],
                               "span": _sarif_span(r)} for run in report["runs"]
                              for r in run["results"]]
                _check_spans(report, folder, mutant, found)
        if code == 0:
            for name in mutant.outputs:
                data = (folder / name).read_bytes()
                if name.endswith(".json"):
                    _strict_json(data, name)
                elif name.endswith((".glb", ".gltf")):
                    _gltf_json(data, name)
    except (ValueError, UnicodeDecodeError, KeyError, TypeError) as exc:
        found.append(f"JSON: {exc}"[:300])
    if mutant.secret:
        blobs = [stdout, stderr] + [(folder / n).read_bytes() for n in mutant.outputs
                                    if (folder / n).is_file()]
        if any(SECRET.encode() in blob for blob in blobs):
            found.append("the password property's value is in an output")
    return found


def _sarif_span(result: dict[str, Any]) -> dict[str, Any] | None:
    locations = result.get("locations") or []
    if not locations:
        return None
    physical = locations[0].get("physicalLocation", {})
    region = physical.get("region") or {}
    uri = physical.get("artifactLocation", {}).get("uri", "")
    if not region or not uri:
        return None
    from urllib.parse import unquote, urlparse

    path = unquote(urlparse(uri).path) if uri.startswith("file:") else unquote(uri)
    return {"file": path, "line": region.get("startLine", 0),
            "column": region.get("startColumn", 1), "end_line": region.get("endLine"),
            "end_column": region.get("endColumn")}


def _warm_up() -> None:
    """Import and prime what every child needs (the stages, the schemas), once."""
    import importlib

    for name in ("mpmlc.cli", "mpmlc.bake", "mpmlc.bake.evaluate", "mpmlc.bake.gltf_pack",
                 "mpmlc.bake.gltf_writer", "mpmlc.library.lint", "mpmlc.timeline",
                 "mpmlc.front.schema"):
        importlib.import_module(name)
    from mpmlc.library.reader import _fast_schema, _schema

    _fast_schema()
    _schema()


def run(seed: int, mutants: int, jobs: int = 1, start: int = 0, keep: Path | None = None,
        validate_glbs: int = 3) -> Report:
    """Run mutants start..start+mutants-1 of campaign `seed`, `jobs` children at a time."""
    _warm_up()
    report = Report()
    started = time.monotonic()
    running: dict[int, tuple[Mutant, Path, float]] = {}
    scratch = Path(tempfile.mkdtemp(prefix="mpmlc-fuzz-"))
    glb_folder = scratch / "glbs"
    glb_folder.mkdir()
    pending = iter(range(start, start + mutants))
    try:
        while True:
            while len(running) < jobs:
                index = next(pending, None)
                if index is None:
                    break
                mutant = make_mutant(seed, index)
                folder = scratch / f"m{index}"
                for name, data in mutant.files.items():
                    (folder / name).parent.mkdir(parents=True, exist_ok=True)
                    (folder / name).write_bytes(data)
                (folder / "out").mkdir()
                sys.stdout.flush()
                sys.stderr.flush()
                pid = os.fork()
                if pid == 0:
                    _child(mutant, folder)
                running[pid] = (mutant, folder, time.monotonic())
            if not running:
                break
            pid, status, usage = os.wait4(-1, 0)
            if pid not in running:
                continue
            mutant, folder, began = running.pop(pid)
            seconds = time.monotonic() - began
            report.mutants += 1
            report.commands[mutant.command] += 1
            report.kinds[mutant.kind] += 1
            if os.WIFEXITED(status):
                report.exits[os.WEXITSTATUS(status)] += 1
            for problem in check(mutant, folder, status, seconds, usage.ru_maxrss / 1024):
                report.findings.append(Finding(mutant, problem.split(":")[0], problem))
                if keep is not None:
                    _keep(mutant, folder, keep)
            glb = folder / "out" / "o.glb"
            if glb.is_file() and len(report.glbs) < validate_glbs and mutant.kind != "gltf":
                copy = glb_folder / f"m{mutant.index}.glb"
                shutil.copyfile(glb, copy)
                report.glbs.append(copy)
            if not any(f.mutant is mutant for f in report.findings):
                shutil.rmtree(folder, ignore_errors=True)
        for finding in _khronos(report.glbs):
            report.findings.append(finding)
        report.validated = len(report.glbs)
    finally:
        for pid in running:
            try:
                os.kill(pid, signal.SIGKILL)
                os.waitpid(pid, 0)
            except OSError:
                pass
        shutil.rmtree(scratch, ignore_errors=True)
    report.seconds = time.monotonic() - started
    return report


def _khronos(glbs: list[Path]) -> list[Finding]:
    """The Khronos validator on baked GLBs (none when node or the validator is absent)."""
    node = shutil.which("node")
    e2e = ROOT / "tests" / "e2e"
    if node is None or not (e2e / "node_modules" / "gltf-validator").is_dir():
        return []
    found = []
    for glb in glbs:
        proc = subprocess.run([node, str(e2e / "validate.mjs"), str(glb)], capture_output=True,
                              text=True, timeout=120, cwd=e2e, check=False)
        issues = json.loads(proc.stdout)["issues"] if proc.returncode == 0 else None
        if issues is None or issues["numErrors"]:
            index = int(glb.stem[1:])
            found.append(Finding(Mutant(index, "?", "bake", {}, (), (), False, False),
                                 "validator", f"Khronos validator: {issues or proc.stderr}"))
    return found


def _keep(mutant: Mutant, folder: Path, keep: Path) -> None:
    target = keep / f"m{mutant.index}"
    if not target.exists():
        shutil.copytree(folder, target)
        (target / "ARGS").write_text(" ".join(mutant.args) + "\n")


def summary(report: Report) -> str:
    lines = [(f"{report.mutants} mutants in {report.seconds:.1f} s "
              f"({report.mutants / max(report.seconds, 1e-9):.1f} a second); "
              f"{len(report.findings)} findings"),
             "per command: " + ", ".join(f"{k} {v}" for k, v in sorted(report.commands.items())),
             "per kind: " + ", ".join(f"{k} {v}" for k, v in sorted(report.kinds.items())),
             "exit codes: " + ", ".join(f"{k}: {v}" for k, v in sorted(report.exits.items())),
             f"GLBs checked by the Khronos validator: {report.validated}"]
    for f in report.findings[:50]:
        lines.append(f"  mutant {f.mutant.index} ({f.mutant.kind}, {f.mutant.command}): "
                     f"{f.detail[:600]}")
    return "\n".join(lines)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--mutants", type=int, default=10_000)
    parser.add_argument("--seed", type=int, default=18)
    parser.add_argument("--start", type=int, default=0, help="the first mutant's index")
    parser.add_argument("--jobs", type=int, default=1, help="children at a time")
    parser.add_argument("--keep", type=Path, help="copy each finding's files here")
    parser.add_argument("--validate", type=int, default=25,
                        help="baked GLBs to give the Khronos validator")
    options = parser.parse_args()
    report = run(options.seed, options.mutants, options.jobs, options.start, options.keep,
                 options.validate)
    print(summary(report))
    return 1 if report.findings else 0


if __name__ == "__main__":
    sys.exit(main())
