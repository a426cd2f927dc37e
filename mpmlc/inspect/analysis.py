"""Numbers of one footage over time: distance from rest, speed, rests, speed minima.

Poses are compared per joint by the rotation angle between two quaternions (as the lint
rules do, mpmlc/library/rules_motion.py). Over the chosen joints:

- distance(t): the largest angle of any joint from its rest rotation, degrees (the body
  is at rest when it is within REST_DEG, LP033's tolerance);
- speed(t): the mean angular speed of the joints, degrees per second, by central
  differences (one-sided at the ends).

Suggested boundaries are where the body leaves or reaches rest, where it stops and moves
again (a still stretch: a hold), and the clear minima of the speed (smoothed over
SMOOTH_S) between two faster stretches: what an animator looks for when cutting a gesture
into phases.
"""

from __future__ import annotations

import numpy as np

from mpmlc.motion import quat
from mpmlc.records import dataclass

REST_DEG = 15.0  # LP033: a pose this near rest counts as rest
SMOOTH_S = 0.1  # seconds: the speed is smoothed over this window before looking for minima
DIP = 0.5  # a minimum is kept when it is at most this fraction of the peaks on both sides
STILL_DEG_S = 5.0  # deg/s: slower than this for at least MIN_GAP_S is a still stretch (a hold)
MIN_GAP_S = 0.2  # seconds: a speed minimum this near a rest edge or a slower one is dropped


@dataclass(frozen=True)
class Suggestion:
    time: float
    frame: int
    reason: str  # "leaves rest", "reaches rest", "stops (still)", "moves again", "speed minimum"
    distance: float  # degrees
    speed: float  # degrees per second


@dataclass(frozen=True)
class Curves:
    """times (F,) s; distance (F,) deg; speed (F,) deg/s; rests: [(first, last)] frames."""

    times: np.ndarray
    distance: np.ndarray
    speed: np.ndarray
    rests: tuple[tuple[int, int], ...]
    suggestions: tuple[Suggestion, ...]


def distance_from_rest(rotations: np.ndarray, rest: np.ndarray) -> np.ndarray:
    """rotations (F, J, 4), rest (J, 4) -> the largest joint angle from rest (F,), degrees.

    >>> q = np.array([[[0.0, 0.0, 0.0, 1.0]], [[0.0, np.sin(0.25), 0.0, np.cos(0.25)]]])
    >>> np.round(distance_from_rest(q, np.array([[0.0, 0.0, 0.0, 1.0]])), 3).tolist()
    [0.0, 28.648]
    """
    if rotations.shape[1] == 0:
        return np.zeros(rotations.shape[0])
    angles: np.ndarray = np.degrees(quat.angle_between(rotations, rest[None]).max(axis=1))
    return angles


def angular_speed(times: np.ndarray, rotations: np.ndarray) -> np.ndarray:
    """The mean angular speed over the joints (F,), degrees per second.

    >>> t = np.array([0.0, 0.5, 1.0])
    >>> q = quat.exp_map(np.array([[[0.0, 0.0, 0.0]], [[0.0, 0.25, 0.0]], [[0.0, 0.5, 0.0]]]))
    >>> np.round(angular_speed(t, q), 3).tolist()  # 0.5 rad/s all along
    [28.648, 28.648, 28.648]
    """
    frames = times.shape[0]
    if frames < 2 or rotations.shape[1] == 0:
        return np.zeros(frames)
    before = np.r_[0, np.arange(frames - 1)]
    after = np.r_[np.arange(1, frames), frames - 1]
    angle = quat.angle_between(rotations[before], rotations[after])  # (F, J)
    speed: np.ndarray = np.degrees(angle.mean(axis=1) / (times[after] - times[before]))
    return speed


def _smooth(values: np.ndarray, times: np.ndarray) -> np.ndarray:
    if values.size < 3:
        return values
    step = float(np.median(np.diff(times)))
    half = max(1, round(SMOOTH_S / step / 2))
    kernel = np.ones(2 * half + 1) / (2 * half + 1)
    return np.convolve(np.pad(values, half, mode="edge"), kernel, mode="valid")


def rest_runs(distance: np.ndarray) -> tuple[tuple[int, int], ...]:
    """Runs of frames within REST_DEG of rest, as (first, last) frame pairs.

    >>> rest_runs(np.array([1.0, 2.0, 40.0, 50.0, 3.0]))
    ((0, 1), (4, 4))
    """
    return _runs(distance <= REST_DEG)


def still_runs(times: np.ndarray, speed: np.ndarray) -> tuple[tuple[int, int], ...]:
    """Runs of at least MIN_GAP_S slower than STILL_DEG_S (where a hold phase can be)."""
    return tuple((a, b) for a, b in _runs(speed < STILL_DEG_S)
                 if times[b] - times[a] >= MIN_GAP_S)


def _runs(mask: np.ndarray) -> tuple[tuple[int, int], ...]:
    still = np.r_[False, mask, False].astype(np.int8)
    edges = np.diff(still)
    starts, ends = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    return tuple(zip(starts.tolist(), ends.tolist()))


def speed_minima(times: np.ndarray, speed: np.ndarray) -> list[int]:
    """Frames of clear minima of the smoothed speed: at most DIP times the highest speed
    on each side (up to the next lower point), not at the ends."""
    s = _smooth(speed, times)
    if s.size < 3:
        return []
    inner = np.arange(1, s.size - 1)
    candidates = inner[(s[inner] <= s[inner - 1]) & (s[inner] < s[inner + 1])]
    kept = []
    for i in candidates.tolist():
        left, right = s[:i][::-1], s[i + 1:]
        # the peak on each side, up to where the curve drops below this minimum again
        lstop = np.flatnonzero(left < s[i])
        rstop = np.flatnonzero(right < s[i])
        lpeak = left[:lstop[0]].max() if lstop.size and lstop[0] > 0 else left.max()
        rpeak = right[:rstop[0]].max() if rstop.size and rstop[0] > 0 else right.max()
        if s[i] <= DIP * min(lpeak, rpeak):
            kept.append(i)
    return kept


def _thin(edges: list[Suggestion], minima: list[Suggestion]) -> list[Suggestion]:
    """Every rest edge, and the speed minima that are at least MIN_GAP_S from a rest edge
    and from a slower minimum."""
    kept: list[Suggestion] = []
    for m in sorted(minima, key=lambda s: s.speed):
        if all(abs(m.time - other.time) >= MIN_GAP_S for other in (*edges, *kept)):
            kept.append(m)
    return sorted((*edges, *kept), key=lambda s: s.time)


def analyse(times: np.ndarray, rotations: np.ndarray, rest: np.ndarray) -> Curves:
    """times (F,), rotations (F, J, 4) of the chosen joints, rest (J, 4) -> Curves."""
    distance = distance_from_rest(rotations, rest)
    speed = angular_speed(times, rotations)
    runs = rest_runs(distance)
    last = times.shape[0] - 1

    def at(frame: int, reason: str) -> Suggestion:
        return Suggestion(float(times[frame]), frame, reason, float(distance[frame]),
                          float(speed[frame]))
    def inside(i: int, spans: tuple[tuple[int, int], ...]) -> bool:
        return any(a <= i <= b for a, b in spans)
    holds = tuple((a, b) for a, b in still_runs(times, speed)
                  if not (inside(a, runs) and inside(b, runs)))
    minima = [at(i, "speed minimum") for i in speed_minima(times, speed)
              if not inside(i, runs) and not inside(i, holds)]
    edges = []
    for first, final in runs:
        if first > 0:
            edges.append(at(first, "reaches rest"))
        if final < last:
            edges.append(at(final, "leaves rest"))
    for first, final in holds:
        if first > 0 and not inside(first, runs):
            edges.append(at(first, "stops (still)"))
        if final < last and not inside(final, runs):
            edges.append(at(final, "moves again"))
    return Curves(times, distance, speed, runs, tuple(_thin(edges, minima)))
