"""Lint rules on the annotation: boundaries, phases, positions, the expression space.

Tolerances (docs/library.md): boundaries may lie up to TIME_SLACK outside the footage
(hand-typed times against float32 key times); a phase is short below 1/60 s; two
positions are the same closer than SAME_POSITION in the normalised [0, 1] box; a sample
within COVER_SLACK of an adverb's min or max covers that end of its range.
"""

from __future__ import annotations

import math

import numpy as np

from mpmlc.diagnostics import Sink, codes
from mpmlc.library.types import LoadedLibrary

TIME_SLACK = 1e-3  # seconds
SHORT_PHASE = 1.0 / 60.0  # seconds: one frame at 60 fps
SAME_POSITION = 1e-6  # normalised units
HOLE_GRID = {1: 201, 2: 41, 3: 16, 4: 8}  # points per axis; above 4 adverbs: random points
HOLE_RANDOM = 4096
COVER_SLACK = 1e-4  # normalised: a sample this near an adverb's min or max covers it


def _where(motion: str, sample: str) -> str:
    return f"motion '{motion}', sample '{sample}'"


def check_boundaries(lib: LoadedLibrary, sink: Sink) -> None:
    """LP010 count, LP011 order and range, LP012 short phases."""
    for motion in lib.decl.motions:
        n = len(motion.phases)
        for sample, track, _ in lib.samples(motion):
            b = np.asarray(sample.boundaries, dtype=np.float64)
            where = _where(motion.name, sample.name)
            if b.size != n + 1:
                sink.error(codes.BOUNDARY_COUNT,
                           f"{where}: {b.size} boundaries, but the motion's {n} "
                           f"phases need {n + 1}", sample.span,
                           hint="one <Boundary> before each phase and one after the last")
            ordered = True
            for i in range(b.size):
                span = sample.boundary_spans[i] if i < len(sample.boundary_spans) \
                    else sample.span
                if not math.isfinite(b[i]):
                    sink.error(codes.BOUNDARY_ORDER,
                               f"{where}: boundary {i} is not a finite time", span)
                    ordered = False
                elif i and math.isfinite(b[i - 1]) and b[i] <= b[i - 1]:
                    sink.error(codes.BOUNDARY_ORDER,
                               f"{where}: boundary {i} ({b[i]:g} s) is not after "
                               f"boundary {i - 1} ({b[i - 1]:g} s)", span,
                               hint="boundaries must be strictly increasing")
                    ordered = False
                elif track is not None and not (track.times[0] - TIME_SLACK <= b[i]
                                                <= track.times[-1] + TIME_SLACK):
                    sink.error(codes.BOUNDARY_ORDER,
                               f"{where}: boundary {i} ({b[i]:g} s) is outside the "
                               f"footage ({track.times[0]:g} .. {track.times[-1]:g} s)", span,
                               hint="boundaries are seconds of the footage")
            if ordered and b.size == n + 1:
                lengths = np.diff(b)
                for m in np.flatnonzero(lengths < SHORT_PHASE).tolist():
                    sink.warning(codes.SHORT_PHASE,
                                 f"{where}: phase '{motion.phases[m].name}' lasts "
                                 f"{lengths[m] * 1000:.1f} ms, less than one frame at 60 fps "
                                 f"({SHORT_PHASE * 1000:.1f} ms)", sample.boundary_spans[m + 1]
                                 if m + 1 < len(sample.boundary_spans) else sample.span,
                                 hint="move the boundary, or merge the phase into a neighbour")


def check_phase_count(lib: LoadedLibrary, sink: Sink) -> None:
    """LP013: a gesture needs an entry, an essential part and an exit."""
    for motion in lib.decl.motions:
        if motion.kind == "gesture" and len(motion.phases) < 3:
            sink.error(codes.TOO_FEW_PHASES,
                       f"gesture '{motion.name}' has {len(motion.phases)} phase(s); "
                       "a gesture needs at least 3 (entry, essential part, exit)", motion.span,
                       hint="split the footage into prepare / stroke ... / return phases")


def check_positions(lib: LoadedLibrary, sink: Sink) -> None:
    """LP020: one coordinate per adverb, inside min..max."""
    for motion in lib.decl.motions:
        dims = len(motion.adverbs)
        for sample in motion.samples:
            where = _where(motion.name, sample.name)
            if len(sample.position) != dims:
                sink.error(codes.BAD_POSITION, f"{where}: position has {len(sample.position)} "
                           f"coordinate(s), the motion has {dims} adverb(s)"
                           + (f" ({', '.join(a.name for a in motion.adverbs)})" if dims else ""),
                           sample.span, hint="one number per adverb, in the adverbs' order"
                           if dims else "use position=\"\" for a motion without adverbs")
                continue
            for adverb, value in zip(motion.adverbs, sample.position):
                if not adverb.min <= value <= adverb.max:
                    sink.error(codes.BAD_POSITION, f"{where}: {adverb.name} = {value:g} is outside "
                               f"{adverb.min:g} .. {adverb.max:g}", sample.span)


def _normalised(motion) -> np.ndarray | None:  # type: ignore[no-untyped-def]
    dims = len(motion.adverbs)
    if not dims or any(len(s.position) != dims for s in motion.samples):
        return None
    lo = np.array([a.min for a in motion.adverbs])
    hi = np.array([a.max for a in motion.adverbs])
    positions = np.array([s.position for s in motion.samples], dtype=np.float64)
    if np.any(positions < lo) or np.any(positions > hi):
        return None  # LP020 says so; distances outside the box mean nothing
    result: np.ndarray | None = (positions - lo) / (hi - lo)
    return result


def check_same_positions(lib: LoadedLibrary, sink: Sink) -> None:
    """LP021: two samples of one motion at the same position."""
    for motion in lib.decl.motions:
        p = _normalised(motion)
        if p is None:
            if len(motion.adverbs) == 0 and len(motion.samples) > 1:
                first = motion.samples[0]
                for s in motion.samples[1:]:
                    sink.error(codes.SAME_POSITION,
                               f"motion '{motion.name}' has no adverbs, so samples "
                               f"'{first.name}' and '{s.name}' sit at the same (empty) "
                               "position", s.span, hint="add an adverb, or keep one sample")
            continue
        d = np.linalg.norm(p[:, None, :] - p[None, :, :], axis=-1)
        close = np.triu(d < SAME_POSITION, k=1)
        for i, j in zip(*np.nonzero(close)):
            a, b = motion.samples[int(i)], motion.samples[int(j)]
            if any(np.nonzero(close[:, int(j)])[0] < i):
                continue  # reported against an earlier twin
            sink.error(codes.SAME_POSITION,
                       f"motion '{motion.name}': samples '{a.name}' and '{b.name}' "
                       f"are at the same position ({', '.join(f'{v:g}' for v in b.position)})",
                       b.span, hint="move one of them, or drop it")


def check_expression_holes(lib: LoadedLibrary, sink: Sink) -> None:
    """LP022: the samples do not cover the adverb box. A Shepard blend cannot
    extrapolate, so every adverb's range must be spanned by the samples (one at its min
    and one at its max, COVER_SLACK normalised); and no point of the box may be farther
    from every sample than half the cell diagonal of a regular grid of K samples spanning
    the box, 0.5 sqrt(D) / (K^(1/D) - 1), in normalised units."""
    for motion in lib.decl.motions:
        p = _normalised(motion)
        if p is None or p.shape[0] < 2:
            continue  # one sample plays for every value: nothing to extrapolate
        dims, count = p.shape[1], p.shape[0]
        lo = np.array([a.min for a in motion.adverbs])
        hi = np.array([a.max for a in motion.adverbs])
        gaps = [(d, end) for d in range(dims) for end in (0.0, 1.0)
                if np.min(np.abs(p[:, d] - end)) > COVER_SLACK]
        if gaps:
            d, end = gaps[0]
            adverb = motion.adverbs[d]
            reach = (p[:, d].min() if end == 0.0 else p[:, d].max()) * (hi[d] - lo[d]) + lo[d]
            side = "min" if end == 0.0 else "max"
            sink.warning(codes.EXPRESSION_HOLE, f"motion '{motion.name}': no sample at the "
                         f"{side} of adverb "
                         f"'{adverb.name}' ({fmt_value(adverb.min if end == 0.0 else adverb.max)}"
                         f"); the samples reach {fmt_value(float(reach))}, and a blend cannot "
                         f"extrapolate: {adverb.name} beyond that pulls back toward the "
                         "other samples", motion.span,
                         hint=f"add a sample at {adverb.name}="
                         f"{fmt_value(adverb.min if end == 0.0 else adverb.max)}")
            continue
        points = _box_points(dims)
        nearest = np.sqrt(((points[:, None, :] - p[None, :, :]) ** 2).sum(-1)).min(axis=1)
        worst = int(np.argmax(nearest))
        per_axis = count ** (1.0 / dims)
        limit = 0.5 * math.sqrt(dims) / (per_axis - 1.0)
        # a regular grid spanning the box passes; 1e-4 allows for positions written with
        # six significant digits
        if nearest[worst] > limit * (1 + 1e-4):
            at = lo + points[worst] * (hi - lo)
            where = ", ".join(f"{a.name}={v:.3g}" for a, v in zip(motion.adverbs, at))
            sink.warning(codes.EXPRESSION_HOLE, f"motion '{motion.name}': expression-space hole at "
                         f"({where}): the nearest sample is {nearest[worst]:.3f} away "
                         f"(normalised), above {limit:.3f} = half the cell diagonal of a "
                         f"grid of K={count} samples spanning the box (D={dims})", motion.span,
                         hint="add a sample near that point")


def fmt_value(v: float) -> str:
    return f"{v:.6g}"


def _box_points(dims: int) -> np.ndarray:
    if dims in HOLE_GRID:
        axis = np.linspace(0.0, 1.0, HOLE_GRID[dims])
        mesh = np.meshgrid(*([axis] * dims), indexing="ij")
        return np.stack([m.ravel() for m in mesh], axis=-1)
    rng = np.random.default_rng(0)  # deterministic
    corners = ((np.arange(min(2 ** dims, 4096))[:, None] >> np.arange(dims)) & 1).astype(float)
    return np.concatenate([corners, rng.random((HOLE_RANDOM, dims))])


def check_vital_entry_exit(lib: LoadedLibrary, sink: Sink) -> None:
    """LP031: the first and last phases are entry and exit, not vital."""
    for motion in lib.decl.motions:
        last = len(motion.phases) - 1
        for i, phase in enumerate(motion.phases):
            if phase.vital and i in (0, last):
                sink.warning(codes.VITAL_ENTRY_EXIT,
                             f"motion '{motion.name}': phase '{phase.name}' is the "
                             f"{'first' if i == 0 else 'last'} phase (the "
                             f"{'entry from' if i == 0 else 'exit to'} rest) and is marked "
                             "vital; entry and exit are skipped between gestures, so the flag "
                             "has no effect", phase.span, hint="remove vital=\"true\"")
