"""One preview bake, in process through the pipeline API, into a private folder.

The outputs are read into memory and the folder emptied again, so the server only ever
hands out bytes it holds (never a path on disk). A failed bake yields its diagnostics and
no bake: the caller keeps playing the last good one.
"""

from __future__ import annotations

import json
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mpmlc.diagnostics import Diagnostic, Severity, Sink
from mpmlc.diagnostics.render import SourceCache, plain, render_json, render_text
from mpmlc.records import dataclass

if TYPE_CHECKING:
    from mpmlc.pipeline import LoadLibrary
    from mpmlc.timeline.types import Timeline


@dataclass(frozen=True)
class PreviewOptions:
    """What every preview bake of a session shares (built by cli.py)."""

    document: Path
    resource_dirs: tuple[Path, ...] = ()
    events: tuple[tuple[str, float], ...] = ()  # from the command line, kept on every bake
    max_duration: float = 3600.0
    fps: float = 30.0


@dataclass(frozen=True)
class Baked:
    """The bytes of one good bake, as the page fetches them."""

    glb: bytes
    trace: bytes
    captions: bytes
    audio: bytes | None  # a WAV when the bake has a speech track
    duration: float


@dataclass(frozen=True)
class Outcome:
    """What one bake gave: a bake (or None), its diagnostics, and what to watch next."""

    baked: Baked | None
    diagnostics: tuple[dict[str, Any], ...]  # render_json's rows
    diagnostics_text: str  # as `mpmlc bake --no-color` prints them
    perceptions: tuple[str, ...]  # the document's, for the page's buttons
    watched: frozenset[Path]  # the document, its models, libraries, skeletons, footage
    seconds: float  # wall time of the bake


def rebake(options: PreviewOptions, page_events: tuple[tuple[str, float], ...],
           workdir: Path, load: LoadLibrary | None = None) -> Outcome:
    """Bake the document with the command line's and the page's outside events.
    ``load`` reads a library (default: afresh; the session passes one cache that keeps a
    library while its files are unchanged, most of a small bake's time)."""
    from mpmlc.bake.options import BakeOptions
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import bake, validate
    from mpmlc.timeline.options import TimelineOptions

    started = time.perf_counter()
    sink = Sink()
    front = FrontOptions(options.resource_dirs)
    # the front end alone is a few ms: it gives the perceptions even when a later stage fails
    document = validate(options.document, front, Sink())
    perceptions = tuple(p.name for p in document.perceptions) if document else ()
    events = tuple(sorted(options.events + page_events, key=lambda e: e[1]))
    with tempfile.TemporaryDirectory(prefix="bake-", dir=workdir) as folder:
        out = Path(folder)
        bake_options = BakeOptions(output=out / "scene.glb", fps=options.fps,
                                   trace=out / "trace.json", captions=out / "captions.vtt",
                                   timeline=TimelineOptions(events, options.max_duration))
        timeline = bake(options.document, front, bake_options, sink, load=load)
        baked = None
        if timeline is not None and not sink.has_errors:
            # a speech track, where the bake writes one by default: beside the glTF
            audio = out / "scene.wav"
            baked = Baked((out / "scene.glb").read_bytes(), (out / "trace.json").read_bytes(),
                          (out / "captions.vtt").read_bytes(),
                          audio.read_bytes() if audio.is_file() else None, timeline.duration)
    shown = sorted((d for d in sink.diagnostics if d.severity is not Severity.NOTE),
                   key=Diagnostic.sort_key)
    text = plain(render_text(shown, SourceCache(sink.redact)))
    rows = tuple(json.loads(render_json(shown)))
    watched = {options.document.resolve()}
    if timeline is not None:
        watched |= watched_files(timeline)
    elif document is not None:
        watched |= {p for e in document.entities
                    for p in (e.model_path, e.library_path) if p is not None}
    return Outcome(baked, rows, text, perceptions, frozenset(watched),
                   time.perf_counter() - started)


def watched_files(timeline: Timeline) -> set[Path]:
    """Every file a bake of this timeline read besides the document: models, libraries,
    their skeletons, rest-pose and footage files (resolved as the library loader does),
    and each model's bone map beside it (watched even while absent: adding one matters)."""
    from mpmlc.library.bonemap import sidecar_path
    from mpmlc.library.fitting import library_files

    files: set[Path] = set()
    for track in timeline.tracks:
        entity, decl = track.entity, track.library.decl
        models = [p for p in (entity.model_path, track.library.skeleton.source)
                  if p is not None]
        files.update(models + [sidecar_path(m) for m in models])
        files.update(p for p in (entity.library_path, decl.path) if p is not None)
        files.update(library_files(decl))
    return {p.resolve() for p in files}
