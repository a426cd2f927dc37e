"""Timeline behaviour on documents built in Python: poses, continuity, guards, speech."""

from __future__ import annotations

import itertools
import json

import numpy as np
import pytest

from mpmlc.diagnostics import Sink
from mpmlc.motion import quat
from mpmlc.timeline import Timeline, build_timeline
from mpmlc.timeline.options import TimelineOptions
from mpmlc.timeline.segments import GestureSegment
from tests.timeline.docs import LIB, act, agent, document, param, task
from tests.timeline.synth import synthetic_library
from tests.timeline.test_documents import CASES, DATA, run_case

SYNTH = synthetic_library()


def build(doc, events=(), max_duration=3600.0):  # type: ignore[no-untyped-def]
    sink = Sink()
    tl = build_timeline(doc, {LIB: SYNTH}, TimelineOptions(tuple(events), max_duration,
                                                              speech_library=None), sink)
    return tl, sink


def evaluate_track(track, times):  # type: ignore[no-untyped-def]
    """What the baker does: each time in the segment with start <= t < end (last: <= end)."""
    starts = np.array([s.start for s in track.segments])
    idx = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(starts) - 1)
    rot = np.empty((times.shape[0], 3, 4))
    root = np.empty((times.shape[0], 3))
    for i in np.unique(idx):
        m = idx == i
        rot[m], root[m] = track.segments[int(i)].evaluate(times[m])
    return rot, root


def busy_timeline() -> Timeline:
    timeline, _sink = run_case(DATA / "interrupt.mpml", (("user_waves", 0.8),))
    assert timeline is not None
    return timeline


def test_segments_are_contiguous_and_cover_the_timeline() -> None:
    for path in CASES:
        spec = json.loads(path.with_suffix(".json").read_text())
        tl, _ = run_case(path, tuple((n, float(t)) for n, t in spec.get("events", [])))
        assert tl is not None
        for track in tl.tracks:
            segs = track.segments
            assert segs[0].start == 0.0 and segs[-1].end == tl.duration
            for a, b in itertools.pairwise(segs):
                assert a.end == b.start and b.end > b.start


def test_same_input_same_timeline_to_the_bit() -> None:
    runs = []
    for _ in range(2):
        tl = busy_timeline()
        times = np.linspace(0.0, tl.duration, 301)
        poses = [evaluate_track(t, times) for t in tl.tracks]
        runs.append((json.dumps(tl.trace_json()),
                     b"".join(r.tobytes() + p.tobytes() for r, p in poses)))
    assert runs[0] == runs[1]


@pytest.mark.parametrize("case, events", [
    ("sequence", ()), ("interrupt", (("user_waves", 0.8),)), ("vital", (("alarm", 0.7),)),
    ("waiting", (("knock", 0.2),)), ("ramp", ())])
def test_poses_are_unit_and_c1_at_every_junction(case: str, events) -> None:  # type: ignore[no-untyped-def]
    tl, _ = run_case(DATA / f"{case}.mpml", events)
    assert tl is not None
    track = tl.tracks[0]
    times = np.linspace(0.0, tl.duration, 2001)
    rot, _root = evaluate_track(track, times)
    assert np.allclose(np.linalg.norm(rot, axis=-1), 1.0, atol=1e-9)
    d = 2e-4
    junctions = [s.start for s in track.segments[1:]]
    # the hold skipped by the vital delay is a jump inside the gesture: check it too
    junctions += [e.time for e in tl.events
                  if e.event == "phase" and e.detail.get("phase") == "unwind"]
    assert junctions or case == "ramp"
    for t in junctions:
        left = np.array([t - 2 * d, t - d, t - 1e-9])
        right = np.array([t, t + d, t + 2 * d])
        rl, pl = evaluate_track(track, left)
        rr, pr = evaluate_track(track, right)
        assert np.max(quat.angle_between(rl[2], rr[0])) < 1e-6, t
        assert np.max(np.abs(pl[2] - pr[0])) < 1e-6
        wl = quat.log_map(quat.multiply(quat.inverse(rl[1]), rl[2])) / d
        wr = quat.log_map(quat.multiply(quat.inverse(rr[0]), rr[1])) / d
        assert np.max(np.abs(wl - wr)) < 0.05, (t, wl, wr)


def test_phase_times_agree_with_the_poses_whatever_the_fps() -> None:
    tl, _ = run_case(DATA / "ramp.mpml")
    assert tl is not None
    seg = next(s for s in tl.tracks[0].segments if isinstance(s, GestureSegment))
    for e in tl.events:
        if e.event == "phase" and e.action == "g":
            index = e.detail["index"]
            assert seg.tn(np.array([e.time]))[0] == index / 4
            if index:
                assert seg.tn(np.array([e.time - 1e-9]))[0] < index / 4
    t30 = np.arange(0, 61) / 30.0
    t60 = np.arange(0, 121) / 60.0
    r30, _ = seg.evaluate(t30)
    r60, _ = seg.evaluate(t60)
    assert r30.tobytes() == r60[::2].tobytes()


def test_ramp_changes_style_mid_gesture() -> None:
    tl, _ = run_case(DATA / "ramp.mpml")
    assert tl is not None
    seg = next(s for s in tl.tracks[0].segments if isinstance(s, GestureSegment))
    a = seg.adverb_values(np.array([0.1, 0.7, 1.5]))[:, 0]
    assert a[0] == 0.0 and 0.0 < a[1] < 1.0 and a[2] == 1.0
    w = seg.weights(np.array([0.1, 1.5]))
    assert w[0].tolist() == [1.0, 0.0] and w[1].tolist() == [0.0, 1.0]
    # slower phases at size 1: the stroke starts later than at a constant size 0 (0.4 s)
    stroke = next(e.time for e in tl.events if e.event == "phase" and e.detail["phase"] == "stroke")
    assert 0.4 < stroke < 0.8


def test_literal_wins_over_binding() -> None:
    yuki = agent("yuki", param("extraversion", 0.0, ("show_size", "size", (1.0, 0.0))))
    doc = document([yuki], [task("t", act('yuki.gesture("show_size", 0.75)'),
                                 act('yuki.setStateParameter("extraversion", 1.0)'))], ("t",))
    tl, _sink = build(doc)
    assert tl is not None
    seg = next(s for s in tl.tracks[0].segments if isinstance(s, GestureSegment))
    assert seg.adverb_values(np.array([0.0, 5.0]))[:, 0].tolist() == [0.75, 0.75]


def test_speech_stops_at_the_interruption_and_voice_is_shared() -> None:
    yuki = agent("yuki")
    doc = document([yuki], [
        task("talk", act('yuki.speak("one two three four five six")', id="s"),
             act('yuki.wait(0.1)')),
        task("urgent", act('yuki.speak("stop")', id="u"), priority=3, on=("p",))],
        ("talk",), ("p",))
    tl, _sink = build(doc, (("p", 0.5),))
    assert tl is not None
    caps = [(round(c.start, 6), round(c.end, 6), c.text) for c in tl.captions]
    # 0.4 s a word at 150 wpm: at 0.5 s word 2 is being said; the speech stops there
    # (its audio fades out, tests/speech), and "stop" takes the voice at once
    assert (0.0, 0.5, "one two") in caps
    assert (0.5, 0.9, "stop") in caps
    ends = [e for e in tl.events if e.event == "end" and e.action == "s"]
    assert len(ends) == 1 and abs(ends[0].time - 0.5) < 1e-9 and ends[0].detail["interrupted"]
    resumed = [e.time for e in tl.events if e.event == "resumed"]
    assert resumed and abs(resumed[0] - 0.9) < 1e-9


def test_bad_outside_event_is_T304() -> None:
    doc = document([agent("yuki")], [task("t", act('yuki.wait(1)'))], ("t",), ("known",))
    tl, sink = build(doc, (("unknown", 1.0),))
    assert tl is None and [d.code for d in sink.errors] == ["T304"]


def test_max_duration_is_T300() -> None:
    doc = document([agent("yuki")], [task("t", act('yuki.wait(5)'))], ("t",))
    tl, sink = build(doc, max_duration=1.0)
    assert tl is None and [d.code for d in sink.errors] == ["T300"]


def test_perception_storm_is_T301() -> None:
    doc = document([agent("yuki"), agent("ken")], [
        task("a", act('yuki.wait(0.01)'), act('yuki.signal("q")'), on=("p",)),
        task("b", act('ken.wait(0.01)'), act('ken.signal("p")'), on=("q",))],
        ("a",), ("p", "q"))
    tl, sink = build(doc)
    assert tl is None and [d.code for d in sink.errors] == ["T301"]


def test_zero_time_storm_is_T301() -> None:
    doc = document([agent("yuki")], [
        task("a", act('yuki.signal("q")'), on=("p",)),
        task("b", act('yuki.signal("p")'), on=("q",))], ("a",), ("p", "q"))
    tl, sink = build(doc)
    assert tl is None and [d.code for d in sink.errors] == ["T301"]


def test_sync_cycle_is_T302() -> None:
    doc = document([agent("yuki")], [task("t", act('yuki.wait(1)', id="a", start="b:start"),
                                           act('yuki.wait(1)', id="b"))], ("t",))
    tl, sink = build(doc)
    assert tl is None and [d.code for d in sink.errors] == ["T302"]


def test_unknown_verb_is_reported_once_by_the_front_end() -> None:
    """The front end's S211 is an error (issue 19), so the call gets no node; the timeline
    (reached only by building it directly) runs the action as nothing, without a second
    report (it was T307 as well)."""
    doc = document([agent("yuki")], [task("t", act('yuki.dance(2)'), act('yuki.wait(1)'))], ("t",))
    assert doc.tasks[0].actions[0].node is None
    tl, sink = build(doc)
    assert tl is not None and sink.diagnostics == []
    assert tl.duration == 1.0
    dance = [(e.time, e.event) for e in tl.events if e.action == "yuki.dance(2)"]
    assert dance == [(0.0, "end")]  # never started, ended at once: it takes no time


def test_request_during_transition_starts_a_new_one() -> None:
    doc = document([agent("yuki")], [task(
        "t", act('yuki.gesture("hello")', id="a"),
        act('yuki.gesture("point")', id="b", start="a:start+0.6"),
        act('yuki.gesture("shrug")', id="c", start="a:start+0.65"))], ("t",))
    tl, _ = build(doc)
    assert tl is not None
    kinds = [(s.kind, round(s.start, 6)) for s in tl.tracks[0].segments]
    assert kinds[:3] == [("gesture", 0.0), ("transition", 0.6), ("transition", 0.65)]
    rot, _ = evaluate_track(tl.tracks[0], np.linspace(0, tl.duration, 500))
    assert np.allclose(np.linalg.norm(rot, axis=-1), 1.0)


def test_equal_priority_disjoint_entities_side_by_side() -> None:
    doc = document([agent("yuki"), agent("ken")], [
        task("a", act('yuki.wait(1)')), task("b", act('ken.wait(1)'))], ("a", "b"))
    tl, _ = build(doc)
    assert tl is not None and tl.duration == 1.0
    starts = [e.time for e in tl.events if e.event == "start" and e.action is None]
    assert starts == [0.0, 0.0]


def test_aligned_gesture_entering_by_a_transition_is_realigned() -> None:
    # point's stroke aligned to 1.2 s while hello still waves: point enters by a
    # transition (longer than its raise of 0.4 s), so it is requested earlier than 0.8 s
    doc = document([agent("yuki")], [task(
        "t", act('yuki.wait(0.1)', id="w"),
        act('yuki.gesture("hello")', id="a", start="w:start"),
        act('yuki.gesture("point")', id="b", start="w:start+1.2", align="stroke"))], ("t",))
    tl, sink = build(doc)
    assert tl is not None and not sink.diagnostics, sink.diagnostics
    stroke = [e.time for e in tl.events if e.event == "phase" and e.action == "b"
              and e.detail["phase"] == "stroke"]
    assert len(stroke) == 1 and abs(stroke[0] - 1.2) < 1e-6
    begin = next(e.time for e in tl.events if e.event == "start" and e.action == "b")
    assert begin < 0.8 - 1e-3
    assert any(e.event == "transition" and e.action == "b" for e in tl.events)


def _phase_time(tl: Timeline, action: str, phase: str) -> float:
    times = [e.time for e in tl.events if e.event == "phase" and e.action == action
             and e.detail["phase"] == phase]
    assert len(times) == 1, (action, phase, times)
    return times[0]


def test_aligned_gesture_cannot_begin_inside_a_vital_phase() -> None:
    # fold_arms is vital from 0.5 s to 2.5 s (its folded hold skipped when interrupted):
    # a beat whose downstroke should land at 1.4 s must be asked for inside that run, so
    # its transition waits for the end of unwind (1.5 s) and the downstroke is late
    doc = document([agent("yuki")], [task(
        "t", act('yuki.gesture("fold_arms")', id="f"),
        act('yuki.gesture("beat")', id="b", start="f:start+1.4", align="downstroke"))], ("t",))
    tl, sink = build(doc)
    assert tl is not None
    assert [d.code for d in sink.diagnostics] == ["T303"]
    delay = next(e for e in tl.events if e.event == "vital-delay" and e.action == "f")
    assert abs(delay.detail["until"] - 1.5) < 1e-9
    transition = next(e for e in tl.events if e.event == "transition" and e.action == "b")
    assert transition.time == delay.detail["until"]
    landed = _phase_time(tl, "b", "downstroke")
    assert abs(landed - (1.5 + transition.detail["duration"])) < 1e-9
    missed = [e for e in tl.events if e.event == "align-missed" and e.action == "b"]
    assert len(missed) == 1 and abs(missed[0].detail["miss"] - (landed - 1.4)) < 1e-12
    assert missed[0].time == landed
    assert f"{landed - 1.4:.3f} s late" in sink.diagnostics[0].message


def test_aligned_gesture_never_begins_before_its_task() -> None:
    # the task starts at 2.0 s; the downstroke should land at 2.1 s but prepare takes
    # 0.5 s: the beat begins with the task and is 0.4 s late
    doc = document([agent("yuki")], [
        task("idle", act('yuki.wait(0.5)')),
        task("t", act('yuki.speak("one two")', id="s"),
             act('yuki.gesture("beat")', id="b", start="s:w1+0.1", align="downstroke"),
             on=("p",))], ("idle",), ("p",))
    tl, sink = build(doc, (("p", 2.0),))
    assert tl is not None
    # T310: the event comes at 2.0 s, after the idle task ended everything at 0.5 s
    assert [d.code for d in sink.diagnostics] == ["T310", "T303"]
    begin = next(e.time for e in tl.events if e.event == "start" and e.action == "b")
    assert begin == 2.0
    missed = next(e for e in tl.events if e.event == "align-missed")
    assert abs(missed.detail["miss"] - 0.4) < 1e-9


def test_close_aligned_beats_are_deterministic_c1_and_agree_with_the_poses() -> None:
    runs = []
    for _ in range(2):
        tl, sink = run_case(DATA / "align_beats.mpml")
        assert tl is not None and not sink.diagnostics
        times = np.linspace(0.0, tl.duration, 401)
        rot, root = evaluate_track(tl.tracks[0], times)
        runs.append((json.dumps(tl.trace_json()), rot.tobytes() + root.tobytes()))
    assert runs[0] == runs[1]
    track = tl.tracks[0]
    d = 2e-4
    for t in [s.start for s in track.segments[1:]]:
        rl, pl = evaluate_track(track, np.array([t - 2 * d, t - d, t - 1e-9]))
        rr, pr = evaluate_track(track, np.array([t, t + d, t + 2 * d]))
        assert np.max(quat.angle_between(rl[2], rr[0])) < 1e-6, t
        assert np.max(np.abs(pl[2] - pr[0])) < 1e-6
        wl = quat.log_map(quat.multiply(quat.inverse(rl[1]), rl[2])) / d
        wr = quat.log_map(quat.multiply(quat.inverse(rr[0]), rr[1])) / d
        assert np.max(np.abs(wl - wr)) < 0.05, (t, wl, wr)
    # every phase event is where the baked gesture's clock crosses that phase
    gestures = [s for s in track.segments if isinstance(s, GestureSegment)]
    checked = 0
    for e in tl.events:
        if e.event != "phase":
            continue
        seg = next(s for s in gestures if s.label == e.action and s.start <= e.time < s.end)
        n = seg.motion.phase_count
        assert seg.tn(np.array([e.time]))[0] == e.detail["index"] / n
        if e.time > seg.start:
            assert seg.tn(np.array([e.time - 1e-9]))[0] < e.detail["index"] / n
        checked += 1
    assert checked >= 6


def test_new_trace_event_fills_every_field_in_order() -> None:
    """new_trace_event skips TraceEvent's frozen __init__: it names exactly the
    dataclass's fields, and its result equals the ordinary one (and stays frozen)."""
    import dataclasses
    import inspect

    from mpmlc.timeline.types import TraceEvent, new_trace_event

    ordinary = TraceEvent(1.5, "yuki", "phase", "talk", "g1", {"phase": "stroke", "index": 2})
    names = [f.name for f in dataclasses.fields(TraceEvent)]
    assert list(inspect.signature(new_trace_event).parameters) == names
    fast = new_trace_event(*(getattr(ordinary, n) for n in names))
    assert fast == ordinary and type(fast) is TraceEvent and fast.__dict__ == ordinary.__dict__
    assert fast.to_json() == ordinary.to_json()
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.time = 2.0  # type: ignore[misc]


def test_state_snapshots_stay_as_taken_and_a_ramp_makes_a_new_one() -> None:
    """StateStore.curves() hands out one snapshot until a ramp: the snapshot taken before
    a ramp still holds the curve without it; the next one has it."""
    from mpmlc.diagnostics import Span
    from mpmlc.front.model import Entity, StateParameter
    from mpmlc.timeline.state import StateStore

    span = Span("f")
    entity = Entity("human", "yuki", span, state_parameters=(
        StateParameter("arousal", "float", 0.0, 1.0, 0.3, (), span),
        StateParameter("extraversion", "float", 0.0, 1.0, 0.5, (), span)))
    store = StateStore(entity)
    before = store.curves()
    assert store.curves() is before and list(before) == ["arousal", "extraversion"]
    store.ramp("arousal", 1.0, 0.9, 2.0)
    after = store.curves()
    assert after is not before and before["arousal"].ramps == ()
    assert after["arousal"].ramps == ((1.0, 3.0, 0.3, 0.9),)
    assert after["extraversion"] is before["extraversion"]  # unchanged curves are shared
    assert store.curves() is after


def test_bodies_of_one_library_share_their_pose_cache() -> None:
    """Entries, end poses and weights are functions of the motion and the adverb values:
    the two agents of one library share one PoseCache (what one computed, the other
    finds), and an agent's events are those it has alone."""
    from mpmlc.timeline.scheduler import Scheduler

    tasks = [task("a", act('yuki.gesture("hello")'), act('yuki.gesture("beat", 8)'))]
    doc = document([agent("yuki"), agent("ken")],
                   [*tasks, task("b", act('ken.gesture("hello")'))], ("a", "b"))
    s = Scheduler(doc, {LIB: SYNTH}, 60.0, Sink())
    assert s.bodies["yuki"].cache is s.bodies["ken"].cache
    both, _ = build(doc)
    alone, _ = build(document([agent("yuki")], tasks, ("a",)))
    assert both is not None and alone is not None
    mine = [e.to_json() for e in both.events if e.entity == "yuki"]
    assert len(mine) > 5
    assert mine == [e.to_json() for e in alone.events if e.entity == "yuki"]


def test_gesture_segments_keep_read_only_knots_of_their_own() -> None:
    """A segment keeps the clock's knot arrays without a copy: they are read-only, and a
    clock that integrates again (a ramp restyles the gesture) makes new ones."""
    from mpmlc.timeline.clock import Clock

    tl = busy_timeline()
    segments = [s for s in tl.tracks[0].segments if isinstance(s, GestureSegment)]
    assert segments
    for s in segments:
        assert not s.knot_times.flags.writeable and not s.knot_tn.flags.writeable
        with pytest.raises(ValueError):
            s.knot_tn[0] = 0.5
    clock = Clock(0.0, 3, 0.0, 0)
    kt, kv = clock.arrays()
    clock._knot(0.5, 0.2, 0)
    clock._truncate(1.0)  # what every integration begins with: the arrays are made anew
    assert clock.arrays()[0].tolist() == [0.0, 0.5]
    assert kt.tolist() == [0.0] and kv.tolist() == [0.0]


def test_track_segments_are_made_on_first_use_and_read_as_the_tuple() -> None:
    """build_timeline leaves each body's segments to be made when first asked for (a
    simulate never asks); then they read as the tuple the body makes."""
    from mpmlc.timeline.types import LazySegments

    tl = busy_timeline()
    track = tl.tracks[0]
    assert isinstance(track.segments, LazySegments)
    assert track.segments._make is not None  # nothing made yet
    made = tuple(track.segments)
    assert track.segments._make is None and len(track.segments) == len(made) > 2
    assert track.segments[0] is made[0] and track.segments[-1] is made[-1]
    assert track.segments[1:] == made[1:] and list(reversed(track.segments)) == list(made[::-1])
    assert all(a.start <= b.start for a, b in itertools.pairwise(made))  # in time order
