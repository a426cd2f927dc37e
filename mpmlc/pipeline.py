"""The order of the stages, stated once (as sqlglot's optimizer states its RULES).

    document --front--> Document --library--> Library per entity
             --timeline--> Timeline --bake--> glTF bytes, trace, captions

Each function takes typed values and a `Sink`, and returns a new value or None when
errors make going on pointless. Nothing here prints or exits: that is cli.py's job.
Heavy modules (numpy, pygltflib) are imported inside the functions that need them so
that `mpmlc validate` starts fast.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Callable

from mpmlc.diagnostics import Sink
from mpmlc.front.model import Document

if TYPE_CHECKING:
    from mpmlc.timeline.types import Timeline


@dataclass(frozen=True)
class FrontOptions:
    resource_dirs: tuple[Path, ...] = ()
    fix_typography: bool = False


@dataclass(frozen=True)
class TimelineOptions:
    events: tuple[tuple[str, float], ...] = ()  # (perception, seconds) from outside
    max_duration: float = 3600.0


@dataclass(frozen=True)
class BakeOptions:
    output: Path
    fps: float = 30.0
    tolerance: float = 0.0  # radians; 0 keeps every key
    trace: Path | None = None
    captions: Path | None = None
    secondary: bool = True
    timeline: TimelineOptions = field(default_factory=TimelineOptions)
    strict: bool = False  # --strict: a warning fails the bake before anything is written


Progress = Callable[[float], None]  # called with the fraction done, 0..1


def validate(path: Path, options: FrontOptions, sink: Sink) -> Document | None:
    """Front end only: XML, schema, model, names, calls, bindings, resources."""
    from mpmlc.front import load_document

    return load_document(path, sink, options.resource_dirs, options.fix_typography)


def simulate(path: Path, front: FrontOptions, options: TimelineOptions,
             sink: Sink) -> "Timeline | None":
    """Front end, libraries, then the reactive schedule (no poses written)."""
    document = validate(path, front, sink)
    if document is None or sink.has_errors:
        return None
    from mpmlc.library import load_library
    from mpmlc.timeline import build_timeline

    libraries = {}
    for entity in document.entities:
        if entity.animated and entity.library_path is not None:
            if entity.library_path not in libraries:
                library = load_library(entity.library_path, sink)
                if library is None:
                    return None
                libraries[entity.library_path] = library
    if sink.has_errors:
        return None
    return build_timeline(document, libraries, options, sink)


def bake(path: Path, front: FrontOptions, options: BakeOptions, sink: Sink,
         progress: Progress | None = None) -> "Timeline | None":
    """Simulate, then evaluate every frame and write the glTF (and trace, captions)
    atomically. Returns the timeline when the output was written."""
    timeline = simulate(path, front, options.timeline, sink)
    if timeline is None or sink.has_errors or (options.strict and sink.warnings):
        return None
    from mpmlc.bake import bake_timeline

    if not bake_timeline(timeline, options, sink, progress):
        return None
    return timeline


def lint(paths: tuple[Path, ...], sink: Sink) -> None:
    """lint-phases: every LP rule of library.md on each library."""
    from mpmlc.library.lint import lint_library

    for path in paths:
        lint_library(path, sink)
