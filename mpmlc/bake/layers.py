"""Secondary motion: the library's looping layers added on top of the primary motion
(motion.md section 5).

Every motion of the entity's library with ``kind="secondary"`` is a layer. It plays its
first sample's footage between that sample's first and last phase boundary, looping, and
is applied as a delta from the skeleton's rest: ``q = q_primary * (q_rest^-1 q_layer)``
(`mpmlc.motion.secondary.apply_layer`). Layers change rotations only.

Two slots of a layer can be bound to state parameters with
``<BindParameter type="secondary" name="LAYER" slot="SLOT" mapping="..."/>``:

- ``amplitude``: scales the layer's delta (0 switches it off, 1 is the footage as
  recorded, 2 doubles its angles). Default: the layer's ``amplitude`` adverb default
  when it declares one, else 1.
- ``rate``: playback speed (1 is the footage's own speed, 2 breathes twice as fast).
  Default: the ``rate`` adverb default when declared, else 1. The loop's phase is the
  integral of the rate over time, so a changing rate never makes the layer jump.

Both are clamped to ``>= 0``. Bindings to other slots are ignored by bake.
"""

from __future__ import annotations

import numpy as np

from mpmlc.library.types import MotionData
from mpmlc.motion import quat
from mpmlc.motion.blend import runs_of
from mpmlc.motion.sampling import sample_rotations
from mpmlc.timeline.state import mapped
from mpmlc.timeline.types import EntityTrack

# The rate is integrated on this fixed grid (Hz), so the phase of a layer at a time never
# depends on the frame rate the user asked for.
_RATE_GRID_HZ = 240.0
MAX_RATE = 1e6  # a bound layer's rate: its footage played a million times too fast at most
_BLOCK_QUATERNIONS = 16384  # a layer is applied to this many (frame, joint) pairs at a time


def secondary_motions(track: EntityTrack) -> list[MotionData]:
    """The library's secondary motions, in name order (deterministic output)."""
    motions = track.library.motions
    return [motions[name] for name in sorted(motions)
            if motions[name].decl.kind == "secondary" and motions[name].tracks]


def slot_values(track: EntityTrack, motion: MotionData, slot: str,
                times: np.ndarray) -> np.ndarray | float:
    """The value of a layer slot at ``times (Q,)``: an array when bound, else a float."""
    for parameter in track.entity.state_parameters:
        for binding in parameter.bindings:
            if binding.type == "secondary" and binding.motion == motion.name \
                    and binding.slot == slot:
                curve = track.state.get(parameter.name)
                x = curve.values(times) if curve is not None \
                    else np.full(times.shape, parameter.default)
                return mapped(binding.mapping, x, 0.0, MAX_RATE)
    adverb = motion.decl.adverb(slot)
    return max(float(adverb.default), 0.0) if adverb is not None else 1.0


def layer_phase(track: EntityTrack, motion: MotionData, times: np.ndarray,
                duration: float) -> np.ndarray:
    """Seconds of footage played by ``times (Q,)``: the integral of the rate from 0.

    >>> from types import SimpleNamespace as N
    >>> m = N(name="breathe", decl=N(adverb=lambda s: None))
    >>> t = N(entity=N(state_parameters=()), state={})
    >>> layer_phase(t, m, np.array([0.0, 1.5]), 2.0).tolist()
    [0.0, 1.5]
    """
    rate = slot_values(track, motion, "rate", times)
    if not isinstance(rate, np.ndarray):
        return rate * times
    steps = int(np.ceil(max(duration, float(times.max(initial=0.0))) * _RATE_GRID_HZ)) + 1
    grid = np.linspace(0.0, steps / _RATE_GRID_HZ, steps + 1)
    r = np.asarray(slot_values(track, motion, "rate", grid), dtype=np.float64)
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (r[1:] + r[:-1]) * np.diff(grid))])
    result: np.ndarray = np.interp(times, grid, integral)
    return result


def _active_joints(motion: MotionData, rest: np.ndarray) -> np.ndarray:
    """Joints whose layer footage leaves the rest rotation somewhere: (A,) indices."""
    rotations = motion.tracks[0].rotations
    angle = quat.angle_between(rest[None], rotations)
    return np.flatnonzero(np.max(angle, axis=0) > 1e-9)


def apply_secondary_layers(track: EntityTrack, times: np.ndarray, rotations: np.ndarray,
                           duration: float, in_place: bool = False) -> np.ndarray:
    """``rotations (Q, J, 4)`` with every secondary layer of the library added.

    ``in_place``: the caller gives ``rotations`` up, and it is written into instead of a
    copy (a long bake's is tens of MB)."""
    from mpmlc.motion.secondary import apply_layer, loop_times

    skeleton = track.library.skeleton
    rest = skeleton.rest_rotations
    out = rotations
    for motion in secondary_motions(track):
        joints = _active_joints(motion, rest)
        if joints.size == 0:
            continue
        amplitude = slot_values(track, motion, "amplitude", times)
        if not isinstance(amplitude, np.ndarray) and amplitude == 0.0:
            continue
        footage = motion.tracks[0]
        start = float(motion.boundaries[0, 0])
        end = float(motion.boundaries[0, -1])
        local = loop_times(start + layer_phase(track, motion, times, duration), start, end)
        amp = np.broadcast_to(np.asarray(amplitude, dtype=np.float64), times.shape)
        out = out.copy() if out is rotations and not in_place else out
        keys, still = footage.rotations[:, joints], rest[joints]
        # in blocks of frames that stay in the cache (every step is per frame and joint,
        # so the bits are those of one call over all frames)
        step = max(1, _BLOCK_QUATERNIONS // joints.size)
        active = np.zeros(rest.shape[0], dtype=bool)
        active[joints] = True
        runs = list(zip(*runs_of(active)))  # joints are read by np.take, written run by run
        for a in range(0, times.shape[0], step):
            rows = slice(a, a + step)
            layer = sample_rotations(footage.times, keys, local[rows])
            layered = apply_layer(np.take(out[rows], joints, axis=1), layer, still, amp[rows])
            for (first, stop), c in runs:
                out[rows, first:stop] = layered[:, c:c + stop - first]
    return out
