"""`mpmlc describe LIB`: what a motion library offers an author, as Markdown.

Read from the declaration alone (no footage, no numpy): each motion's kind, its adverbs
with ranges and defaults, its phases (the names `align` takes) with vital and hold
flags, and its samples with their positions and phase durations. An adverb's meaning is
what its samples show: the samples at the low and the high end of its range are named.
docs/gen_gestures.py writes docs/gestures.md with the same text, plus pictures.
"""

from __future__ import annotations

from collections.abc import Callable
from itertools import pairwise
from pathlib import Path

from mpmlc.diagnostics import Sink
from mpmlc.library.decl import AdverbDecl, LibraryDecl, MotionDecl, SampleDecl

# A motion's name to the Markdown of its picture (or None): docs/gestures.md passes one.
Picture = Callable[[str], str | None]


def _number(value: float) -> str:
    """A number as short as it can be, to 4 decimals.

    >>> _number(2.0), _number(0.166667), _number(0.3025)
    ('2', '0.1667', '0.3025')
    """
    return f"{value:.4f}".rstrip("0").rstrip(".") if value != int(value) else str(int(value))


def _duration(sample: SampleDecl) -> float:
    return sample.boundaries[-1] - sample.boundaries[0]


def _flags(motion: MotionDecl) -> str:
    names = []
    for phase in motion.phases:
        marks = [m for m, on in (("vital", phase.vital), ("hold", phase.hold)) if on]
        names.append(f"`{phase.name}`" + (f" ({', '.join(marks)})" if marks else ""))
    return ", ".join(names)


def _adverb_meaning(motion: MotionDecl, axis: int, adverb: AdverbDecl) -> str:
    """Which samples sit at the low and the high end of one adverb axis."""
    placed = [s for s in motion.samples if len(s.position) > axis]
    if len(placed) < 2:
        return "one sample only"
    low = min(s.position[axis] for s in placed)
    high = max(s.position[axis] for s in placed)
    if low == high:
        return "all samples at one value"

    def names(value: float) -> str:
        return ", ".join(f"`{s.name}`" for s in placed if s.position[axis] == value)
    return f"towards {_number(low)}: {names(low)}; towards {_number(high)}: {names(high)}"


def _duration_summary(motion: MotionDecl) -> str:
    durations = [_duration(s) for s in motion.samples]
    if not durations:
        return "no samples"
    low, high = min(durations), max(durations)
    return f"{_number(low)} s" if low == high else f"{_number(low)} .. {_number(high)} s"


def describe_motion(motion: MotionDecl, picture: Picture | None = None) -> list[str]:
    lines = [f"### `{motion.name}`", ""]
    image = picture(motion.name) if picture else None
    if image:
        lines += [image, ""]
    kind = motion.kind + (", loops" if motion.loop else "")
    lines += [f"- kind: {kind}",
              f"- phases: {_flags(motion)}",
              f"- duration as recorded: {_duration_summary(motion)}"]
    if motion.adverbs:
        lines += ["", "| adverb | range | default | what the samples show |", "|---|---|---|---|"]
        for axis, adverb in enumerate(motion.adverbs):
            lines.append(f"| `{adverb.name}` | {_number(adverb.min)} .. {_number(adverb.max)} "
                         f"| {_number(adverb.default)} | {_adverb_meaning(motion, axis, adverb)} |")
    else:
        lines += ["- adverbs: none"]
    header = " | ".join(f"`{p.name}`" for p in motion.phases)
    lines += ["", f"| sample | position | {header} | total |",
              "|---|---|" + "---:|" * (len(motion.phases) + 1)]
    for sample in motion.samples:
        times = sample.boundaries
        spans = " | ".join(f"{_number(b - a)} s" for a, b in pairwise(times))
        position = " ".join(_number(p) for p in sample.position) or "-"
        lines.append(f"| `{sample.name}` | {position} | {spans} | {_number(_duration(sample))} s |")
    return [*lines, ""]


def _count(n: int, noun: str) -> str:
    return f"{n} {noun}{'s' * (n != 1)}"


def _call_example(motion: MotionDecl) -> str:
    args = "".join(f", {a.name}={_number(a.default)}" for a in motion.adverbs)
    return f'gesture("{motion.name}"{args})'


def describe_library(decl: LibraryDecl, picture: Picture | None = None,
                     heading: str | None = None, note: str | None = None) -> str:
    """The library as Markdown: an overview table, then one section per motion; `note`,
    a sentence under the heading."""
    gestures = [m for m in decl.motions if m.kind == "gesture"]
    secondary = [m for m in decl.motions if m.kind != "gesture"]
    name = decl.path.parent.name if decl.path.name == "library.xml" else decl.path.name
    summary = (f"Skeleton `{decl.skeleton}`, transition rate {_number(decl.transition_rate)} "
               f"s/(rad m); {_count(len(gestures), 'gesture')}, "
               f"{_count(len(secondary), 'secondary motion')}.")
    lines = [f"## `{heading or name}`", "", *([note, ""] if note else []), summary, ""]
    if gestures:
        lines += ["| gesture | adverbs | phases (for `align`) | call with the defaults |",
                  "|---|---|---|---|"]
        for m in gestures:
            adverbs = ", ".join(f"`{a.name}` {_number(a.min)}..{_number(a.max)}"
                                for a in m.adverbs) or "-"
            lines.append(f"| [`{m.name}`](#{m.name}) | {adverbs} | {_flags(m)} "
                         f"| `{_call_example(m)}` |")
        lines.append("")
    if secondary:
        lines += ["Secondary motions play under everything as looping layers; bind their "
                  "`amplitude` and `rate` with a `BindParameter` of type `secondary`: "
                  + ", ".join(f"`{m.name}`" for m in secondary) + ".", ""]
    for motion in (*gestures, *secondary):
        lines += describe_motion(motion, picture)
    return "\n".join(lines)


def library_argument(text: str) -> Path:
    """A library file, a folder holding library.xml, or a bundled character's name: its
    library, or for a character without one (ken) the girl's, which it plays.

    >>> library_argument("girl").parts[-2:], library_argument("ken").parts[-2:]
    (('girl', 'library.xml'), ('girl', 'library.xml'))
    """
    from mpmlc.paths import bundled_resources

    path = Path(text)
    character = bundled_resources() / text
    if not path.exists() and "/" not in text and "\\" not in text and text not in (".", "..") \
            and (character / f"{text}.glb").is_file():
        own = character / "library.xml"
        return own if own.is_file() else bundled_resources() / "girl" / "library.xml"
    return path / "library.xml" if path.is_dir() else path


def describe(argument: str, sink: Sink) -> str | None:
    """The Markdown of the library `argument` names (`library_argument`), or None (with
    diagnostics) when it does not read. A bundled character that plays another's library
    heads the page with a sentence saying so: `describe ken` is not titled as the girl's."""
    from mpmlc.library import read_library_decl
    from mpmlc.paths import bundled_resources

    path = library_argument(argument)
    decl = read_library_decl(path, sink)
    if decl is None or sink.has_errors:
        return None
    played = path.parent.name
    if path.name == "library.xml" and not Path(argument).exists() and argument != played \
            and path.parent.parent == bundled_resources():
        return describe_library(decl, heading=argument, note=(
            f"`{argument}` has no library of its own: it plays `{played}`'s, retargeted "
            "onto its skeleton."))
    return describe_library(decl)
