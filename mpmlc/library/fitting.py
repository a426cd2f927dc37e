"""Footage fitted to a skeleton, and the files a library names (shared by load and the
rest pose, so that neither imports the other)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mpmlc.diagnostics import Sink, codes
from mpmlc.library.decl import LibraryDecl, SampleDecl
from mpmlc.library.footage import Footage
from mpmlc.library.types import Skeleton
from mpmlc.motion import quat
from mpmlc.motion.blend import SampleTrack
from mpmlc.paths import name_too_long


def resolve(library: Path, relative: str) -> Path | None:
    """The file a footage or skeleton path names: relative to the library file and, once
    symlinks are resolved, inside its folder; None (refused) for an absolute path or one
    that leaves the folder, so nothing outside a library is ever read."""
    given = Path(relative)
    if given.is_absolute() or not relative.strip() or name_too_long(relative):
        return None
    folder = library.parent.resolve()
    try:
        real = (folder / given).resolve()
    except (OSError, RuntimeError):  # a symlink loop: reported as missing
        return folder / given
    return real if real.is_relative_to(folder) else None


def library_files(decl: LibraryDecl, unique: bool = False) -> list[Path]:
    """Every file loading this library reads besides the library itself: its skeleton,
    its rest-pose footage and every sample's footage (resolved; refused paths left out;
    `unique`: each name once, as samples often share a file).
    A cache or a watcher that misses one serves a stale library."""
    names = [decl.skeleton] + [s.footage for m in decl.motions for s in m.samples]
    if decl.rest_pose is not None and decl.rest_pose.footage:
        names.append(decl.rest_pose.footage)
    if unique:
        names = list(dict.fromkeys(names))
    return [p for p in (resolve(decl.path, n) for n in names) if p is not None]


def fit(footage: Footage, skeleton: Skeleton, sample: SampleDecl,
        sink: Sink) -> SampleTrack | None:
    """A footage on every skeleton joint: joints it does not animate keep their rest
    rotation; the root translation is the footage's (else the rest translation).
    LP003 when it animates a joint the skeleton lacks."""
    index = {n: j for j, n in enumerate(skeleton.names)}
    unknown = sorted(set(footage.names) - set(index))
    if unknown:
        sink.error(codes.SKELETON_MISMATCH,
                   f"sample '{sample.name}': footage {footage.label} animates "
                   f"{len(unknown)} joint(s) the skeleton does not have: "
                   f"{', '.join(unknown[:8])}{' ...' if len(unknown) > 8 else ''}",
                   sample.span, hint="rename the joints in the footage, or use footage of "
                   "this skeleton")
        return None
    frames = footage.times.shape[0]
    rest = skeleton.rest_rotations
    rotations = np.broadcast_to(rest, (frames, *rest.shape)).copy()
    if footage.names:
        columns = np.array([index[n] for n in footage.names])
        rotations[:, columns] = footage.rotations
    rotations = quat.make_continuous(rotations, axis=0)
    rotations.setflags(write=False)  # shared by every segment; blend caches what it finds
    root = skeleton.root
    moved = footage.translations.get(skeleton.names[root])
    translations = (moved.copy() if moved is not None
                    else np.tile(skeleton.rest_translations[root], (frames, 1)))
    times = footage.times.copy()
    times.setflags(write=False)  # read-only like the rotations: blend caches the footage
    translations.setflags(write=False)  # end to end (all samples in one call)
    return SampleTrack(times, rotations, translations)
