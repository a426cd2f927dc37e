"""The bake's model outputs by suffix: what `-o` may end in, what each needs, and the
document each writes. One table (`SUFFIXES`) for the CLI and the bake to share, so
another output (a `.vrm`) is one entry and its functions here.

- `.glb` / `.gltf`: every animated entity (or the one `--entity` names) and the props;
- `.vrm`: one agent whose model is a VRM avatar: the avatar's own file with the
  animation added (bake/avatar.py; S267 for another model);
- `.vrma`: one agent as a VRM Animation 1.0 (mpmlc/vrm/animation.py): the only agent,
  or the one `--entity` names (S270 without it when there are several).
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import replace
from pathlib import Path
from typing import TYPE_CHECKING

from mpmlc.diagnostics import Sink, Span, codes

if TYPE_CHECKING:
    import pygltflib

    from mpmlc.bake.evaluate import BakedTrack
    from mpmlc.bake.options import BakeOptions
    from mpmlc.timeline.types import Timeline
    from mpmlc.vrm.avatar import VrmAvatar

SUFFIXES: dict[str, str] = {".glb": "glTF binary", ".gltf": "glTF text",
                            ".vrm": "a VRM avatar's own file, animated (one agent)",
                            ".vrma": "VRM Animation 1.0 of one agent"}
ONE_AGENT = frozenset({".vrm", ".vrma"})  # outputs that hold a single agent


def suffix_problem(output: Path) -> str | None:
    """Why `output` cannot be written (its suffix), or None.

    >>> suffix_problem(Path("talk.txt"))
    "'talk.txt' must end in .glb, .gltf, .vrm or .vrma"
    >>> suffix_problem(Path("talk.VRMA")) is None
    True
    """
    if output.suffix.lower() in SUFFIXES:
        return None
    *rest, last = SUFFIXES
    return f"'{output}' must end in {', '.join(rest)} or {last}"


def usage_problem(output: Path, audio: Path | None) -> tuple[str, str] | None:
    """(option, why) when `-o` or `--audio` has a suffix bake cannot write, else None."""
    problem = suffix_problem(output)
    if problem is not None:
        return "-o", problem
    if audio is not None and audio.suffix.lower() != ".wav":
        return "--audio", f"'{audio}' must end in .wav"
    return None


def choose_tracks(timeline: Timeline, options: BakeOptions, sink: Sink) -> Timeline | None:
    """The timeline with the tracks this output bakes: the one `--entity` names, the
    only one for a one-agent output, or all; None with S270/S271 otherwise."""
    names = [track.entity.name for track in timeline.tracks]
    listed = ", ".join(names)
    span = Span(str(options.output))
    if options.entity is not None:
        chosen = [t for t in timeline.tracks if t.entity.name == options.entity]
        if not chosen:
            sink.error(codes.UNKNOWN_OUTPUT_ENTITY, f"--entity '{options.entity}' names no "
                       f"animated entity of the document; its agents are: {listed or 'none'}",
                       span, hint=f"write --entity {names[0]}" if names else None)
            return None
        return replace(timeline, tracks=tuple(chosen))
    if options.output.suffix.lower() in ONE_AGENT and len(names) > 1:
        sink.error(codes.ONE_AGENT_OUTPUT, f"'{options.output.name}' holds one agent and the "
                   f"document animates {len(names)}: {listed}", span,
                   hint=f"choose one with --entity NAME (--entity {names[0]})")
        return None
    return timeline


def check_tracks(timeline: Timeline, options: BakeOptions, sink: Sink) -> bool:
    """What a one-agent output needs of the agent's character: humanoid hips (S272)."""
    if options.output.suffix.lower() != ".vrma":
        return True
    from mpmlc.vrm.animation import humanoid_of

    for track in timeline.tracks:
        humanoid = humanoid_of(track.library.skeleton)
        if "hips" not in humanoid.bones:
            sink.error(codes.VRMA_NO_HUMANOID, f"the character of '{track.entity.name}' has "
                       "no humanoid hips bone, so no VRM Animation can be written of it",
                       track.entity.span, hint="give its model a bone map with hips "
                       "(docs/characters.md), or bake to .glb")
            return False
    return True


def build_document(timeline: Timeline, baked: Iterator[BakedTrack], options: BakeOptions,
                   version: str) -> tuple[pygltflib.GLTF2, bytes, VrmAvatar | None]:
    """The glTF document of the output (before masking), its binary buffer, and the VRM
    avatar whose own file it goes into (None: it is the whole file)."""
    from mpmlc.bake.gltf_pack import pack

    suffix = options.output.suffix.lower()
    if suffix == ".vrma":
        from mpmlc.vrm.animation import build_vrma, vrma_document

        return (*vrma_document(build_vrma(timeline, next(baked), version)), None)
    from mpmlc.bake.gltf_writer import build_scene

    scene = build_scene(timeline, baked, options.fps, options.tolerance, version,
                        vrm_frame=suffix == ".vrm")
    return (*pack(scene), scene.base)


def serialise(gltf: pygltflib.GLTF2, blob: bytes, output: Path,
              base: VrmAvatar | None = None) -> bytes:
    """The file's bytes: binary (GLB container) unless the suffix is .gltf; behind the
    VRM avatar's own file when there is one (bake/avatar.py)."""
    from mpmlc.bake.gltf_pack import to_glb, to_gltf

    binary = output.suffix.lower() != ".gltf"
    if base is not None:
        from mpmlc.bake.avatar import document_bytes, merged_document
        from mpmlc.bake.gltf_pack import json_dict

        return document_bytes(*merged_document(base, json_dict(gltf), blob), binary=binary)
    return to_glb(gltf, blob) if binary else to_gltf(gltf, blob)
