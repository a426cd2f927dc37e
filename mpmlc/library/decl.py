"""What a motion library file declares, read without numpy (validate uses it).

`read_library_decl` (in mpmlc/library/reader.py) turns library.xml into these values;
`load_library` adds the skeleton and footage as arrays (mpmlc/library/types.py).
"""

from __future__ import annotations

from pathlib import Path

from mpmlc.diagnostics import Span
from mpmlc.library.bonemap import BoneMapDecl
from mpmlc.records import dataclass

# Every secondary motion (a breathing or swaying layer) takes these two binding slots,
# declared as adverbs or not: the layer's amplitude (1 = as recorded) and rate (1 = the
# footage's own speed). mpmlc/bake/layers.py interprets them.
SECONDARY_SLOTS = ("amplitude", "rate")


@dataclass(frozen=True)
class AdverbDecl:
    """An adverb of a motion: its range and default, as declared."""

    name: str
    min: float
    max: float
    default: float
    span: Span


@dataclass(frozen=True)
class PhaseDecl:
    """A phase of a motion: `vital` (an interruption waits until it ends), `hold` (it can
    be skipped: it starts and ends in the same pose)."""

    name: str
    span: Span
    vital: bool = False
    hold: bool = False


@dataclass(frozen=True)
class SampleDecl:
    """One annotated footage: where it sits in the expression space, its phase times."""

    name: str
    footage: str  # as written, relative to the library file
    position: tuple[float, ...]
    boundaries: tuple[float, ...]  # n + 1 times in seconds of the footage
    span: Span
    animation: str | None = None  # glTF animation name; None = the first
    scale: float = 0.01  # BVH units to metres
    boundary_spans: tuple[Span, ...] = ()


@dataclass(frozen=True)
class MotionDecl:
    """A motion: its kind, adverbs, phases and annotated samples."""

    name: str
    kind: str  # "gesture" | "secondary"
    adverbs: tuple[AdverbDecl, ...]
    phases: tuple[PhaseDecl, ...]
    samples: tuple[SampleDecl, ...]
    span: Span
    loop: bool = False

    def adverb(self, name: str) -> AdverbDecl | None:
        return next((a for a in self.adverbs if a.name == name), None)

    def slots(self) -> tuple[str, ...]:
        """The names a BindParameter may bind: the adverbs, and for a secondary motion
        also SECONDARY_SLOTS."""
        names = tuple(a.name for a in self.adverbs)
        if self.kind == "secondary":
            names += tuple(s for s in SECONDARY_SLOTS if s not in names)
        return names

    def phase_index(self, name: str) -> int | None:
        return next((i for i, p in enumerate(self.phases) if p.name == name), None)


@dataclass(frozen=True)
class RestPoseDecl:
    """Where the body rests between gestures: a frame (or a time) of a footage file
    (None: the skeleton file), of a glTF animation (None: the first)."""

    footage: str | None
    animation: str | None
    frame: int | None
    time: float | None
    span: Span


@dataclass(frozen=True)
class LibraryDecl:
    """A library file as declared: its skeleton, transition rate and motions."""

    path: Path
    version: str
    skeleton: str  # as written, relative to the library file
    transition_rate: float  # k of motion.md eq. 5, s / (rad m)
    motions: tuple[MotionDecl, ...]
    span: Span
    skeleton_scale: float = 0.01  # BVH skeleton units to metres (skeletonScale)
    bone_map: BoneMapDecl | None = None  # <BoneMap>: the skeleton's humanoid bones
    rest_pose: RestPoseDecl | None = None  # <RestPose>; None: the skeleton's own rest

    def motion(self, name: str) -> MotionDecl | None:
        return next((m for m in self.motions if m.name == name), None)
