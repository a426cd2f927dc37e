"""Every library in tests/data/libraries/ says on the offending line what lint must find
(`<!-- E: LP010 -->`); clean libraries say nothing and load."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mpmlc.diagnostics import Sink
from mpmlc.library import load_library
from mpmlc.library.lint import lint_library
from tests.library import footage_gen

DATA = Path(__file__).resolve().parents[1] / "data" / "libraries"
LIBRARIES = sorted(DATA.glob("*.xml"))
_MARK = re.compile(r"<!--\s*E:\s*(LP\d{3})\s*-->")


def expected(path: Path) -> set[tuple[str, int]]:
    found = set()
    for number, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
        found.update((code, number) for code in _MARK.findall(line))
    return found


@pytest.mark.parametrize("path", LIBRARIES, ids=[p.stem for p in LIBRARIES])
def test_lint_finds_exactly_the_marked_codes(path: Path) -> None:
    sink = Sink()
    lint_library(path, sink)
    marked = {code for code, _ in expected(path)}
    # notes (LP006, the bone map used) count where a library marks them
    got = {(d.code, d.span.line) for d in sink.diagnostics
           if d.severity.value != "note" or d.code in marked}
    assert got == expected(path), [str(d) for d in sink.diagnostics]
    assert all(d.span.file == str(path) for d in sink.diagnostics)


def test_every_lp_rule_has_a_broken_library() -> None:
    from mpmlc.diagnostics.codes import CODES

    covered = {code for path in LIBRARIES for code, _ in expected(path)}
    assert covered == {c for c in CODES if c.startswith("LP")}


@pytest.mark.parametrize("name", ["clean.xml", "clean_gltf.xml"])
def test_clean_libraries_load(name: str) -> None:
    sink = Sink()
    library = load_library(DATA / name, sink)
    assert library is not None and not sink.errors and not sink.warnings
    wave = library.motions["wave"]
    joints = len(library.skeleton.names)
    assert joints == len(footage_gen.JOINTS)
    for track in wave.tracks:
        frames = track.times.shape[0]
        assert track.rotations.shape == (frames, joints, 4)
        assert track.translations.shape == (frames, 3)
    assert wave.boundaries.shape == (len(wave.tracks), 5) and wave.phase_count == 4
    assert wave.hold.tolist() == [False, False, True, False]
    assert wave.vital.tolist() == [False, True, True, False]
    assert wave.lo.tolist() == [0.0] and wave.hi.tolist() == [1.0]
    assert wave.positions.shape == (len(wave.tracks), 1)


def test_load_refuses_a_broken_library() -> None:
    sink = Sink()
    assert load_library(DATA / "lp010_boundary_count.xml", sink) is None
    assert sink.codes() == ["LP010"]
    sink = Sink()  # warnings are lint's business, not load's
    assert load_library(DATA / "lp033_not_from_rest.xml", sink) is not None
    assert not sink.diagnostics


def test_committed_footage_is_what_the_generator_writes() -> None:
    for name, data in footage_gen.files().items():
        assert (footage_gen.FOLDER / name).read_bytes() == data, name


def test_unanimated_joints_keep_rest_and_root_translation_is_metres() -> None:
    sink = Sink()
    library = load_library(DATA / "clean_gltf.xml", sink)
    assert library is not None
    skeleton = library.skeleton
    track = library.motions["wave"].tracks[0]
    left = skeleton.index("LeftArm")
    assert abs(track.rotations[:, left] - skeleton.rest_rotations[left]).max() < 1e-12
    assert skeleton.mesh is not None and skeleton.mesh.joints.max() < len(skeleton.names)
    bvh = load_library(DATA / "clean.xml", Sink())
    assert bvh is not None
    hips = bvh.motions["wave"].tracks[0].translations
    assert abs(hips[:, 1] - 0.95).max() < 1e-9  # 95 cm, scale 0.01
    # limb lengths: the forearm reaches the hand (25 cm); the hand, a leaf, its End Site
    assert abs(bvh.skeleton.limb_lengths[bvh.skeleton.index("RightForeArm")] - 0.25) < 1e-9
    assert abs(bvh.skeleton.limb_lengths[bvh.skeleton.index("RightHand")] - 0.10) < 1e-9
