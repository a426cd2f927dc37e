"""Evaluation at the frame times: segments, secondary layers, sign continuity."""

from __future__ import annotations

import bake_synthetic as S
import numpy as np
import pytest

from mpmlc.bake.evaluate import evaluate_primary, evaluate_timeline, evaluate_track, frame_times
from mpmlc.bake.layers import layer_phase, secondary_motions, slot_values
from mpmlc.diagnostics import Span
from mpmlc.front.model import Binding
from mpmlc.motion import quat


def test_frame_times_cover_the_presentation_and_its_exact_end() -> None:
    t = frame_times(1.01, 30.0)
    assert t[0] == 0.0 and t[-1] == 1.01
    assert np.all(np.diff(t) > 0)
    assert np.allclose(t[:-1], np.arange(31) / 30.0)
    # an end that falls (almost) on the grid does not make two keys a hair apart
    t = frame_times(1.0 + 1e-7, 30.0)
    assert t.size == 31 and t[-1] == 1.0 + 1e-7
    assert frame_times(2.0, 10.0).size == 21


def test_each_segment_is_evaluated_once_over_its_frames() -> None:
    calls: list[np.ndarray] = []
    tl = S.timeline(3.0)
    track = tl.tracks[0]

    class Spy:
        def __init__(self, seg):  # type: ignore[no-untyped-def]
            self.seg, self.start, self.end, self.kind = seg, seg.start, seg.end, seg.kind

        def evaluate(self, times):  # type: ignore[no-untyped-def]
            calls.append(times)
            return self.seg.evaluate(times)

    spied = type(track)(track.entity, track.library, tuple(Spy(s) for s in track.segments),
                        track.state)
    times = frame_times(3.0, 30.0)
    rot, root = evaluate_primary(spied, times)
    assert len(calls) == 3
    assert sum(c.size for c in calls) == times.size
    assert calls[1][0] == pytest.approx(1.0) and calls[2][-1] == 3.0
    assert rot.shape == (times.size, 6, 4) and root.shape == (times.size, 3)


def test_rotations_are_unit_and_sign_continuous() -> None:
    tl = S.timeline(3.0)
    times = frame_times(3.0, 30.0)
    # a segment that hands back the other sign on every other frame
    track = tl.tracks[0]
    rot, _ = evaluate_track(track, times, 3.0)
    flipped_track = type(track)(track.entity, track.library,
                                tuple(_Flipper(s) for s in track.segments), track.state)
    rot_f, _ = evaluate_track(flipped_track, times, 3.0)
    assert np.allclose(np.linalg.norm(rot_f, axis=-1), 1.0)
    assert np.all(np.sum(rot_f[1:] * rot_f[:-1], axis=-1) > 0)
    assert np.allclose(quat.angle_between(rot, rot_f), 0.0, atol=1e-7)


class _Flipper:
    def __init__(self, seg):  # type: ignore[no-untyped-def]
        self.seg, self.start, self.end, self.kind = seg, seg.start, seg.end, seg.kind

    def evaluate(self, times):  # type: ignore[no-untyped-def]
        rot, root = self.seg.evaluate(times)
        sign = np.where(np.arange(times.size) % 2 == 0, 1.0, -1.0)
        return rot * sign[:, None, None], root


def test_secondary_layer_breathes_on_the_chest_only_and_can_be_switched_off() -> None:
    tl = S.timeline(3.0)
    times = frame_times(3.0, 30.0)
    with_layer, _ = evaluate_track(tl.tracks[0], times, 3.0, secondary=True)
    without, _ = evaluate_track(tl.tracks[0], times, 3.0, secondary=False)
    diff = quat.angle_between(with_layer, without)  # (F, J)
    assert diff[:, 2].max() > 0.04  # chest: 0.05 rad breathing
    assert np.allclose(np.delete(diff, 2, axis=1), 0.0, atol=1e-12)
    # the layer loops: same delta one period (2 s) apart
    assert diff[0, 2] == pytest.approx(diff[60, 2], abs=1e-9)


def _binding(slot: str, mapping: tuple[float, ...]) -> Binding:
    return Binding("secondary", "breathe", slot, mapping, Span("t"))


def test_amplitude_and_rate_slots_follow_state_parameters() -> None:
    ramp = ((1.0, 2.0, 0.5, 1.0),)
    tl = S.timeline(3.0, bindings=(_binding("amplitude", (2.0, 0.0)),), ramps=ramp)
    track = tl.tracks[0]
    motion = secondary_motions(track)[0]
    amp = slot_values(track, motion, "amplitude", np.array([0.0, 1.5, 3.0]))
    assert np.allclose(amp, [1.0, 1.5, 2.0])
    # unbound rate is the default 1: the phase is the time
    assert np.allclose(layer_phase(track, motion, np.array([0.0, 2.5]), 3.0), [0.0, 2.5])
    tl = S.timeline(3.0, bindings=(_binding("rate", (2.0, 0.0)),), ramps=ramp)
    track = tl.tracks[0]
    phase = layer_phase(track, motion, np.array([0.5, 1.0, 3.0]), 3.0)
    # rate 1 until 1 s, smoothstep to 2 by 2 s (mean 1.5), then 2
    assert np.allclose(phase, [0.5, 1.0, 1.0 + 1.5 + 2.0], atol=1e-6)
    # phase never jumps: monotone and continuous
    fine = np.linspace(0, 3, 3001)
    p = layer_phase(track, motion, fine, 3.0)
    assert np.all(np.diff(p) > 0) and np.max(np.diff(p)) < 2.1e-3


def test_amplitude_zero_removes_the_layer() -> None:
    tl = S.timeline(3.0, bindings=(_binding("amplitude", (0.0,)),))
    times = frame_times(3.0, 30.0)
    a, _ = evaluate_track(tl.tracks[0], times, 3.0, True)
    b, _ = evaluate_track(tl.tracks[0], times, 3.0, False)
    assert np.allclose(quat.angle_between(a, b), 0.0, atol=1e-12)


def test_evaluation_depends_on_times_only_not_on_fps() -> None:
    tl = S.timeline(3.0, bindings=(_binding("rate", (1.0, 0.5)),), ramps=((0.5, 2.5, 0.0, 1.0),))
    coarse = evaluate_timeline(tl, 10.0)[0]
    fine = evaluate_timeline(tl, 60.0)[0]
    assert np.allclose(quat.angle_between(coarse.rotations, fine.rotations[::6]), 0.0,
                       atol=1e-9)
    assert np.allclose(coarse.root_translation, fine.root_translation[::6])
