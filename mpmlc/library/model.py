"""The model is the body: an entity's model file, its humanoid map, and the library
retargeted onto it (once per library and model, before any blending).

`load_model` reads the model's first skin (joints, rest pose, every skinned primitive with
its material) and its humanoid map: the sidecar bone map ``<stem>.bones.xml`` beside it
(LP004 for its mistakes) over the guess from the joint names. `body_library` returns the
library as the model plays it: the model's skeleton (its limb lengths for eq. 5, its
mesh), resting in the library's rest pose carried over, every sample's footage
retargeted (`mpmlc.motion.retarget`). A model that cannot play the library is S254;
humanoid bones of the library that the model lacks are one S255 note.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.library.types import Library, Skeleton
from mpmlc.motion.blend import SampleTrack

if TYPE_CHECKING:  # a run whose models are its libraries' skeletons reads no glTF here
    from mpmlc.library.gltf_footage import GltfFile
    from mpmlc.motion.retarget import RetargetPlan, Skel


def read_model(path: Path, sink: Sink, span: Span) -> Skeleton | None:
    """The model's skeleton with its mesh (no humanoid map yet); None with S254. A .vrm
    comes with its humanoid map and its whole file (mpmlc.vrm.body); None with S26x."""
    from mpmlc.library.gltf_footage import open_gltf
    from mpmlc.library.skeleton import skeleton_from_gltf

    if path.suffix.lower() == ".vrm":
        from mpmlc.vrm.body import read_vrm_model

        return read_vrm_model(path, sink, span)

    local = Sink()
    gf = open_gltf(path, local, span, path.name)
    skeleton = skeleton_from_gltf(gf, local, span) if gf is not None else None
    if skeleton is None or skeleton.mesh is None:
        reason = (local.errors[0].message if local.errors
                  else f"{path.name}: the skin has no skinned triangle mesh")
        sink.error(codes.MODEL_UNUSABLE, f"the model cannot be a body: {reason}", span,
                   hint="export the character as glTF with its armature and skinned mesh "
                        "(docs/characters.md)")
        return None
    if gf is not None:
        _note_textures(gf, sink, span)
    return skeleton


def same_rig(model: Skeleton, library: Library) -> Library | None:
    """The library played on `model` by joint name, when the model is a rig of the
    library's own skeleton (the same joint names and tree): no humanoid map needed."""
    source = library.skeleton
    if model.names != source.names or not np.array_equal(model.parents, source.parents):
        return None
    body = dataclasses.replace(model, rest_rotations=source.rest_rotations,
                               bind_rotations=model.bind, humanoid=source.humanoid)
    return Library(library.decl, body, library.motions)


def load_model(path: Path, sink: Sink, span: Span) -> Skeleton | None:
    """The model's skeleton with its mesh and humanoid map; None with S254 (or LP004 in
    its bone map) when it cannot be a body."""
    skeleton = read_model(path, sink, span)
    if skeleton is None or skeleton.humanoid is not None:  # a VRM maps itself
        return skeleton
    return with_map(skeleton, path, sink, span)


def with_map(skeleton: Skeleton, path: Path, sink: Sink, span: Span) -> Skeleton | None:
    """The model with its humanoid map: its sidecar bone map over the guess."""
    from mpmlc.library.bonemap import humanoid_map, read_sidecar, sidecar_path

    sidecar = sidecar_path(path)
    decl = read_sidecar(sidecar, sink) if sidecar.is_file() else None
    if sidecar.is_file() and decl is None:
        return None
    found = humanoid_map(skeleton.names, decl, sink, span, f"the model {path.name}",
                         f"write a bone map {sidecar.name} beside the model "
                         "(docs/characters.md)",
                         code=codes.BONE_MAP if decl is not None else codes.MODEL_UNUSABLE)
    if found is None:
        return None
    return dataclasses.replace(skeleton, humanoid=found)


def _note_textures(gf: GltfFile, sink: Sink, span: Span) -> None:
    doc = gf.doc
    textured = [str(m.name or i) for i, m in enumerate(doc.materials or [])
                if m.normalTexture or m.emissiveTexture or m.occlusionTexture
                or (m.pbrMetallicRoughness is not None
                    and (m.pbrMetallicRoughness.baseColorTexture
                         or m.pbrMetallicRoughness.metallicRoughnessTexture))]
    if textured:
        sink.note(codes.TEXTURES_DROPPED, "the model's textures are not carried into the "
                  f"bake (materials {', '.join(textured[:6])}): their colour and roughness "
                  "factors are",
                  span, hint="bake colours into the materials' factors for now")


def _skel(skeleton: Skeleton) -> Skel:
    from mpmlc.motion.retarget import Skel

    assert skeleton.humanoid is not None
    return Skel(np.asarray(skeleton.parents), np.asarray(skeleton.rest_translations),
                np.asarray(skeleton.bind), dict(skeleton.humanoid.bones))


def _retarget_tracks(plan: RetargetPlan,
                     tracks: tuple[SampleTrack, ...]) -> tuple[SampleTrack, ...]:
    """All of a motion's samples in one call (frames concatenated), then split again."""
    sizes = [t.times.shape[0] for t in tracks]
    rotations = plan.rotations(np.concatenate([t.rotations for t in tracks]))
    root = plan.root_translation(np.concatenate([t.rotations for t in tracks]),
                                 np.concatenate([t.translations for t in tracks]))
    out = []
    start = 0
    for track, size in zip(tracks, sizes):
        # each sample's frames on their own: make_continuous ran over the joined frames,
        # which only ever flips a whole quaternion's sign
        r = np.ascontiguousarray(rotations[start:start + size])
        t = np.ascontiguousarray(root[start:start + size])
        start += size
        r.setflags(write=False)
        t.setflags(write=False)
        out.append(SampleTrack(track.times, r, t))
    return tuple(out)


def body_library(library: Library, model: Skeleton, sink: Sink, span: Span) -> Library | None:
    """`library` retargeted onto `model` (both humanoid); None with S254 otherwise."""
    from mpmlc.motion.retarget import DegenerateBody, plan_retarget

    source = library.skeleton
    if source.humanoid is None:
        sink.error(codes.MODEL_UNUSABLE, "the motion library's skeleton "
                   f"({library.decl.skeleton}) has no humanoid bone map, so its motion cannot "
                   "be carried onto the model", span,
                   hint=f"add a <BoneMap> to {library.decl.path.name} (docs/characters.md); "
                        "`mpmlc lint-phases -v` shows what was guessed")
        return None
    assert model.humanoid is not None
    dropped = [b for b in source.humanoid.bones if b not in model.humanoid.bones]
    if dropped:
        sink.note(codes.RETARGET_DROPPED, f"the model lacks {len(dropped)} humanoid "
                  "bone(s) the library animates; their motion is dropped: "
                  f"{', '.join(dropped)}", span,
                  hint="map them in the model's bone map if it has such joints")
    root = source.root
    try:
        plan = plan_retarget(_skel(source), _skel(model), np.asarray(source.rest_rotations),
                             np.asarray(source.rest_translations[root]))
    except DegenerateBody as exc:
        sink.error(codes.MODEL_UNUSABLE, f"the library cannot be retargeted onto the model: "
                   f"{exc} (in the model's or the library's rest pose)", span,
                   hint="check the bone map: hips, head and both upper arms must be where "
                        "a body has them")
        return None
    rest = plan.rotations(np.asarray(source.rest_rotations)[None])[0]
    translations = np.array(model.rest_translations, dtype=np.float64)
    translations[model.root] = plan.root_translation(
        np.asarray(source.rest_rotations)[None],
        np.asarray(source.rest_translations[root])[None])[0]
    body = dataclasses.replace(model, rest_rotations=rest, rest_translations=translations,
                               bind_rotations=model.bind)
    motions = {name: dataclasses.replace(m, tracks=_retarget_tracks(plan, m.tracks))
               for name, m in library.motions.items()}
    return Library(library.decl, body, motions)


def body_for(library: Library, path: Path, models: dict[Path, Skeleton | None], sink: Sink,
             span: Span) -> Library | None:
    """The library as the model at `path` plays it: by joint name when the model rigs the
    library's own skeleton, else retargeted through both humanoid maps. `models` caches
    the models read so far (None: it failed, already reported)."""
    if path not in models:
        models[path] = read_model(path, sink, span)
    model = models[path]
    if model is None:
        return None
    direct = same_rig(model, library)
    if direct is not None:
        return direct
    if model.humanoid is None:
        mapped = with_map(model, path, sink, span)
        if mapped is None:
            models[path] = None
            return None
        models[path] = model = mapped
    return body_library(library, model, sink, span)


def same_file(a: Path | None, b: Path | None) -> bool:
    if a is None or b is None:
        return False
    try:
        return a.resolve() == b.resolve()
    except OSError:
        return False

