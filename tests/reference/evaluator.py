"""A deliberately plain reference evaluator: the oracle for mpmlc.bake's fast path.

What `mpmlc.bake.evaluate.evaluate_track` computes for a timeline (motion.md sections
1-6), written again one frame, one sample and one joint at a time, with the quaternion
maths spelled out on Python floats. It reads the timeline's data (segments, their stored
normalised-time knots, transition plans, state curves, the library's footage) and calls
nothing of mpmlc.motion: an independent second implementation, slow on purpose
(tests/reference/test_oracle.py holds the fast path to it within 1e-9;
tests/bench/bench.py measures how much faster the fast path is).

Quaternions are tuples ``(x, y, z, w)``.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence
from typing import Any

import numpy as np

Quat = tuple[float, float, float, float]
Vec = tuple[float, float, float]

EXACT_DISTANCE = 1e-9
PHASE_EPS = 1e-12
RATE_GRID_HZ = 240.0
# Transitions keep the signs of their control points (each curve is a continuous path of
# 4-vectors); the plain line L(u) and footage sampling take the short way.
TRANSITION_SHORTEST = False


# -- quaternions ---------------------------------------------------------------------------

def q_mul(a: Sequence[float], b: Sequence[float]) -> Quat:
    ax, ay, az, aw = a
    bx, by, bz, bw = b
    return (aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
            aw * bw - ax * bx - ay * by - az * bz)


def q_inv(q: Sequence[float]) -> Quat:
    return (-q[0], -q[1], -q[2], q[3])


def q_dot(a: Sequence[float], b: Sequence[float]) -> float:
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]


def q_scale(q: Sequence[float], s: float) -> Quat:
    return (q[0] * s, q[1] * s, q[2] * s, q[3] * s)


def q_add(a: Sequence[float], b: Sequence[float]) -> Quat:
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3])


def q_normalize(q: Sequence[float]) -> Quat:
    norm = math.sqrt(q_dot(q, q))
    if norm <= 1e-12:
        return (0.0, 0.0, 0.0, 1.0)
    return q_scale(q, 1.0 / norm)


def slerp(a: Sequence[float], b: Sequence[float], t: float, shortest: bool = True) -> Quat:
    d = q_dot(a, b)
    if shortest and d < 0.0:
        b = q_scale(b, -1.0)
        d = -d
    if t == 0.0:
        return tuple(a)  # type: ignore[return-value]
    if t == 1.0:
        return tuple(b)  # type: ignore[return-value]
    d = min(max(d, -1.0), 1.0)
    theta = math.acos(d)
    sin_theta = math.sqrt(1.0 - d * d)
    if sin_theta < 1e-6:
        return q_normalize(q_add(q_scale(a, 1.0 - t), q_scale(b, t)))
    wa = math.sin((1.0 - t) * theta) / sin_theta
    wb = math.sin(t * theta) / sin_theta
    return q_add(q_scale(a, wa), q_scale(b, wb))


def log_map(q: Sequence[float]) -> Vec:
    if q[3] < 0.0:
        q = q_scale(q, -1.0)
    x, y, z, w = q
    s = math.sqrt(x * x + y * y + z * z)
    if s < 1e-9:
        k = 2.0 / (w if w > 1e-12 else 1.0)
    else:
        k = 2.0 * math.atan2(s, w) / s
    return (x * k, y * k, z * k)


def exp_map(v: Sequence[float]) -> Quat:
    angle = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    k = 0.5 - angle * angle / 48.0 if angle < 1e-6 else math.sin(0.5 * angle) / angle
    return (v[0] * k, v[1] * k, v[2] * k, math.cos(0.5 * angle))


def angle_between(a: Sequence[float], b: Sequence[float]) -> float:
    rel = q_mul(q_inv(a), b)
    s = math.sqrt(rel[0] ** 2 + rel[1] ** 2 + rel[2] ** 2)
    return 2.0 * math.atan2(s, abs(rel[3]))


def bezier_rotation(controls: Sequence[Sequence[float]], s: float, shortest: bool) -> Quat:
    q0, q1, q2, q3 = controls
    a, b, c = slerp(q0, q1, s, shortest), slerp(q1, q2, s, shortest), slerp(q2, q3, s, shortest)
    d, e = slerp(a, b, s, shortest), slerp(b, c, s, shortest)
    return slerp(d, e, s, shortest)


def bezier_point(controls: Sequence[Sequence[float]], s: float) -> Vec:
    if s == 0.0:
        return tuple(float(x) for x in controls[0])  # type: ignore[return-value]
    if s == 1.0:
        return tuple(float(x) for x in controls[3])  # type: ignore[return-value]
    out = []
    for c in range(3):
        p0, p1, p2, p3 = (float(controls[k][c]) for k in range(4))
        a, b, cc = p0 + s * (p1 - p0), p1 + s * (p2 - p1), p2 + s * (p3 - p2)
        d, e = a + s * (b - a), b + s * (cc - b)
        out.append(d + s * (e - d))
    return (out[0], out[1], out[2])


def clip(x: float, lo: float, hi: float) -> float:
    return min(max(x, lo), hi)


# -- footage -------------------------------------------------------------------------------

def key_position(times: Sequence[float], t: float) -> tuple[int, float]:
    """Key segment and fraction for time t (clamped to the footage)."""
    count = len(times)
    t = clip(t, times[0], times[-1])
    if count < 2:
        return 0, 0.0
    i = min(max(bisect.bisect_right(times, t) - 1, 0), count - 2)
    span = times[i + 1] - times[i]
    u = (t - times[i]) / span if span > 0.0 else 0.0
    return i, clip(u, 0.0, 1.0)


def sample_rotation(times: Sequence[float], rotations: np.ndarray, joint: int, t: float) -> Quat:
    i, u = key_position(times, t)
    if len(times) < 2:
        return tuple(float(x) for x in rotations[0, joint])  # type: ignore[return-value]
    a = [float(x) for x in rotations[i, joint]]
    b = [float(x) for x in rotations[i + 1, joint]]
    return slerp(a, b, u)


def sample_translation(times: Sequence[float], values: np.ndarray, t: float) -> Vec:
    i, u = key_position(times, t)
    if len(times) < 2:
        return (float(values[0, 0]), float(values[0, 1]), float(values[0, 2]))
    a, b = values[i], values[i + 1]
    return tuple((1.0 - u) * float(a[c]) + u * float(b[c]) for c in range(3))  # type: ignore


# -- state and adverbs ---------------------------------------------------------------------

def curve_value(curve: Any, t: float) -> float:
    value = float(curve.default)
    for t0, t1, v0, v1 in curve.ramps:  # in time order: the last ramp begun wins
        if t >= t0:
            if t1 > t0:
                u = clip((t - t0) / (t1 - t0), 0.0, 1.0)
                value = v0 + (v1 - v0) * (u * u * (3.0 - 2.0 * u))
            else:
                value = v1
    return value


def polyval(coefficients: Sequence[float], x: float) -> float:
    y = 0.0
    for c in coefficients:
        y = y * x + float(c)
    return y


def adverb_values(spec: Any, curves: Any, t: float) -> list[float]:
    out = []
    for d in range(len(spec.literal)):
        lit = float(spec.literal[d])
        out.append(float(spec.default[d]) if math.isnan(lit) else lit)
    for d, parameter, mapping in spec.bound:
        x = curve_value(curves[parameter], t)
        out[d] = clip(polyval(mapping, x), float(spec.lo[d]), float(spec.hi[d]))
    return out


# -- Shepard weights -----------------------------------------------------------------------

def shepard(positions: np.ndarray, query: Sequence[float], lo: Sequence[float],
            hi: Sequence[float]) -> list[float]:
    k = positions.shape[0]
    dim = positions.shape[1] if positions.ndim == 2 else 0
    if dim == 0 or k == 1:
        return [1.0] + [0.0] * (k - 1)

    def unit(p: Sequence[float]) -> list[float]:
        return [(float(p[c]) - float(lo[c])) / (float(hi[c]) - float(lo[c]))
                if float(hi[c]) != float(lo[c]) else 0.0 for c in range(dim)]

    q = unit(query)
    diffs = [[a - b for a, b in zip(unit(positions[i]), q)] for i in range(k)]
    dist = [math.sqrt(sum(x * x for x in diff)) for diff in diffs]
    nearest = min(range(k), key=lambda i: dist[i])
    if dist[nearest] < EXACT_DISTANCE:
        return [1.0 if i == nearest else 0.0 for i in range(k)]
    n = min(k - 1, 2 * dim + 1)
    if k <= n + 1:
        scores = [1.0 / d for d in dist]
    else:
        r = sorted(dist)[n]
        scores = []
        for d in dist:
            x = d / r
            if x <= 1.0 / 3.0:
                scores.append(1.0 / d)
            elif x <= 1.0:
                scores.append(27.0 / (4.0 * r) * (x - 1.0) ** 2)
            else:
                scores.append(0.0)
    weights = []
    for i in range(k):
        num = den = 0.0
        for j in range(k):
            if j == i:
                continue
            cos = sum(diffs[i][c] * diffs[j][c] for c in range(dim)) / (dist[i] * dist[j])
            num += scores[j] * (1.0 - cos)
            den += scores[j]
        shadow = num / den if den > 0.0 else 0.0
        weights.append(scores[i] * scores[i] * (1.0 + shadow))
    total = sum(weights)
    return [w / total for w in weights]


# -- segments ------------------------------------------------------------------------------

def knot_value(kt: Sequence[float], kv: Sequence[float], t: float) -> float:
    """Linear between knots; at a jump (two knots at one time) the value after it."""
    if len(kt) == 1 or t < kt[0]:
        return float(kv[0])
    if t >= kt[-1]:
        return float(kv[-1])
    i = bisect.bisect_right(kt, t) - 1
    span = kt[i + 1] - kt[i]
    f = (t - kt[i]) / span if span > 0.0 else 1.0
    return float(kv[i]) + clip(f, 0.0, 1.0) * (float(kv[i + 1]) - float(kv[i]))


def sample_time(tn: float, boundaries: Sequence[float]) -> float:
    """Eq. 4: a sample's own time at normalised time tn."""
    n = len(boundaries) - 1
    m = int(clip(math.floor(tn * n + PHASE_EPS), 0, n - 1))
    f = clip(tn * n - m, 0.0, 1.0)
    s, e = float(boundaries[m]), float(boundaries[m + 1])
    return s + f * (e - s)


def gesture_pose(segment: Any, t: float) -> tuple[list[Quat], Vec]:
    motion = segment.motion
    weights = shepard(np.asarray(motion.positions), adverb_values(segment.adverbs,
                      segment.curves, t), list(motion.lo), list(motion.hi))
    tn = knot_value(list(segment.knot_times), list(segment.knot_tn), t)
    used = [k for k in range(len(weights)) if weights[k] > 0.0]
    ref = max(used, key=lambda k: (weights[k], -k))  # the first of equal highest weights
    joints = motion.tracks[0].rotations.shape[1]
    local = {k: sample_time(tn, list(motion.boundaries[k])) for k in used}
    rotations = []
    for j in range(joints):
        samples = {k: sample_rotation(list(motion.tracks[k].times), motion.tracks[k].rotations,
                                      j, local[k]) for k in used}
        acc = (0.0, 0.0, 0.0, 0.0)
        for k in used:
            q = samples[k]
            sign = -1.0 if q_dot(q, samples[ref]) < 0.0 else 1.0
            acc = q_add(acc, q_scale(q, weights[k] * sign))
        rotations.append(q_normalize(acc))
    root = [0.0, 0.0, 0.0]
    for k in used:
        p = sample_translation(list(motion.tracks[k].times), motion.tracks[k].translations,
                               local[k])
        for c in range(3):
            root[c] += weights[k] * p[c]
    return rotations, (root[0], root[1], root[2])


def transition_pose(segment: Any, t: float) -> tuple[list[Quat], Vec]:
    plan = segment.plan
    u = clip(t - segment.start, 0.0, plan.duration) / plan.duration
    joints = plan.end_rotations.shape[0]
    rotations = []
    for j in range(joints):
        q_s = [float(x) for x in plan.start.rotations[j]]
        q_e = [float(x) for x in plan.end_rotations[j]]
        f0, f1 = float(plan.head_fractions[j]), float(plan.tail_fractions[j])
        line = slerp(q_s, q_e, u)
        if u < f0:
            head = [[float(x) for x in plan.head_rotations[k, j]] for k in range(4)]
            tr0 = bezier_rotation(head, clip(u / f0, 0.0, 1.0), TRANSITION_SHORTEST)
        else:
            tr0 = line
        if u > 1.0 - f1:
            tail = [[float(x) for x in plan.tail_rotations[k, j]] for k in range(4)]
            tr1 = bezier_rotation(tail, clip((u - (1.0 - f1)) / f1, 0.0, 1.0),
                                  TRANSITION_SHORTEST)
        else:
            tr1 = line
        rotations.append(slerp(tr0, tr1, u, TRANSITION_SHORTEST))
    ft = float(plan.fractions[-1])
    p_s = [float(x) for x in plan.start.translation]
    p_e = [float(x) for x in plan.end.translation]
    lin = tuple(p_s[c] + u * (p_e[c] - p_s[c]) for c in range(3))
    r0 = bezier_point(plan.head_translation, clip(u / ft, 0.0, 1.0)) if u < ft else lin
    r1 = bezier_point(plan.tail_translation, clip((u - (1.0 - ft)) / ft, 0.0, 1.0)) \
        if u > 1.0 - ft else lin
    root = tuple((1.0 - u) * r0[c] + u * r1[c] for c in range(3))
    return rotations, root  # type: ignore[return-value]


def segment_pose(segment: Any, t: float) -> tuple[list[Quat], Vec]:
    t = clip(t, segment.start, max(segment.end, segment.start))
    if segment.kind == "rest":
        rot = [tuple(float(x) for x in q) for q in segment.rotations]
        return rot, tuple(float(x) for x in segment.root)  # type: ignore[return-value]
    if segment.kind == "gesture":
        return gesture_pose(segment, t)
    return transition_pose(segment, t)


# -- secondary layers ----------------------------------------------------------------------

def _slot(track: Any, motion: Any, slot: str) -> tuple[Any, Any] | float:
    for parameter in track.entity.state_parameters:
        for binding in parameter.bindings:
            if binding.type == "secondary" and binding.motion == motion.name \
                    and binding.slot == slot:
                return parameter, binding
    adverb = motion.decl.adverb(slot)
    return max(float(adverb.default), 0.0) if adverb is not None else 1.0


def _slot_value(track: Any, bound: tuple[Any, Any], t: float) -> float:
    parameter, binding = bound
    curve = track.state.get(parameter.name)
    x = curve_value(curve, t) if curve is not None else float(parameter.default)
    return max(polyval(binding.mapping, x), 0.0)


class Layer:
    """One secondary layer, its rate integrated once on the 240 Hz grid."""

    def __init__(self, track: Any, motion: Any, duration: float, last_time: float) -> None:
        rest = track.library.skeleton.rest_rotations
        footage = motion.tracks[0]
        self.track = track
        self.times = list(footage.times)
        self.rotations = footage.rotations
        self.joints = [j for j in range(rest.shape[0])
                       if max(angle_between(rest[j], footage.rotations[f, j])
                              for f in range(footage.rotations.shape[0])) > 1e-9]
        self.rest = rest
        self.start = float(motion.boundaries[0, 0])
        self.end = float(motion.boundaries[0, -1])
        self.amplitude = _slot(track, motion, "amplitude")
        self.rate = _slot(track, motion, "rate")
        self.grid: list[float] = []
        self.integral: list[float] = []
        if not isinstance(self.rate, float):
            steps = math.ceil(max(duration, last_time) * RATE_GRID_HZ) + 1
            self.grid = [k / RATE_GRID_HZ for k in range(steps + 1)]
            rates = [_slot_value(track, self.rate, g) for g in self.grid]
            total = 0.0
            self.integral = [0.0]
            for k in range(steps):
                total += 0.5 * (rates[k + 1] + rates[k]) * (self.grid[k + 1] - self.grid[k])
                self.integral.append(total)

    @property
    def off(self) -> bool:
        return not self.joints or self.amplitude == 0.0

    def phase(self, t: float) -> float:
        if isinstance(self.rate, float):
            return self.rate * t
        g = self.grid
        if t <= g[0]:
            return self.integral[0]
        if t >= g[-1]:
            return self.integral[-1]
        i = bisect.bisect_right(g, t) - 1
        f = (t - g[i]) / (g[i + 1] - g[i])
        return self.integral[i] + f * (self.integral[i + 1] - self.integral[i])

    def apply(self, rotations: list[Quat], t: float) -> None:
        amp = self.amplitude if isinstance(self.amplitude, float) \
            else _slot_value(self.track, self.amplitude, t)
        span = self.end - self.start
        if span <= 0.0:
            local = self.start
        else:
            local = self.start + (self.start + self.phase(t) - self.start) % span
            if local >= self.end:
                local = self.start
        for j in self.joints:
            layer = sample_rotation(self.times, self.rotations, j, local)
            rest = tuple(float(x) for x in self.rest[j])
            if layer == rest or layer == tuple(-x for x in rest):
                continue
            delta = q_mul(q_inv(rest), layer)
            v = log_map(delta)
            rotations[j] = q_mul(rotations[j], exp_map((v[0] * amp, v[1] * amp, v[2] * amp)))


# -- the track -----------------------------------------------------------------------------

def evaluate_track(track: Any, times: Sequence[float], duration: float,
                   secondary: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Rotations (Q, J, 4) and root translation (Q, 3) at sorted `times`, frame by frame."""
    segments = sorted(track.segments, key=lambda s: (s.start, s.end))
    later_starts = [s.start for s in segments[1:]]
    skeleton = track.library.skeleton
    layers = []
    if secondary:
        motions = track.library.motions
        for name in sorted(motions):
            motion = motions[name]
            if motion.decl.kind == "secondary" and motion.tracks:
                layer = Layer(track, motion, duration, max(times, default=0.0))
                if not layer.off:
                    layers.append(layer)
    out_rot, out_root = [], []
    previous: list[Quat] | None = None
    for t in times:
        if segments:
            segment = segments[bisect.bisect_right(later_starts, t)]
            rotations, root = segment_pose(segment, t)
        else:
            rotations = [tuple(float(x) for x in q) for q in skeleton.rest_rotations]
            root = tuple(float(x) for x in skeleton.rest_translations[skeleton.root])
        rotations = list(rotations)
        for layer in layers:
            layer.apply(rotations, t)
        rotations = [q_normalize(q) for q in rotations]
        if previous is not None:  # sign-continuous frame to frame
            rotations = [q_scale(q, -1.0) if q_dot(q, p) < 0.0 else q
                         for q, p in zip(rotations, previous)]
        previous = rotations
        out_rot.append(rotations)
        out_root.append(root)
    return np.array(out_rot, dtype=np.float64), np.array(out_root, dtype=np.float64)
