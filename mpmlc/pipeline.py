"""The order of the stages, stated once (as sqlglot's optimizer states its RULES).

    document --front--> Document --library--> Library per entity
             --timeline--> Timeline --bake--> glTF bytes, trace, captions

Each function takes typed values and a `Sink`, and returns a new value or None when
errors make going on pointless. Nothing here prints or exits: that is cli.py's job.
Heavy modules (numpy, pygltflib) are imported inside the functions that need them so
that `mpmlc validate` starts fast.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

from mpmlc.diagnostics import Sink
from mpmlc.front.model import Document
from mpmlc.front.options import FrontOptions

if TYPE_CHECKING:  # each stage's options live in the stage (and import numpy there)
    from mpmlc.bake.options import BakeOptions, Progress
    from mpmlc.timeline.options import TimelineOptions
    from mpmlc.timeline.types import Timeline


def validate(path: Path, options: FrontOptions, sink: Sink) -> Document | None:
    """Front end only: XML, schema, model, names, calls, bindings, resources."""
    from mpmlc.front import load_document

    return load_document(path, sink, options.resource_dirs, options.fix_typography)


def simulate(path: Path, front: FrontOptions, options: TimelineOptions,
             sink: Sink) -> Timeline | None:
    """Front end, libraries, then the reactive schedule (no poses written)."""
    document = validate(path, front, sink)
    if document is None or sink.has_errors:
        return None
    from mpmlc.library import load_library, load_model
    from mpmlc.timeline import build_timeline

    libraries = {}
    for entity in document.entities:
        if (entity.animated and entity.library_path is not None
                and entity.library_path not in libraries):
            library = load_library(entity.library_path, sink)
            if library is None:
                return None
            libraries[entity.library_path] = library
    if sink.has_errors:
        return None
    models = {}  # an entity's own model, when its library's skeleton has no mesh (BVH)
    for entity in document.entities:
        library = libraries.get(entity.library_path) if entity.library_path else None
        if (entity.animated and library is not None and library.skeleton.mesh is None
                and entity.model_path is not None):
            span = next((r.span for r in entity.resources if r.type == "model"), entity.span)
            mesh = load_model(entity.model_path, library.skeleton, sink, span)
            if mesh is not None:
                models[entity.name] = mesh
    return build_timeline(document, libraries, options, sink, models)


def bake(path: Path, front: FrontOptions, options: BakeOptions, sink: Sink,
         progress: Progress | None = None) -> Timeline | None:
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
