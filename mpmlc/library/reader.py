"""Read a motion library file into its declaration (pure Python: no numpy, no pygltflib).

`mpmlc validate` uses `read_library_decl` to check motion, adverb and phase names, so this
module must stay light. It checks the XML against schema/motion-library.xsd (XSD 1.1) and
reports every schema failure as LP001 at the element's line; everything that needs the
footage or several numbers together is left to lint (mpmlc/library/lint.py).
"""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path
from typing import Any

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.diagnostics.lines import split_lines
from mpmlc.library.decl import (
    AdverbDecl,
    LibraryDecl,
    MotionDecl,
    PhaseDecl,
    RestPoseDecl,
    SampleDecl,
)
from mpmlc.xmlsafe import check_encoding, parse, read_bytes

_NUMBER_SPLIT = re.compile(r"[\s,]+")

# the schema's own words are terse; say what to change instead
_ASSERT_REASONS = {
    "Adverb": "an adverb needs min < max and min <= default <= max",
    "Motion": "loop=\"true\" is only allowed on a motion of kind=\"secondary\"",
}


@functools.lru_cache(maxsize=1)
def _schema() -> Any:
    import xmlschema

    from mpmlc.paths import schema_path

    return xmlschema.XMLSchema11(str(schema_path("library")))


@functools.lru_cache(maxsize=1)
def _fast_schema() -> Any:
    """The XSD without its two assertions, compiled by libxml2 (milliseconds, where
    building the XSD 1.1 schema with xmlschema takes half a second)."""
    from lxml import etree

    from mpmlc.paths import schema_path

    xs = "{http://www.w3.org/2001/XMLSchema}"
    tree = etree.parse(str(schema_path("library")),
                       etree.XMLParser(resolve_entities=False, no_network=True))
    for node in list(tree.iter(xs + "assert", xs + "assertion")):
        node.getparent().remove(node)
    return etree.XMLSchema(tree)


def _finite(value: str | None) -> float | None:
    try:
        x = float(value) if value is not None else math.nan
    except ValueError:
        return None
    return x if math.isfinite(x) else None


def _surely_valid(root: Any) -> bool:
    """True only when the library is certainly valid against the XSD 1.1: libxml2 finds no
    fault with the assertion-free copy and the two assertions hold. Anything else (a
    fault, a doubt) goes to xmlschema, which says what is wrong exactly as it always did."""
    if not _fast_schema().validate(root):
        return False
    for adverb in root.iter("Adverb"):
        lo, hi, default = (_finite(adverb.get(k)) for k in ("min", "max", "default"))
        if lo is None or hi is None or default is None or not lo < hi \
                or not lo <= default <= hi:
            return False
    for motion in root.iter("Motion"):
        loop = motion.get("loop")
        if loop is not None and (loop not in ("true", "1", "false", "0")
                                 or (loop in ("true", "1") and motion.get("kind") != "secondary")):
            return False
    return True


def element_span(file: str, lines: list[str], element: Any) -> Span:
    """The span of an element's start tag name on its line (column found in the text)."""
    line = int(element.sourceline or 0)
    if line <= 0:
        return Span(file)
    tag = f"<{element.tag}" if isinstance(element.tag, str) else "<"
    text = lines[line - 1] if line <= len(lines) else ""
    column = text.find(tag) + 1
    if column <= 0:
        return Span.at(file, line, 1, max(len(text.rstrip()), 1))
    return Span.at(file, line, column, len(tag))


def _bool(value: str | None) -> bool:
    return value in ("true", "1")


def parse_position(text: str) -> tuple[float, ...]:
    """Numbers separated by spaces and/or commas (the schema has checked the syntax).

    >>> parse_position("2, 0.2")
    (2.0, 0.2)
    >>> parse_position("  ")
    ()
    """
    return tuple(float(part) for part in _NUMBER_SPLIT.split(text.strip()) if part)


# the numeric attributes the reader converts with float(); xs:double (libxml2's and
# xmlschema's) also accepts spellings such as "1e", "1E+" or "1.e" that Python does not
_NUMERIC = {"MotionLibrary": ("transitionRate", "skeletonScale"), "Sample": ("scale",),
            "Boundary": ("time",), "Adverb": ("min", "max", "default")}


def _unreadable_numbers(root: Any, file: str, lines: list[str], sink: Sink) -> bool:
    """LP001 for every numeric attribute that is not a finite number Python can read."""
    found = False
    for element in root.iter(*_NUMERIC):
        for name in _NUMERIC[element.tag]:
            value = element.get(name)
            if value is not None and _finite(value) is None:
                found = True
                sink.error(codes.LIBRARY_SCHEMA, f"{element.tag}: {name}='{value[:40]}' is not "
                           "a finite number", element_span(file, lines, element),
                           hint="write a decimal number such as 0.5 or 1e-3")
        if element.tag == "Sample":
            for part in _NUMBER_SPLIT.split(element.get("position", "").strip()):
                if part and _finite(part) is None:
                    found = True
                    sink.error(codes.LIBRARY_SCHEMA, f"Sample: position '{part[:40]}' is not "
                               "a finite number", element_span(file, lines, element),
                               hint="write the coordinates as decimal numbers")
    return found


def _schema_errors(root: Any, file: str, lines: list[str], sink: Sink) -> bool:
    if _surely_valid(root):
        return False
    found = False
    for error in _schema().iter_errors(root):
        found = True
        element = getattr(error, "elem", None)
        tag = element.tag if element is not None and isinstance(element.tag, str) else ""
        reason = str(error.reason or "not valid against the schema")
        if reason.startswith("assertion test is false"):
            reason = _ASSERT_REASONS.get(tag, reason)
        elif reason.startswith("duplicated value"):
            name = element.get("name") if element is not None else None
            reason = f"the name '{name}' is used twice for a {tag} of this " + (
                "library" if tag == "Motion" else "motion")
        where = element_span(file, lines, element) if element is not None else Span(file)
        sink.error(codes.LIBRARY_SCHEMA, f"{tag or 'library'}: {reason}" if tag else reason,
                   where, hint="the library format is `mpmlc schema library` (an XSD); "
                   "`mpmlc describe` shows a library that reads")
    return found


def read_library_decl(path: Path, sink: Sink) -> LibraryDecl | None:
    """Read and schema-check a motion library; None (with LP001 diagnostics) when the file
    cannot be read, is not well-formed, or is not valid against the schema.

    Sample positions are kept as written (their count is checked by lint, LP020), and so
    are boundaries (LP010, LP011).
    """
    file = str(path)
    data = read_bytes(path, sink, codes.LIBRARY_SCHEMA)
    if data is None:
        return None
    text = check_encoding(data, file, sink, codes.LIBRARY_SCHEMA)
    if text is None:
        return None
    root = parse(data, file, sink, codes.LIBRARY_SCHEMA)
    if root is None:
        return None
    lines = split_lines(text)
    if _schema_errors(root, file, lines, sink) or _unreadable_numbers(root, file, lines, sink):
        return None
    return _build(root, path, lines)


def _build(root: Any, path: Path, lines: list[str]) -> LibraryDecl:
    file = str(path)
    motions = []
    for m in root.iterchildren("Motion"):
        adverbs = tuple(
            AdverbDecl(a.get("name"), float(a.get("min")), float(a.get("max")),
                       float(a.get("default")), element_span(file, lines, a))
            for a in m.iterchildren("Adverb"))
        phases = tuple(
            PhaseDecl(p.get("name"), element_span(file, lines, p), _bool(p.get("vital")),
                      _bool(p.get("hold")))
            for p in m.iterchildren("Phase"))
        samples = []
        for s in m.iterchildren("Sample"):
            bounds = list(s.iterchildren("Boundary"))
            samples.append(SampleDecl(
                name=s.get("name"),
                footage=s.get("footage"),
                position=parse_position(s.get("position", "")),
                boundaries=tuple(float(b.get("time")) for b in bounds),
                span=element_span(file, lines, s),
                animation=s.get("animation"),
                scale=float(s.get("scale", "0.01")),
                boundary_spans=tuple(element_span(file, lines, b) for b in bounds)))
        motions.append(MotionDecl(m.get("name"), m.get("kind"), adverbs, phases,
                                  tuple(samples), element_span(file, lines, m),
                                  _bool(m.get("loop"))))
    bone_map, rest_pose = None, None
    bone_element = next(root.iterchildren("BoneMap"), None)
    if bone_element is not None:
        from mpmlc.front.locate import Locator
        from mpmlc.front.source import Source
        from mpmlc.library.bonemap import read_entries

        bone_map = read_entries(bone_element, Locator(Source(file, "\n".join(lines)), root))
    rest = next(root.iterchildren("RestPose"), None)
    if rest is not None:
        rest_pose = RestPoseDecl(rest.get("footage"), rest.get("animation"),
                                 int(rest.get("frame")) if rest.get("frame") else None,
                                 float(rest.get("time")) if rest.get("time") else None,
                                 element_span(file, lines, rest))
    return LibraryDecl(path=path, version=root.get("version"), skeleton=root.get("skeleton"),
                       transition_rate=float(root.get("transitionRate", "0.5")),
                       motions=tuple(motions), span=element_span(file, lines, root),
                       skeleton_scale=float(root.get("skeletonScale", "0.01")),
                       bone_map=bone_map, rest_pose=rest_pose)
