"""Fuzzing (issue 8): mutated documents, libraries and footage through validate, simulate,
lint-phases and bake. The property, for every input: the exit code is 0 or 1 (never 3, an
internal error), no traceback is printed, an output file exists only after exit 0, and no
temporary file is left in the output folder.

Mutations are byte-level (bit flips, deletions, insertions of XML-significant, numeric and
typographic snippets, truncation, duplication) and structure-level (delete, duplicate or
reorder elements; odd attribute values and texts). In CI each target runs
MPMLC_FUZZ_EXAMPLES examples (default 30), derandomized so a run is reproducible; set the
variable (e.g. MPMLC_FUZZ_EXAMPLES=2000) for a longer, randomized run (docs/security.md).
"""

from __future__ import annotations

import copy
import os
import shutil
import signal
import tempfile
from collections.abc import Iterator
from contextlib import contextmanager
from pathlib import Path

import pytest
from click.testing import CliRunner
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from lxml import etree

from mpmlc.cli import main

pytestmark = pytest.mark.slow  # many whole runs on mutated documents

ROOT = Path(__file__).resolve().parents[2]
SAMPLES = sorted((ROOT / "samples" / "presentations").glob("*.mpml"))
LIBRARIES = ROOT / "tests" / "data" / "libraries"

_LONG = "MPMLC_FUZZ_EXAMPLES" in os.environ
FUZZ = settings(max_examples=int(os.environ.get("MPMLC_FUZZ_EXAMPLES", "30")), deadline=None,
                derandomize=not _LONG, database=None, print_blob=_LONG,
                suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large,
                                       HealthCheck.filter_too_much])

TYPOGRAPHIC = ["\u201c", "\u201d", "\u2018", "\u2019", "\u2013", "\u2014", "\u00a0", "\u200b",
               "\u2026", "\ufeff", "\u2028"]
SNIPPETS = [b"\x00", b"\xff", b"\xc3", b"\xed\xa0\x80", b"&", b"&amp;", b"&#0;", b"&#x1F600;",
            b"<", b">", b"</", b"/>", b'"', b"'", b"]]>", b"<!--", b"<![CDATA[", b"<?x?>",
            b"<!DOCTYPE x>", b"nan", b"inf", b"-1", b"-0", b"0", b"1e308", b"1e-320",
            b"9" * 40, b"..", b"/", b"\r\n", b"\t", b" ", b",", b":", b"+", b"e",
            *[t.encode() for t in TYPOGRAPHIC]]
ODD_VALUES = ["", " ", "nan", "NaN", "inf", "-INF", "-1", "0", "-0", "0.0001", "1e308",
              "-1e308", "1e-320", "9" * 60, "0x10", "1,2", "1 2 3", "a:b", "s1:w0",
              "s1:w999", "s1:start+1", "s1:end-0.5", "intro", "beat", "yuki", "girl",
              "../../x", "/etc/passwd", "\u00fc", "\u201cx\u201d", "true", "stroke", "x" * 300]
ODD_TEXTS = [*ODD_VALUES, 'yuki.gesture("beat", 1e308)', "yuki.wait(1e308)",
                          "yuki.wait(86400)", 'yuki.speak("hunter2")',
                          "yuki.speak(\u201cx\u201d)", 'yuki.setStateParameter("arousal", nan)',
                          'yuki.setStateParameter("arousal", 1, 1e-300)',
                          'yuki.signal("nobody")', 'ken.gesture("hello")', "yuki.gesture()",
                          'yuki.speak("a", seconds=0)', 'yuki.gesture("point", 1, 2, 3)',
                          'yuki.gesture("beat", tempo=0)', "yuki.write()"]
ATTRIBUTES = ["name", "type", "priority", "start", "startOn", "startImmediately", "id", "align",
              "min", "max", "default", "mapping", "slot", "resourcePath", "version",
              "footage", "skeleton", "position", "animation", "time", "kind", "loop", "vital",
              "hold", "transitionRate", "skeletonScale", "scale"]

BYTE_OPS = ["flip", "delete", "insert", "truncate", "duplicate", "typography"]
TREE_OPS = ["delete", "duplicate", "move", "attribute", "drop_attribute", "text"]


@st.composite
def byte_mutation(draw: st.DrawFn, seed: bytes) -> bytes:
    data = bytearray(seed)
    for _ in range(draw(st.integers(1, 4))):
        op = draw(st.sampled_from(BYTE_OPS))
        size = len(data)
        at = draw(st.integers(0, max(size - 1, 0)))
        if op == "flip" and size:
            data[at] ^= 1 << draw(st.integers(0, 7))
        elif op == "delete" and size:
            del data[at:at + draw(st.integers(1, 64))]
        elif op == "insert":
            data[at:at] = draw(st.sampled_from(SNIPPETS) | st.binary(min_size=1, max_size=8))
        elif op == "truncate":
            del data[at:]
        elif op == "duplicate" and size:
            data[at:at] = data[at:at + draw(st.integers(1, 200))]
        elif op == "typography":
            spots = [i for i in range(len(data)) if data[i] in b"\"'-"]
            if spots:
                i = draw(st.sampled_from(spots))
                data[i:i + 1] = draw(st.sampled_from(TYPOGRAPHIC)).encode()
    return bytes(data)


@st.composite
def tree_mutation(draw: st.DrawFn, seed: bytes) -> bytes:
    root = etree.fromstring(seed, etree.XMLParser(resolve_entities=False, no_network=True))
    for _ in range(draw(st.integers(1, 4))):
        elements = [e for e in root.iter() if isinstance(e.tag, str)]
        target = draw(st.sampled_from(elements))
        parent = target.getparent()
        op = draw(st.sampled_from(TREE_OPS))
        if op == "delete" and parent is not None:
            parent.remove(target)
        elif op == "duplicate" and parent is not None:
            parent.insert(parent.index(target), copy.deepcopy(target))
        elif op == "move" and parent is not None and len(parent) > 1:
            parent.remove(target)
            parent.insert(draw(st.integers(0, len(parent))), target)
        elif op == "attribute":
            name = draw(st.sampled_from(sorted(target.attrib) + ATTRIBUTES))
            target.set(name, draw(st.sampled_from(ODD_VALUES)))
        elif op == "drop_attribute" and target.attrib:
            del target.attrib[draw(st.sampled_from(sorted(target.attrib)))]
        elif op == "text":
            target.text = draw(st.sampled_from(ODD_TEXTS))
    return bytes(etree.tostring(root, xml_declaration=True, encoding="UTF-8"))


def mutated(seed: bytes, structure: bool = True) -> st.SearchStrategy[bytes]:
    return byte_mutation(seed) | tree_mutation(seed) if structure else byte_mutation(seed)


@contextmanager
def scratch() -> Iterator[Path]:
    """A fresh folder per example (hypothesis runs many examples in one test call)."""
    with tempfile.TemporaryDirectory(prefix="mpmlc-fuzz-") as folder:
        yield Path(folder)


def run(*args: str, outputs: tuple[Path, ...] = ()) -> int:
    """Run the CLI in-process and check the property; returns the exit code."""
    term = signal.getsignal(signal.SIGTERM)  # bake installs a SIGTERM handler
    try:
        result = CliRunner().invoke(main, [*args, "--no-color"], catch_exceptions=False)
    finally:
        signal.signal(signal.SIGTERM, term)
    text = result.output
    assert result.exit_code in (0, 1), (result.exit_code, args, text[-2000:])
    assert "Traceback" not in text and "internal error" not in text, text[-2000:]
    for path in outputs:
        assert path.exists() == (result.exit_code == 0), (path, result.exit_code, text[-2000:])
        leftovers = [p.name for p in path.parent.iterdir() if p.name.endswith(".part")]
        assert not leftovers, leftovers
    return result.exit_code


FORMATS = st.sampled_from(["text", "json", "sarif"])


@FUZZ
@given(data=st.data(), fmt=FORMATS)
def test_fuzz_validate_and_simulate(data: st.DataObject, fmt: str) -> None:
    seed = data.draw(st.sampled_from(SAMPLES), label="sample")
    document = data.draw(mutated(seed.read_bytes()), label="document")
    with scratch() as folder:
        path = folder / seed.name
        path.write_bytes(document)
        code = run("validate", str(path), "--format", fmt)
        if code == 0:
            run("simulate", str(path), "--max-duration", "600")


TINY = b"""<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="Tiny">
      <Entity type="human" name="yuki" resourcePath="girl">
        <Property name="position">0, 0, 0</Property>
        <Property name="speech_rate">200</Property>
        <Property name="agent_pwd">hunter2</Property>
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
"""


def test_the_tiny_document_bakes() -> None:
    """The bake target's seed is valid, so mutations start from a working bake."""
    with scratch() as folder:
        (folder / "tiny.mpml").write_bytes(TINY)
        assert run("bake", str(folder / "tiny.mpml"), "-o", str(folder / "o.glb"), "--fps", "5",
                   "--event", "poke@0.5", outputs=(folder / "o.glb",)) == 0


@FUZZ
@given(document=mutated(TINY), gltf=st.booleans(), extras=st.booleans())
def test_fuzz_bake(document: bytes, gltf: bool, extras: bool) -> None:
    with scratch() as folder:
        (folder / "tiny.mpml").write_bytes(document)
        out = folder / "out" / ("o.gltf" if gltf else "o.glb")
        out.parent.mkdir()
        outputs = [out]
        args = ["bake", str(folder / "tiny.mpml"), "-o", str(out), "--fps", "5",
                "--event", "poke@0.5", "--max-duration", "60"]
        if extras:
            outputs += [out.parent / "t.json", out.parent / "c.vtt"]
            args += ["--trace", str(outputs[1]), "--captions", str(outputs[2])]
        run(*args, outputs=tuple(outputs))
        if out.exists() and b'<Property name="agent_pwd">hunter2</Property>' in document:
            assert b"hunter2" not in out.read_bytes()  # still a secret: masked


def library(folder: Path, name: str) -> Path:
    """A copy of a lint-clean test library (its footage too) in a scratch folder."""
    shutil.copytree(LIBRARIES / "footage", folder / "footage")
    path = folder / "library.xml"
    shutil.copyfile(LIBRARIES / name, path)
    return path


LIBRARY_SEEDS = ["clean.xml", "clean_gltf.xml"]


@FUZZ
@given(data=st.data(), fmt=FORMATS)
def test_fuzz_lint_library_xml(data: st.DataObject, fmt: str) -> None:
    name = data.draw(st.sampled_from(LIBRARY_SEEDS), label="library")
    text = data.draw(mutated((LIBRARIES / name).read_bytes()), label="library.xml")
    with scratch() as folder:
        path = library(folder, name)
        path.write_bytes(text)
        run("lint-phases", str(path), "--format", fmt)


FOOTAGE = {"clean.xml": ["footage/nod.bvh", "footage/skel.bvh"],
           "clean_gltf.xml": ["footage/wave.glb", "footage/skel.glb"]}


@FUZZ
@given(data=st.data())
def test_fuzz_lint_footage(data: st.DataObject) -> None:
    name = data.draw(st.sampled_from(LIBRARY_SEEDS), label="library")
    footage = data.draw(st.sampled_from(FOOTAGE[name]), label="footage")
    blob = data.draw(mutated((LIBRARIES / footage).read_bytes(), structure=False),
                     label="bytes")
    with scratch() as folder:
        path = library(folder, name)
        (folder / footage).write_bytes(blob)
        run("lint-phases", str(path))


LIB_DOC = b"""<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0"><Head><Scene name="L">
  <Entity type="human" name="yuki"><Resource type="motions">lib/library.xml</Resource>
    <Resource type="model">lib/footage/skel.glb</Resource></Entity>
</Scene></Head>
<Body startImmediately="main"><Task name="main" priority="0">
  <Action>yuki.gesture("wave", 0.7)</Action><Action>yuki.speak("done")</Action>
</Task></Body></MPML3D>
"""


@FUZZ
@given(data=st.data())
def test_fuzz_bake_with_a_mutated_library(data: st.DataObject) -> None:
    with scratch() as folder:
        path = library(folder / "lib", "clean_gltf.xml")
        which = data.draw(st.sampled_from(["library.xml", "footage/wave.glb",
                                           "footage/skel.glb"]), label="file")
        seed = path.parent / which
        seed.write_bytes(data.draw(mutated(seed.read_bytes(), which.endswith(".xml")),
                                   label="bytes"))
        (folder / "doc.mpml").write_bytes(LIB_DOC)
        out = folder / "o.glb"
        run("bake", str(folder / "doc.mpml"), "-o", str(out), "--fps", "5", outputs=(out,))
