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
    from collections.abc import Callable

    from mpmlc.bake.options import BakeOptions, Progress
    from mpmlc.library.types import Library, Skeleton
    from mpmlc.timeline.options import TimelineOptions
    from mpmlc.timeline.types import Timeline

    # how a library file becomes a Library: load_library, or a cache of it (batch.py)
    LoadLibrary = Callable[[Path, Sink], Library | None]


def validate(path: Path, options: FrontOptions, sink: Sink) -> Document | None:
    """Front end only: XML, schema, model, names, calls, bindings, resources."""
    from mpmlc.front import load_document

    return load_document(path, sink, options.resource_dirs, options.fix_typography)


def simulate(path: Path, front: FrontOptions, options: TimelineOptions,
             sink: Sink, load: LoadLibrary | None = None) -> Timeline | None:
    """Front end, libraries, then the reactive schedule (no poses written)."""
    document = validate(path, front, sink)
    if document is None or sink.has_errors:
        return None
    from mpmlc.library import load_library as read_library
    from mpmlc.timeline import build_timeline

    load_library = load or read_library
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
    bodies = entity_bodies(document, libraries, sink)
    if bodies is None:
        return None
    by_key: dict[Path | str, Library] = dict(libraries.items())
    by_key.update(bodies.items())
    return build_timeline(document, by_key, options, sink)


def entity_bodies(document: Document, libraries: dict[Path, Library],
                  sink: Sink) -> dict[str, Library] | None:
    """The model is the body: per entity whose model is not its library's skeleton, the
    library as the model plays it (retargeted, once per library and model; by joint name
    when the model rigs the library's own skeleton), by entity name. A model the entity
    names must be able to play the library (else S254, at its Resource when it has one);
    the bundled girl, given to an entity that names no model, plays a library only when
    its skeleton is humanoid, and the library's own skeleton is the body otherwise."""
    from mpmlc.library.model import body_for, same_file

    bodies: dict[str, Library] = {}
    models: dict[Path, Skeleton | None] = {}
    done: dict[tuple[Path, Path], Library | None] = {}
    for entity in document.entities:
        if not entity.animated or entity.library_path is None or \
                entity.library_path not in libraries:
            continue
        library = libraries[entity.library_path]
        model = entity.model_path
        if model is None or model.suffix.lower() not in (".glb", ".gltf", ".vrm") or \
                same_file(model, library.skeleton.source):
            continue
        named = entity.resource_path is not None or any(r.type == "model"
                                                        for r in entity.resources)
        if not named and library.skeleton.humanoid is None:
            continue
        key = (entity.library_path, model)
        if key not in done:
            span = next((r.span for r in entity.resources if r.type == "model"), entity.span)
            done[key] = body_for(library, model, models, sink, span)
        body = done[key]
        if body is None:
            return None
        bodies[entity.name] = body
    return bodies


def bake(path: Path, front: FrontOptions, options: BakeOptions, sink: Sink,
         progress: Progress | None = None, load: LoadLibrary | None = None
         ) -> Timeline | None:
    """Simulate, then evaluate every frame and write the glTF (and trace, captions)
    atomically. Returns the timeline when the output was written."""
    timeline = simulate(path, front, options.timeline, sink, load)
    if timeline is None or sink.has_errors or (options.strict and sink.warnings):
        return None
    from mpmlc.bake import bake_timeline

    if not bake_timeline(timeline, options, sink, progress):
        return None
    return timeline


def audio(timeline: Timeline) -> bytes | None:
    """The presentation's audio track as WAV bytes (what `bake` writes beside the glTF),
    or None when nothing in it was synthesised. For a client that plays the timeline
    (the browser preview): `audio(simulate(...))`."""
    from mpmlc.bake.audio import audio_wav

    return audio_wav(timeline)


def lint(paths: tuple[Path, ...], sink: Sink) -> None:
    """lint-phases: every LP rule of library.md on each library."""
    from mpmlc.library.lint import lint_library

    for path in paths:
        lint_library(path, sink)
