"""The bake stage: evaluate the timeline at the frame times and write glTF, trace, captions.

    Timeline --evaluate--> BakedTrack per entity (F, J, 4) --gltf_writer--> Scene objects
             --gltf_pack--> glTF + blob --> .glb / .gltf   (+ trace JSON, WebVTT)

Modules: `evaluate` (frame times, segments, sign continuity), `layers` (secondary
motion), `keys` (``--tolerance``), `figure` (capsules for meshless skeletons),
`gltf_writer` (one builder per glTF concept), `gltf_pack` (the packing pass and
serialisation), `trace`, `captions`, `atomic` (all-or-nothing output).
"""

from __future__ import annotations

import math
from collections.abc import Collection
from pathlib import Path
from typing import TYPE_CHECKING, Any

from mpmlc.diagnostics import Sink, Span, codes

if TYPE_CHECKING:
    from mpmlc.bake.options import BakeOptions, Progress
    from mpmlc.timeline.types import Timeline

MAX_FPS = 240.0
# The bake's limit, in memory and output size, estimated before it starts. Entities are
# evaluated one at a time (evaluate.iter_timeline), so the float64 poses of one entity
# are alive at once: about 120 bytes a joint-frame at its peak (measured: one 52-joint
# agent for an hour at 30 fps, 5.6e6 joint-frames, 690 MB). The output is at most 16
# bytes a joint-frame of all entities (float32 xyzw; fewer when joints keep still), held
# up to three times (channels, buffer, file bytes) before it is written.
PEAK_BYTES_PER_JOINT_FRAME = 120
OUTPUT_BYTES_PER_JOINT_FRAME = 16
BASE_BYTES = 150 * 2**20  # Python, numpy, the model and the timeline
MAX_BAKE_BYTES = 3 * 2**30  # two 52-joint agents for an hour bake at 30 or 60 fps
MAX_OUTPUT_BYTES = 2**30  # a GLB beyond 1 GB opens in no viewer anyway


def bake_size(frames: int, joints: list[int]) -> tuple[int, int]:
    """(estimated peak memory, largest output) in bytes for `frames` of these entities.

    >>> peak, out = bake_size(108_002, [52, 52])  # two agents, an hour at 30 fps
    >>> round(peak / 2**30, 2), round(out / 2**20)
    (1.28, 171)
    """
    output = frames * sum(joints) * OUTPUT_BYTES_PER_JOINT_FRAME
    peak = BASE_BYTES + frames * max(joints, default=0) * PEAK_BYTES_PER_JOINT_FRAME
    return peak + 3 * output, output


def _check_options(options: BakeOptions, sink: Sink) -> bool:
    from mpmlc.bake.formats import suffix_problem

    problem = suffix_problem(options.output)
    if problem is not None:
        sink.error(codes.BAD_OUTPUT_NAME, problem, Span(str(options.output)))
        return False
    if options.audio is not None and options.audio.suffix.lower() != ".wav":
        sink.error(codes.BAD_AUDIO_NAME, f"'{options.audio}' must end in .wav",
                   Span(str(options.audio)))
        return False
    if not (math.isfinite(options.fps) and 0.0 < options.fps <= MAX_FPS):
        sink.error(codes.BAD_OPTION,
                   f"--fps must be above 0 and at most {MAX_FPS:g}, not {options.fps}")
        return False
    if not (math.isfinite(options.tolerance) and 0.0 <= options.tolerance <= 0.5):
        sink.error(codes.BAD_OPTION,
                   f"--tolerance must be between 0 and 0.5 rad, not {options.tolerance}")
        return False
    return True


def _check_avatars(timeline: Timeline, options: BakeOptions, sink: Sink) -> bool:
    """A .vrm is one VRM avatar's file (S267 otherwise; formats.choose_tracks left one
    agent); in a glTF scene the first VRM avatar keeps its file, any other one is
    written as a plain body (S268)."""
    avatars = [t for t in timeline.tracks if t.library.skeleton.avatar is not None]
    if options.output.suffix.lower() == ".vrm" and not avatars:
        names = ", ".join(
            f"{t.entity.name} ({(t.library.skeleton.source or Path('?')).name}"
            f"{'' if t.library.skeleton.avatar is not None else ': not a VRM'})"
            for t in timeline.tracks)
        sink.error(codes.VRM_OUTPUT_NOT_VRM, f"'{options.output}': a .vrm is the file of "
                   f"a VRM avatar, and this bake's agent is {names}",
                   Span(str(options.output)),
                   hint="bake to .glb, or give the agent a .vrm model (docs/characters.md, "
                        "VRM avatars)")
        return False
    for track in avatars[1:]:
        sink.note(codes.VRM_CONTENT_DROPPED, f"{track.entity.name}: only the first VRM avatar "
                  f"of a bake keeps its file; {avatars[0].entity.name}'s does, this one is "
                  "written as a plain body (material factors, no textures or VRM extensions)",
                  track.entity.span, hint="bake each VRM avatar into a file of its own")
    return True


def _mask_gltf(gltf: Any, secrets: Collection[str]) -> None:
    """Mask password-like values in every name and extras of the glTF (in place)."""
    from mpmlc.diagnostics.core import mask, mask_all

    if not secrets:
        return
    for kind in ("scenes", "nodes", "meshes", "skins", "materials", "animations",
                 "accessors", "bufferViews", "buffers"):
        for item in getattr(gltf, kind, None) or []:
            if isinstance(getattr(item, "name", None), str):
                item.name = mask(item.name, secrets)
            if getattr(item, "extras", None):
                item.extras = mask_all(item.extras, secrets)
    if getattr(gltf, "extras", None):
        gltf.extras = mask_all(gltf.extras, secrets)


def render_outputs(timeline: Timeline, options: BakeOptions,
                   progress: Progress | None = None,
                   secrets: Collection[str] = ()) -> list[tuple[Path, bytes]]:
    """Every output file's bytes, in memory: [(path, data), ...], glTF first; the values
    in ``secrets`` (password-like properties) are masked in all of them."""
    from mpmlc import __version__
    from mpmlc.bake.audio import audio_path, audio_wav
    from mpmlc.bake.captions import webvtt
    from mpmlc.bake.evaluate import iter_timeline
    from mpmlc.bake.formats import build_document, serialise
    from mpmlc.bake.trace import trace_bytes

    def step(fraction: float) -> None:
        if progress is not None:
            progress(min(max(fraction, 0.0), 1.0))

    baked = iter_timeline(timeline, options.fps, options.secondary,
                              lambda f: step(0.75 * f))
    gltf, blob, base = build_document(timeline, baked, options, __version__)
    step(0.85)
    _mask_gltf(gltf, secrets)
    data = serialise(gltf, blob, options.output, base)
    step(0.95)
    files: list[tuple[Path, bytes]] = [(options.output, data)]
    if options.trace is not None:
        files.append((options.trace, trace_bytes(timeline, options.fps, __version__,
                                                 secrets)))
    if options.captions is not None:
        files.append((options.captions, webvtt(timeline, secrets)))
    wav = audio_path(timeline, options)
    if wav is not None:
        sound = audio_wav(timeline)
        assert sound is not None  # audio_path said there is sound
        files.append((wav, sound))
    return files


def bake_timeline(timeline: Timeline, options: BakeOptions, sink: Sink,
                  progress: Progress | None = None) -> bool:
    """Write the glTF (and the trace and captions when asked) atomically.

    Returns True when every output was written; otherwise diagnostics are in ``sink``
    and no output file was created or changed.
    """
    from mpmlc.atomic import write_all
    from mpmlc.bake.audio import audio_path

    if not _check_options(options, sink):
        return False
    if not timeline.tracks:
        sink.error(codes.NOTHING_TO_BAKE,
                   "nothing to bake: no human entity with a skeleton to animate",
                   hint="give an entity type=\"human\" and a model or motions resource")
        return False
    from mpmlc.bake.formats import check_tracks, choose_tracks

    chosen = choose_tracks(timeline, options, sink)
    if chosen is None or not check_tracks(chosen, options, sink):
        return False
    timeline = chosen
    joints = [len(track.library.skeleton.names) for track in timeline.tracks]
    frames = math.floor(timeline.duration * options.fps) + 2
    peak, output = bake_size(frames, joints)
    if peak > MAX_BAKE_BYTES or output > MAX_OUTPUT_BYTES:
        sink.error(codes.BAKE_TOO_LARGE, f"the bake would need about {peak / 2**30:.1f} GB of "
                   f"memory and write up to {output / 2**20:,.0f} MB ({timeline.duration:.0f} s at "
                   f"{options.fps:g} fps, {len(joints)} entities, {sum(joints)} joints), "
                   f"above the limits of {MAX_BAKE_BYTES / 2**30:g} GB and "
                   f"{MAX_OUTPUT_BYTES / 2**20:,.0f} MB",
                   hint="lower --fps, or bake a shorter presentation")
        return False
    if not _check_avatars(timeline, options, sink):
        return False
    from mpmlc.bake.gltf_writer import lip_sync

    speaking = {u.entity for u in timeline.utterances if u.audio is not None}
    for track in timeline.tracks:
        if track.entity.name in speaking and lip_sync(track) is None:
            sink.note(codes.NO_MOUTH, f"{track.entity.name} speaks but its character has "
                      "neither mouth morph targets nor a jaw bone: no lip sync",
                      track.entity.span,
                      hint="name morph targets after the visemes aa, ih, ou, ee, oh, closed "
                      "(docs/speech.md), or give the skeleton a jaw joint")
    files = render_outputs(timeline, options, progress, timeline.secrets)
    if options.strict and sink.warnings:  # warnings fail a --strict bake: write nothing
        return False
    try:
        write_all(files)
    except OSError as exc:
        reason = exc.strerror or exc.__class__.__name__
        target = Path(exc.filename) if exc.filename else options.output
        sink.error(codes.OUTPUT_UNWRITABLE,
                   f"cannot write '{target}': {reason}", Span(str(options.output)))
        return False
    wav = audio_path(timeline, options)
    if wav is not None:
        sink.note(codes.AUDIO_WRITTEN, f"wrote the audio track '{wav}' "
                  f"({timeline.duration:.2f} s, {timeline.synthesiser})", Span(str(wav)))
    if progress is not None:
        progress(1.0)
    return True
