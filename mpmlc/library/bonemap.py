"""Explicit bone maps: which joint of a skeleton plays which humanoid bone.

A bone map is a list of ``<Bone humanoid="leftUpperArm" joint="arm_joint_L_1"/>``,
written inside a motion library (``<BoneMap>``, for the library's skeleton) or in a
sidecar file beside a model (``RiggedFigure.bones.xml``, root ``<BoneMap>``, checked by
schema/bone-map.xsd). It wins over the automatic guess (`mpmlc.library.humanoid`), which
fills the bones it leaves out. Every mistake is LP004 at the attribute's line:column:
an unknown humanoid name or joint (with a did-you-mean), a bone or a joint named twice,
and a required bone left unmapped.
"""

from __future__ import annotations

import functools
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from mpmlc.diagnostics import Code, Sink, Span, codes
from mpmlc.library.humanoid import BONES, REQUIRED, HumanoidMap, guess_map, merged
from mpmlc.records import dataclass

SIDECAR_SUFFIX = ".bones.xml"


@dataclass(frozen=True)
class BoneEntry:
    """One ``<Bone>``: a humanoid bone, the joint that plays it, both spans."""

    humanoid: str
    joint: str
    humanoid_span: Span
    joint_span: Span


@dataclass(frozen=True)
class BoneMapDecl:
    """What a bone map says, as written (checked against a skeleton by `humanoid_map`)."""

    entries: tuple[BoneEntry, ...]
    span: Span  # the BoneMap element


def read_entries(element: Any, locator: Any) -> BoneMapDecl:
    """A schema-valid ``<BoneMap>`` element (lxml) into its entries, with exact spans."""
    entries = tuple(BoneEntry(b.get("humanoid"), b.get("joint"),
                              locator.attribute(b, "humanoid"), locator.attribute(b, "joint"))
                    for b in element.iterchildren("Bone"))
    return BoneMapDecl(entries, locator.element(element))


@functools.lru_cache(maxsize=1)
def _schema() -> Any:
    from lxml import etree

    from mpmlc.paths import schema_path

    return etree.XMLSchema(etree.parse(str(schema_path("bonemap")),
                                       etree.XMLParser(resolve_entities=False, no_network=True)))


def sidecar_path(model: Path) -> Path:
    """Where a model's bone map lives: ``<model stem>.bones.xml`` beside it."""
    return model.with_name(model.stem + SIDECAR_SUFFIX)


def read_sidecar(path: Path, sink: Sink) -> BoneMapDecl | None:
    """Read a sidecar bone map file; None with LP004 when it is broken."""
    from mpmlc.front.locate import Locator
    from mpmlc.front.source import Source
    from mpmlc.xmlsafe import check_encoding, parse, read_bytes

    file = str(path)
    try:  # beside the model, and staying there: a symlink out of its folder is refused
        inside = path.resolve().is_relative_to(path.parent.resolve())
    except (OSError, RuntimeError):
        inside = False
    if not inside:
        sink.error(codes.BONE_MAP, "bone map: the file leaves the model's folder (a symlink "
                   "elsewhere; refused)", Span(file),
                   hint="put the bone map itself beside the model")
        return None
    data = read_bytes(path, sink, codes.BONE_MAP)
    text = check_encoding(data, file, sink, codes.BONE_MAP) if data is not None else None
    root = (parse(data, file, sink, codes.BONE_MAP)
            if data is not None and text is not None else None)
    if root is None or text is None:
        return None
    locator = Locator(Source(file, text), root)
    schema = _schema()
    if not schema.validate(root):
        for error in schema.error_log:
            sink.error(codes.BONE_MAP, f"bone map: {error.message}",
                       Span.at(file, error.line, 1, max(len(text.splitlines()[error.line - 1]
                                                            if 0 < error.line <= len(
                                                                text.splitlines()) else "x"), 1)),
                       hint="see schema/bone-map.xsd and docs/characters.md")
        return None
    return read_entries(root, locator)


def _did_you_mean(word: str, choices: Sequence[str]) -> str:
    import difflib  # for a mistake only (1.3 ms to import)

    lowered = {c.lower(): c for c in choices}
    close = difflib.get_close_matches(word.lower(), list(lowered), n=1, cutoff=0.6)
    return f"; did you mean '{lowered[close[0]]}'?" if close else ""


def humanoid_map(names: Sequence[str], decl: BoneMapDecl | None, sink: Sink, span: Span,
                 label: str, how_to_map: str, code: Code = codes.BONE_MAP) -> HumanoidMap | None:
    """The map of a skeleton with joint `names`: the explicit map (checked) over the
    guess. None, with LP004 diagnostics, when the map is wrong or a required bone stays
    unmapped. `label` names the skeleton in messages; `how_to_map` tells where a map
    for it goes; `code` is the code of a required bone left unmapped (S254 for a model
    without a bone map of its own)."""
    explicit = explicit_bones(names, decl, sink, label)
    if explicit is None:
        return None
    result = merged(explicit, guess_map(names))
    missing = result.missing(REQUIRED)
    if missing:
        at = decl.span if decl is not None else span
        example = "".join(f'<Bone humanoid="{b}" joint="..."/>' for b in missing[:2])
        sink.error(code, f"{label}: the required humanoid bone(s) {', '.join(missing)} "
                   f"are not mapped (by {result.how})", at,
                   hint=f"{how_to_map}, e.g. {example}; its joints: "
                        f"{', '.join(names[:12])}{' ...' if len(names) > 12 else ''}")
        return None
    return result


def explicit_bones(names: Sequence[str], decl: BoneMapDecl | None, sink: Sink,
                   label: str) -> dict[str, int] | None:
    """What a bone map says, checked against the joint `names`: humanoid bone -> joint
    index; None with LP004 diagnostics for its mistakes."""
    explicit: dict[str, int] = {}
    where: dict[str, Span] = {}
    joint_of: dict[str, str] = {}
    index = {n: j for j, n in enumerate(names)}
    ok = True
    for entry in decl.entries if decl is not None else ():
        if entry.humanoid not in BONES:
            sink.error(codes.BONE_MAP, f"bone map: '{entry.humanoid}' is not a humanoid bone name"
                       f"{_did_you_mean(entry.humanoid, BONES)}", entry.humanoid_span,
                       hint="humanoid names are VRM's (hips, spine, leftUpperArm, ...; "
                            "docs/characters.md lists them)")
            ok = False
            continue
        if entry.humanoid in where:
            first = where[entry.humanoid]
            sink.error(codes.BONE_MAP, f"bone map: the humanoid bone '{entry.humanoid}' is mapped "
                       f"twice (first at line {first.line}, column {first.column})",
                       entry.humanoid_span, hint="keep one <Bone> per humanoid bone")
            ok = False
            continue
        if entry.joint in joint_of:
            sink.error(codes.BONE_MAP, f"bone map: joint '{entry.joint}' is named twice (for "
                       f"'{joint_of[entry.joint]}' and '{entry.humanoid}')", entry.joint_span,
                       hint="a joint plays one humanoid bone")
            ok = False
            continue
        if entry.joint not in index:
            sink.error(codes.BONE_MAP, f"bone map: {label} has no joint '{entry.joint}'"
                       f"{_did_you_mean(entry.joint, names)}", entry.joint_span,
                       hint=f"its joints: {', '.join(names[:12])}"
                            f"{' ...' if len(names) > 12 else ''}")
            ok = False
            continue
        where[entry.humanoid] = entry.humanoid_span
        joint_of[entry.joint] = entry.humanoid
        explicit[entry.humanoid] = index[entry.joint]
    return explicit if ok else None
