"""A library's declared rest pose: where the body stands between gestures.

``<RestPose footage="take.bvh" frame="120"/>`` (or ``time="2.0"``; ``animation="idle"``
for a glTF; without ``footage`` the skeleton file itself, so ``<RestPose
animation="rest"/>`` names a pose stored in it). Without a declaration the body rests
in the skeleton's own pose (a BVH: every rotation zero, which for CMU capture is a
T-pose). The pose becomes the skeleton's ``rest_rotations`` (and the root's rest
translation); what the file was built in stays as ``bind_rotations``, which retargeting
compares. LP033 then measures against the declared pose. Mistakes are LP005. A BVH
rest pose is read with the library's ``skeletonScale``.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from mpmlc.diagnostics import Sink, codes
from mpmlc.library.decl import LibraryDecl, SampleDecl
from mpmlc.library.fitting import fit, resolve
from mpmlc.library.footage import Footage
from mpmlc.library.types import Skeleton
from mpmlc.motion import sampling


def _read(file: Path, decl: LibraryDecl, sink: Sink) -> Footage | None:
    from mpmlc.library.bvh import bvh_footage, read_bvh, scale_fits
    from mpmlc.library.gltf_footage import gltf_footage, open_gltf

    rest = decl.rest_pose
    assert rest is not None
    label = rest.footage or decl.skeleton
    if file.suffix.lower() == ".bvh":
        bvh = read_bvh(file, sink, rest.span, label)
        if bvh is None or not scale_fits(bvh, decl.skeleton_scale, sink, rest.span, "rest pose"):
            return None
        return bvh_footage(bvh, decl.skeleton_scale, label)
    gf = open_gltf(file, sink, rest.span, label)
    return gltf_footage(gf, rest.animation, sink, rest.span, label) if gf is not None else None


def apply_rest_pose(decl: LibraryDecl, skeleton: Skeleton, sink: Sink) -> Skeleton | None:
    """The skeleton resting in the declared pose; the skeleton as it is without a
    declaration; None with LP005 (or the footage's LP002/LP003) when it cannot be used."""
    rest = decl.rest_pose
    if rest is None:
        return skeleton
    name = rest.footage or decl.skeleton
    file = resolve(decl.path, name)
    if file is None or not file.is_file():
        sink.error(codes.BAD_REST_POSE, f"rest pose: footage '{name[:200]}' "
                   + ("leaves the library's folder" if file is None else "does not exist"),
                   rest.span, hint="the path is relative to the library file and stays in "
                   "its folder")
        return None
    footage = _read(file, decl, sink)
    if footage is None:
        return None
    sample = SampleDecl("rest pose", name, (), (), rest.span, rest.animation,
                        decl.skeleton_scale)
    track = fit(footage, skeleton, sample, sink)
    if track is None:
        return None
    frames = track.times.shape[0]
    if rest.time is not None:
        lo, hi = float(track.times[0]), float(track.times[-1])
        if not lo - 1e-6 <= rest.time <= hi + 1e-6:
            sink.error(codes.BAD_REST_POSE, f"rest pose: time {rest.time:g} s is outside {name} "
                       f"({lo:g} .. {hi:g} s)", rest.span, hint="pick a time inside the footage")
            return None
        at = np.array([rest.time])
    else:
        frame = rest.frame or 0
        if frame >= frames:
            sink.error(codes.BAD_REST_POSE, f"rest pose: frame {frame} is past the end of {name} "
                       f"({frames} frames, 0 .. {frames - 1})", rest.span,
                       hint="frames count from 0")
            return None
        at = track.times[frame:frame + 1]
    pose = sampling.sample_rotations(track.times, track.rotations, at)[0]
    root = sampling.sample_translations(track.times, track.translations, at)[0]
    translations = np.array(skeleton.rest_translations, dtype=np.float64)
    translations[skeleton.root] = root
    return dataclasses.replace(skeleton, rest_rotations=pose, rest_translations=translations,
                               bind_rotations=skeleton.bind)
