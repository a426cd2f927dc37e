"""Load a motion library: the declaration, the skeleton, and every sample's footage fitted
to the skeleton as a SampleTrack on all joints (in skeleton order).

`read_footage` is shared with lint, so a library is read once and each diagnostic is
found once. `load_library` refuses (returns None) a library with any error that makes
its arrays meaningless: LP001-LP003, LP010, LP011, LP020, LP041.
"""

from __future__ import annotations

from pathlib import Path

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.library.decl import LibraryDecl, SampleDecl
from mpmlc.library.fitting import fit, resolve
from mpmlc.library.footage import Footage
from mpmlc.library.reader import read_library_decl
from mpmlc.library.rules import run_rules
from mpmlc.library.types import Library, LoadedLibrary, Skeleton, motion_data
from mpmlc.paths import name_too_long


def _refused(what: str, value: str, library: Path, span: Span, sink: Sink) -> None:
    if name_too_long(value):
        sink.error(codes.FOOTAGE_UNREADABLE, f"{what} '{value[:60]}...' is refused: its file "
                   "name is too long for the file system", span,
                   hint="a file name has at most 255 bytes, a path 4095")
        return
    sink.error(codes.FOOTAGE_UNREADABLE,
               f"{what} '{value[:200]}' leaves the library's folder (refused)", span,
               hint=f"footage and skeleton paths are relative to the library file and stay "
                    f"in its folder ({library.parent})")


def read_footage(path: Path, sink: Sink) -> LoadedLibrary | None:
    """The declaration, skeleton and footage (None only when the declaration is bad)."""
    from mpmlc.library.bvh import bvh_footage, read_bvh, scale_fits
    from mpmlc.library.gltf_footage import gltf_footage, open_gltf
    from mpmlc.library.skeleton import read_skeleton

    decl = read_library_decl(path, sink)
    if decl is None:
        return None
    skeleton_file = resolve(path, decl.skeleton)
    if skeleton_file is None:
        _refused("the skeleton", decl.skeleton, path, decl.span, sink)
        skeleton = None
    else:
        skeleton = read_skeleton(skeleton_file, decl.skeleton_scale, sink, decl.span)
    if skeleton is not None:
        from mpmlc.library.restpose import apply_rest_pose

        skeleton = apply_rest_pose(decl, skeleton, sink)
    if skeleton is not None:
        skeleton = with_humanoid(skeleton, decl, sink)
    loaded = LoadedLibrary(decl, skeleton)
    files: dict[Path, object] = {}
    for motion in decl.motions:
        for sample in motion.samples:
            file = resolve(path, sample.footage)
            if file is None:
                _refused(f"sample '{sample.name}': footage", sample.footage, path,
                         sample.span, sink)
                loaded.footage[(motion.name, sample.name)] = None
                continue
            key = file.resolve() if file.exists() else file
            label = sample.footage
            if not file.is_file():
                sink.error(codes.FOOTAGE_UNREADABLE,
                           f"sample '{sample.name}': footage '{sample.footage}' "
                           + ("is not a regular file (a folder, pipe or device)"
                              if file.exists() else "does not exist"),
                           sample.span, hint="the footage path is relative to the library "
                           f"file ({path.parent})")
                loaded.footage[(motion.name, sample.name)] = None
                continue
            footage: Footage | None = None
            if file.suffix.lower() == ".bvh":
                if key not in files:
                    files[key] = read_bvh(file, sink, sample.span, label)
                bvh = files[key]
                if bvh is not None and scale_fits(bvh, sample.scale, sink,  # type: ignore[arg-type]
                                                  sample.span, f"sample '{sample.name}'"):
                    footage = bvh_footage(bvh, sample.scale, label)  # type: ignore[arg-type]
            else:
                if key not in files:
                    files[key] = open_gltf(file, sink, sample.span, label)
                gf = files[key]
                if gf is not None:
                    footage = gltf_footage(gf, sample.animation, sink,  # type: ignore[arg-type]
                                           sample.span, label)
            loaded.footage[(motion.name, sample.name)] = footage
            if footage is not None and skeleton is not None:
                track = fit(footage, skeleton, sample, sink)
                if track is not None:
                    loaded.tracks[(motion.name, sample.name)] = track
    return loaded


def with_humanoid(skeleton: Skeleton, decl: LibraryDecl, sink: Sink) -> Skeleton | None:
    """The skeleton with its humanoid map: the library's <BoneMap> (checked: LP004) over
    the guess from the joint names; a skeleton without a map whose names match no
    convention stays without one (it can still be baked on itself). LP006 (a note)
    says which map was used."""
    import dataclasses

    from mpmlc.library.bonemap import humanoid_map
    from mpmlc.library.humanoid import guess_map

    label = f"the skeleton {decl.skeleton}"
    if decl.bone_map is None:
        guess = guess_map(skeleton.names)
        if guess.missing():
            return skeleton
        found = guess
    else:
        mapped = humanoid_map(skeleton.names, decl.bone_map, sink, decl.span, label,
                              "add <Bone> elements to the library's <BoneMap>")
        if mapped is None:
            return None
        found = mapped
    sink.note(codes.BONE_MAP_USED, f"{label}: humanoid bones by {found.how}: "
              f"{found.describe(skeleton.names)}", decl.bone_map.span if decl.bone_map
              else decl.span)
    return dataclasses.replace(skeleton, humanoid=found)


STRUCTURAL = (codes.LIBRARY_SCHEMA, codes.FOOTAGE_UNREADABLE, codes.SKELETON_MISMATCH,
              codes.BONE_MAP, codes.BAD_REST_POSE, codes.BOUNDARY_COUNT, codes.BOUNDARY_ORDER,
              codes.BAD_POSITION, codes.BAD_VALUES)


def load_library(path: Path, sink: Sink) -> Library | None:
    """Read a library with its skeleton and footage into arrays (types.py); None when it
    has errors that make the arrays meaningless (those are reported; run lint-phases for
    the rest)."""
    local = Sink()
    loaded = read_footage(path, local)
    if loaded is not None:
        run_rules(loaded, local, only=STRUCTURAL)
    sink.extend([d for d in local.diagnostics if d.severity.value == "error"])
    if loaded is None or local.has_errors or loaded.skeleton is None:
        return None
    motions = {m.name: motion_data(m, loaded.tracks) for m in loaded.decl.motions}
    return Library(loaded.decl, loaded.skeleton, motions)


def span_of(sample: SampleDecl, boundary: int | None = None) -> Span:
    if boundary is not None and 0 <= boundary < len(sample.boundary_spans):
        return sample.boundary_spans[boundary]
    return sample.span
