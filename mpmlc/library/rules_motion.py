"""Lint rules on the footage itself: holds, joint sets, rest ends, loop seams, sign flips.

Poses are compared per joint by the rotation angle between them, velocities by the norm
of the difference of local angular velocities (central differences, h = 1/240 s, as
motion.md's junctions use). Tolerances (docs/library.md): POSE_ANGLE, SPEED, SHIFT.
"""

from __future__ import annotations

import math

import numpy as np

from mpmlc.diagnostics import Sink, codes
from mpmlc.library.rules_structure import TIME_SLACK
from mpmlc.library.types import LoadedLibrary
from mpmlc.motion import quat, sampling
from mpmlc.motion.blend import SampleTrack

H = 1.0 / 240.0  # seconds, the difference step
POSE_ANGLE = math.radians(2.0)  # a hold or seam may differ in pose by this much per joint
SPEED = 0.25  # rad/s: ... and in angular velocity by this much
SHIFT = 0.01  # metres: ... and in root position by this much
REST_ANGLE = math.radians(15.0)  # LP033: entry start / exit end this near the rest pose


def _valid_boundaries(track: SampleTrack, b: tuple[float, ...], n: int) -> bool:
    arr = np.asarray(b, dtype=np.float64)
    return (arr.size == n + 1 and bool(np.all(np.isfinite(arr))) and bool(np.all(np.diff(arr) > 0))
            and arr[0] >= track.times[0] - TIME_SLACK and arr[-1] <= track.times[-1] + TIME_SLACK)


def _pose(track: SampleTrack, t: np.ndarray) -> np.ndarray:
    return sampling.sample_rotations(track.times, track.rotations, t)


def _compare(track: SampleTrack, names: tuple[str, ...], a: float, b: float,
             side_a: str = "both", side_b: str = "both") -> str | None:
    """What differs between times a and b beyond tolerance, worst first; None if nothing.

    Velocities are central differences (or one-sided 'forward' / 'backward' at a seam,
    where the footage ends); all times are sampled in one call."""
    def around(t: float, side: str) -> tuple[float, float]:
        return (t - (H if side in ("both", "backward") else 0.0),
                t + (H if side in ("both", "forward") else 0.0))
    t = np.clip(np.array([a, b, *around(a, side_a), *around(b, side_b)]),
                track.times[0], track.times[-1])
    q = _pose(track, t)
    angle = quat.angle_between(q[0], q[1])
    j = int(np.argmax(angle))
    if angle[j] > POSE_ANGLE:
        return (f"the pose differs: joint '{names[j]}' by {math.degrees(angle[j]):.1f} deg "
                f"(tolerance {math.degrees(POSE_ANGLE):.1f} deg)")
    root = sampling.sample_translations(track.times, track.translations, t[:2])
    shift = float(np.linalg.norm(root[1] - root[0]))
    if shift > SHIFT:
        return f"the root moves by {shift * 100:.1f} cm (tolerance {SHIFT * 100:.0f} cm)"
    steps = np.maximum(t[[3, 5]] - t[[2, 4]], 1e-12)[:, None, None]
    v = quat.log_map(quat.multiply(quat.inverse(q[[2, 4]]), q[[3, 5]])) / steps
    va, vb = v[0], v[1]
    dv = np.linalg.norm(va - vb, axis=-1)
    j = int(np.argmax(dv))
    if dv[j] > SPEED:
        return (f"the angular velocity differs: joint '{names[j]}' by {dv[j]:.2f} rad/s "
                f"({np.linalg.norm(va[j]):.2f} vs {np.linalg.norm(vb[j]):.2f} rad/s; "
                f"tolerance {SPEED:g} rad/s)")
    return None


def check_hold_still(lib: LoadedLibrary, sink: Sink) -> None:
    """LP030: a hold phase starts and ends in the same pose and velocity."""
    if lib.skeleton is None:
        return
    names = lib.skeleton.names
    for motion in lib.decl.motions:
        holds = [m for m, p in enumerate(motion.phases) if p.hold]
        for sample, track, _ in lib.samples(motion):
            if not holds or track is None or \
                    not _valid_boundaries(track, sample.boundaries, len(motion.phases)):
                continue
            for m in holds:
                s, e = sample.boundaries[m], sample.boundaries[m + 1]
                problem = _compare(track, names, s, e)
                if problem:
                    sink.error(codes.HOLD_NOT_STILL,
                               f"motion '{motion.name}', sample '{sample.name}': hold "
                               f"phase '{motion.phases[m].name}' ({s:g} .. {e:g} s) cannot be "
                               f"skipped C1-safely: {problem}", sample.span,
                               hint="make the footage still over the hold (same pose at both "
                               "ends, at rest or moving alike), or remove hold=\"true\"")


def check_joint_sets(lib: LoadedLibrary, sink: Sink) -> None:
    """LP032: every sample of a motion animates the same joints."""
    for motion in lib.decl.motions:
        first = None
        for sample, _, footage in lib.samples(motion):
            if footage is None:
                continue
            if first is None:
                first = (sample, footage.animated)
                continue
            extra = sorted(footage.animated - first[1])
            missing = sorted(first[1] - footage.animated)
            if extra or missing:
                parts = []
                if extra:
                    parts.append(f"animates {', '.join(extra[:6])}{' ...' * (len(extra) > 6)}")
                if missing:
                    parts.append(f"does not animate {', '.join(missing[:6])}"
                                 f"{' ...' * (len(missing) > 6)}")
                sink.error(codes.JOINT_SETS_DIFFER,
                           f"motion '{motion.name}', sample '{sample.name}' "
                           f"{' and '.join(parts)}, unlike sample '{first[0].name}' (samples "
                           "of one motion must be structurally similar)", sample.span,
                           hint="key the same joints in every sample of the motion")


def check_rest_ends(lib: LoadedLibrary, sink: Sink) -> None:
    """LP033: a gesture starts (phase 0) and ends (last phase) near the rest pose; the
    root joint is left out (a character may face and stand anywhere)."""
    skeleton = lib.skeleton
    if skeleton is None:
        return
    keep = np.arange(len(skeleton.names)) != skeleton.root
    rest = skeleton.rest_rotations
    for motion in lib.decl.motions:
        if motion.kind != "gesture":
            continue
        for sample, track, _ in lib.samples(motion):
            if track is None or not _valid_boundaries(track, sample.boundaries,
                                                      len(motion.phases)):
                continue
            t = np.array([sample.boundaries[0], sample.boundaries[-1]])
            angle = np.where(keep, quat.angle_between(_pose(track, t), rest[None]), 0.0)
            for k, (end, phase) in enumerate((("starts", motion.phases[0]),
                                              ("ends", motion.phases[-1]))):
                j = int(np.argmax(angle[k]))
                if angle[k, j] > REST_ANGLE:
                    sink.warning(codes.NOT_FROM_REST,
                                 f"motion '{motion.name}', sample '{sample.name}': "
                                 f"phase '{phase.name}' {end} at {t[k]:g} s "
                                 f"{math.degrees(angle[k, j]):.1f} deg from the rest pose at "
                                 f"joint '{skeleton.names[j]}' (tolerance "
                                 f"{math.degrees(REST_ANGLE):.0f} deg)", sample.span,
                                 hint="move the boundary to where the body is at rest, or "
                                 "key the rest pose there")


def check_loop_seam(lib: LoadedLibrary, sink: Sink) -> None:
    """LP040: a looping secondary motion is C1 where its end meets its start."""
    if lib.skeleton is None:
        return
    names = lib.skeleton.names
    for motion in lib.decl.motions:
        if not motion.loop:
            continue
        for sample, track, _ in lib.samples(motion):
            if track is None or not _valid_boundaries(track, sample.boundaries,
                                                      len(motion.phases)):
                continue
            s, e = sample.boundaries[0], sample.boundaries[-1]
            problem = _compare(track, names, e, s, "backward", "forward")
            if problem:
                sink.error(codes.LOOP_SEAM,
                           f"motion '{motion.name}', sample '{sample.name}': the loop "
                           f"seam ({e:g} s back to {s:g} s) is not C1: {problem}", sample.span,
                           hint="make the last key equal the first, with the same tangent")


def check_sign_flips(lib: LoadedLibrary, sink: Sink) -> None:
    """LP050: quaternion keys of a footage that flip sign between neighbours."""
    for motion in lib.decl.motions:
        for sample, _, footage in lib.samples(motion):
            if footage is None or not footage.flips:
                continue
            joint, at = footage.flips[0]
            others = len(footage.flips) - 1
            sink.warning(codes.SIGN_FLIP, f"motion '{motion.name}', sample '{sample.name}': "
                         f"{footage.label} rotation keys of joint '{joint}' flip sign at "
                         f"{at:g} s" + (f" (and {others} more joint(s))" if others else "")
                         + "; some viewers spin the joint the long way round", sample.span,
                         hint="keep neighbouring keys in one hemisphere (negate q when "
                         "dot(q_prev, q) < 0) when exporting")
