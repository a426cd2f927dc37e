"""Motion that looks human (issue 15), read back from baked GLBs at 120 fps.

Every bundled gesture (each adverb sample's corners, each played from rest and back, so
its entry and exit are seen), the same gestures back to back (joined by transitions,
most of them into or out of the shrug's twist), the idle, and every sample presentation
are baked once per module through the CLI; `quality_readback` reads the files with its
own forward kinematics, not with mpmlc's evaluator:

- the forearm's peak angular speed (its local rotation, twist included), the rate of its
  twist about its own axis (pronation, whichever joint carries it), and the hand's peak
  angular speed in the world, all at most 15 rad/s (a clean human forearm in the Greta
  and CMU capture peaks near 14);
- forearm twist from rest at most 95 degrees (supination stops near 90);
- the forearm at most 5 degrees out of the elbow's hinge plane, in transitions too;
- no vertex of a hand (palm or finger) inside the mesh of another body part;
- the head's peak angular speed (world) in each gesture at least 0.4 rad/s;
- the two hands' idle motions differ (not mirror images);
- show_size: the hands' separation at the hold grows with size at 11 sizes in [0, 1];
- the other adverbs, at 11 values each, for the quantity docs/library.md says they name:
  hello's energy the wave's sideways hand travel, beat's volume the downstroke's depth,
  beat's tempo the speed (its essential part gets shorter); these from a library without
  the idle layers, whose sway moves the hands by millimetres unrelated to the adverb.

MPMLC_QUALITY_GIRL=<folder> checks another girl (library, footage and model), e.g. an
old commit's, to see these checks fail on the defects the issue reports.
"""

from __future__ import annotations

import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest
from click.testing import CliRunner
from quality_readback import Bake, Body, matrices, speed

from mpmlc.cli import main
from mpmlc.paths import bundled_resources

ROOT = Path(__file__).resolve().parents[2]
FPS = 120.0
LIMIT = 15.0  # rad/s
SIZES = [round(0.1 * k, 1) for k in range(11)]
GESTURES = ['hello", energy=0', 'hello", energy=1', 'beat", volume=0, tempo=0',
            'beat", volume=10, tempo=1', 'beat", volume=0, tempo=1',
            'beat", volume=10, tempo=0', 'point"', 'fold_arms"', 'shrug"',
            *(f'show_size", size={s}' for s in SIZES)]
# back to back: every gesture into and out of the shrug (its twist blends with theirs)
SEQUENCE = ['hello", energy=1', 'shrug"', 'beat", volume=10, tempo=1', 'shrug"', 'point"',
            'shrug"', 'fold_arms"', 'shrug"', 'show_size", size=1', 'shrug"', 'hello", energy=0']
SAMPLES = ("dialogue", "fold_arms", "interruption", "minimal_published", "showroom",
           "word_beats")
EVENTS = {"interruption": ("--event", "user_waves@6.5")}


def _girl() -> Path:
    return Path(os.environ.get("MPMLC_QUALITY_GIRL", bundled_resources() / "girl"))


def _document(actions: list[str]) -> str:
    body = "\n".join(f"      <Action>{a}</Action>" for a in actions)
    return ('<?xml version="1.0" encoding="UTF-8"?>\n<MPML3D version="1.0">\n'
            '  <Head><Scene name="q"><Entity type="human" name="yuki" resourcePath="girl"/>'
            '</Scene></Head>\n  <Body startImmediately="t">\n    <Task name="t" priority="0">\n'
            f"{body}\n    </Task>\n  </Body>\n</MPML3D>\n")


def _bake(folder: Path, name: str, source: Path, extra: tuple[str, ...] = ()) -> Bake:
    out, trace = folder / f"{name}.glb", folder / f"{name}.json"
    result = CliRunner().invoke(main, ["bake", str(source), "-o", str(out), "--fps", str(FPS),
                                       "--trace", str(trace), "-q", *extra])
    assert result.exit_code == 0, result.output
    return Bake(out, trace, FPS)


@pytest.fixture(scope="module")
def bakes(tmp_path_factory: pytest.TempPathFactory) -> dict[str, Bake]:
    tmp = tmp_path_factory.mktemp("quality")
    # resourcePath="girl" finds the document's folder first: the girl under test
    shutil.copytree(_girl(), tmp / "girl")
    docs = {
        # from rest and back: the return phases are at most 1.02 s
        "gestures": [a for g in GESTURES for a in (f'yuki.gesture("{g})', "yuki.wait(1.1)")],
        "sequence": [f'yuki.gesture("{g})' for g in SEQUENCE],
        "idle": ["yuki.wait(9)"],
    }
    for name, actions in docs.items():
        (tmp / f"{name}.mpml").write_text(_document(actions), encoding="utf-8")
    for sample in SAMPLES:
        shutil.copy(ROOT / "samples" / "presentations" / f"{sample}.mpml", tmp)
    return {name: _bake(tmp, name, tmp / f"{name}.mpml", EVENTS.get(name, ()))
            for name in (*docs, *SAMPLES)}


def test_every_sample_presentation_is_checked(bakes: dict[str, Bake]) -> None:
    # every sample the girl performs (rigged_figure.mpml is another character, with
    # other joints: issue 12's retargeting)
    presentations = {p.stem for p in (ROOT / "samples" / "presentations").glob("*.mpml")
                     if 'resourcePath="girl"' in p.read_text(encoding="utf-8")}
    assert len(presentations) >= 6 and presentations <= set(bakes), \
        sorted(presentations - set(bakes))


def test_forearm_and_hand_peak_speed(bakes: dict[str, Bake]) -> None:
    worst = {}
    for name, b in bakes.items():
        for side in ("left", "right"):
            lower, hand = b.j(f"{side}LowerArm"), b.j(f"{side}Hand")
            twist = np.abs(np.diff(b.forearm_twist(side))) * FPS
            worst[(name, side, "forearm")] = speed(matrices(b.local[:, lower]), FPS).max()
            worst[(name, side, "forearm twist")] = twist.max()
            worst[(name, side, "hand (world)")] = speed(b.world_r[:, hand], FPS).max()
    over = {k: round(float(v), 1) for k, v in worst.items() if v > LIMIT}
    assert not over, over


def test_forearm_twist_stays_in_the_human_range(bakes: dict[str, Bake]) -> None:
    over = {}
    for name, b in bakes.items():
        for side in ("left", "right"):
            twist = np.degrees(np.abs(b.forearm_twist(side))).max()
            if twist > 95.0:
                over[(name, side)] = round(float(twist), 1)
    assert not over, over


def test_elbows_stay_in_their_hinge_plane(bakes: dict[str, Bake]) -> None:
    over = {}
    for name, b in bakes.items():
        for side in ("left", "right"):
            off = b.hinge_offset(side).max()
            if off > 5.0:
                over[(name, side)] = round(float(off), 1)
    assert not over, over


def test_head_moves_in_every_gesture(bakes: dict[str, Bake]) -> None:
    b = bakes["gestures"]
    head = np.append(speed(b.world_r[:, b.j("head")], FPS), 0.0)
    still = {}
    for g in GESTURES:
        peak = head[b.window(f'yuki.gesture("{g})')].max()
        if peak < 0.4:
            still[g] = round(float(peak), 2)
    assert not still, still


def test_the_idle_hands_move_differently(bakes: dict[str, Bake]) -> None:
    b = bakes["idle"]
    left = b.world_p[:, b.j("leftHand")] - b.world_p[0, b.j("leftHand")]
    right = b.world_p[:, b.j("rightHand")] - b.world_p[0, b.j("rightHand")]
    mirrored = right * np.array([-1.0, 1.0, 1.0])  # the girl's left hand is on +X
    rms = np.sqrt(np.mean(left ** 2))
    assert rms > 1e-3  # the idle hands move (mm)
    assert np.sqrt(np.mean((left - mirrored) ** 2)) > 0.3 * rms


def test_show_size_separation_grows_with_size(bakes: dict[str, Bake]) -> None:
    b = bakes["gestures"]
    seps = []
    for s in SIZES:
        action = f'yuki.gesture("show_size", size={s})'
        hold = [e["time"] for e in b.events if e.get("action") == action
                and e.get("event") == "phase" and e.get("phase") == "hold"]
        frame = int(np.argmin(np.abs(b.times - (hold[0] + 0.1))))
        seps.append(float(np.linalg.norm(b.world_p[frame, b.j("leftHand")]
                                         - b.world_p[frame, b.j("rightHand")])))
    assert np.all(np.diff(seps) > 0.0), np.round(seps, 3).tolist()


def test_no_hand_vertex_inside_another_body_part(bakes: dict[str, Bake]) -> None:
    body = Body(_girl() / "girl.glb")
    hits = {}
    for name, b in bakes.items():
        for side in ("left", "right"):
            for part, joint, time in body.hand_inside(b, side):
                hits.setdefault((name, part, joint), []).append(time)
    summary = {k: (len(t), round(min(t), 3)) for k, t in hits.items()}  # frames, first
    assert not summary, summary


@pytest.fixture(scope="module")
def adverbs(tmp_path_factory: pytest.TempPathFactory) -> Bake:
    tmp = tmp_path_factory.mktemp("adverbs")
    shutil.copytree(_girl(), tmp / "girl")
    library = tmp / "girl" / "library.xml"
    library.write_text(re.sub(r'  <Motion name="[^"]+" kind="secondary".*?</Motion>\n', "",
                              library.read_text(encoding="utf-8"), flags=re.DOTALL),
                       encoding="utf-8")
    actions = [a for call in _ADVERB_CALLS for a in (f"yuki.{call}", "yuki.wait(1.1)")]
    (tmp / "adverbs.mpml").write_text(_document(actions), encoding="utf-8")
    return _bake(tmp, "adverbs", tmp / "adverbs.mpml")


_ADVERB_CALLS = ([f'gesture("hello", energy={x})' for x in SIZES]
                 + [f'gesture("beat", volume={10 * x:g}, tempo=0.5)' for x in SIZES]
                 + [f'gesture("beat", volume=5, tempo={x})' for x in SIZES])


def _phases(b: Bake, call: str) -> dict[str, float]:
    return {e["phase"]: e["time"] for e in b.events
            if e.get("action") == f"yuki.{call}" and e.get("event") == "phase"}


def test_every_adverb_grows_what_it_names(adverbs: Bake) -> None:
    b = adverbs
    hand = b.j("rightHand")
    travel, depth, essential = [], [], []
    for x in SIZES:
        ph = _phases(b, f'gesture("hello", energy={x})')
        wave = (b.times >= ph["wave"]) & (b.times < ph["lower"])
        travel.append(float(np.ptp(b.world_p[wave, hand, 0])))
        ph = _phases(b, f'gesture("beat", volume={10 * x:g}, tempo=0.5)')
        down = (b.times >= ph["downstroke"]) & (b.times < ph["rebound"])
        depth.append(float(np.ptp(b.world_p[down, hand, 1])))
        ph = _phases(b, f'gesture("beat", volume=5, tempo={x})')
        essential.append(ph["return"] - ph["downstroke"])
    assert np.all(np.diff(travel) > 0.0), np.round(travel, 3).tolist()
    assert np.all(np.diff(depth) > 0.0), np.round(depth, 3).tolist()
    assert np.all(np.diff(essential) < 0.0), np.round(essential, 3).tolist()
