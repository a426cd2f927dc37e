"""Broken and hostile footage: a clear diagnostic each, never a traceback (issue 8)."""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np
import pytest

from mpmlc.diagnostics import Sink, Span
from mpmlc.library.bvh import read_bvh
from mpmlc.library.gltf_footage import gltf_footage, open_gltf
from tests.library import footage_gen

SPAN = Span("lib.xml", 7)


def glb_parts(data: bytes) -> tuple[dict, bytes]:
    json_len = struct.unpack_from("<I", data, 12)[0]
    doc = json.loads(data[20:20 + json_len])
    bin_len = struct.unpack_from("<I", data, 20 + json_len)[0]
    return doc, data[28 + json_len:28 + json_len + bin_len]


def build(doc: dict, binary: bytes) -> bytes:
    text = json.dumps(doc).encode()
    text += b" " * (-len(text) % 4)
    body = struct.pack("<II", len(text), 0x4E4F534A) + text + \
        struct.pack("<II", len(binary), 0x004E4942) + binary
    return struct.pack("<4sII", b"glTF", 2, 12 + len(body)) + body


def footage_of(tmp_path: Path, data: bytes, name: str = "f.glb") -> tuple[list[str], Sink]:
    path = tmp_path / name
    path.write_bytes(data)
    sink = Sink()
    gf = open_gltf(path, sink, SPAN)
    if gf is not None:
        gltf_footage(gf, None, sink, SPAN)
    assert all(d.span == SPAN for d in sink.diagnostics)
    return sink.codes(), sink


WAVE = footage_gen.glb_bytes(footage_gen.wave(1.0), 2.0, skin=False)


def test_good_glb_reads(tmp_path: Path) -> None:
    assert footage_of(tmp_path, WAVE)[0] == []


@pytest.mark.parametrize("cut", [5, 20, 200, len(WAVE) - 3])
def test_truncated_glb(tmp_path: Path, cut: int) -> None:
    codes, _sink = footage_of(tmp_path, WAVE[:cut])
    assert codes == ["LP002"]


def test_wrong_magic(tmp_path: Path) -> None:
    codes, sink = footage_of(tmp_path, b"gLTF" + WAVE[4:])
    assert codes == ["LP002"] and "magic" in sink.diagnostics[0].message


def test_json_chunk_lying_about_its_length(tmp_path: Path) -> None:
    data = bytearray(WAVE)
    struct.pack_into("<I", data, 12, 10**6)
    codes, sink = footage_of(tmp_path, bytes(data))
    assert codes == ["LP002"] and "past the end" in sink.diagnostics[0].message
    struct.pack_into("<I", data, 12, 8)  # short: the JSON is cut
    assert footage_of(tmp_path, bytes(data))[0] == ["LP002"]


def test_buffer_view_out_of_range(tmp_path: Path) -> None:
    doc, binary = glb_parts(WAVE)
    doc["bufferViews"][1]["byteOffset"] = len(binary) - 4
    codes, sink = footage_of(tmp_path, build(doc, binary))
    assert codes == ["LP002"] and "outside buffer" in sink.diagnostics[0].message


def test_accessor_out_of_range(tmp_path: Path) -> None:
    doc, binary = glb_parts(WAVE)
    doc["accessors"][1]["count"] *= 50
    codes, sink = footage_of(tmp_path, build(doc, binary))
    assert codes == ["LP002"] and "out of range" in sink.diagnostics[0].message
    doc, binary = glb_parts(WAVE)
    doc["animations"][0]["samplers"][0]["output"] = 99
    assert footage_of(tmp_path, build(doc, binary))[0] == ["LP002"]


@pytest.mark.parametrize("value", [np.nan, np.inf])
def test_nan_and_inf_in_accessors(tmp_path: Path, value: float) -> None:
    doc, binary = glb_parts(WAVE)
    view = doc["bufferViews"][doc["accessors"][1]["bufferView"]]
    data = bytearray(binary)
    struct.pack_into("<f", data, view["byteOffset"] + 8, value)
    codes, _sink = footage_of(tmp_path, build(doc, bytes(data)))
    assert codes == ["LP041"]


def test_signalling_nan_is_lp041_not_a_numpy_warning(tmp_path: Path) -> None:
    """Found by fuzzing: a float32 signalling NaN made the float64 cast warn (a crash
    under -W error, a stray RuntimeWarning otherwise)."""
    doc, binary = glb_parts(WAVE)
    view = doc["bufferViews"][doc["accessors"][1]["bufferView"]]
    data = bytearray(binary)
    struct.pack_into("<I", data, view["byteOffset"] + 8, 0x7F800001)
    codes, _ = footage_of(tmp_path, build(doc, bytes(data)))
    assert codes == ["LP041"]


def test_sparse_accessor_without_indices(tmp_path: Path) -> None:
    doc, binary = glb_parts(WAVE)
    doc["accessors"][1]["sparse"] = {"count": 1, "values": {"bufferView": 0}}
    codes, sink = footage_of(tmp_path, build(doc, binary))
    assert codes == ["LP002"], sink.diagnostics


def test_non_unit_quaternions(tmp_path: Path) -> None:
    doc, binary = glb_parts(WAVE)
    view = doc["bufferViews"][doc["accessors"][1]["bufferView"]]
    data = bytearray(binary)
    struct.pack_into("<4f", data, view["byteOffset"], 0.5, 0.5, 0.5, 0.9)
    codes, sink = footage_of(tmp_path, build(doc, bytes(data)))
    assert codes == ["LP041"] and "unit" in sink.diagnostics[0].message


def test_decreasing_key_times(tmp_path: Path) -> None:
    doc, binary = glb_parts(WAVE)
    view = doc["bufferViews"][doc["accessors"][0]["bufferView"]]
    data = bytearray(binary)
    struct.pack_into("<f", data, view["byteOffset"] + 40, -1.0)
    assert footage_of(tmp_path, build(doc, bytes(data)))[0] == ["LP002"]


def test_not_json_and_not_gltf(tmp_path: Path) -> None:
    assert footage_of(tmp_path, b"{nope", "a.gltf")[0] == ["LP002"]
    assert footage_of(tmp_path, b"[1, 2]", "b.gltf")[0] == ["LP002"]
    assert footage_of(tmp_path, b'{"asset": {"version": "1.0"}}', "c.gltf")[0] == ["LP002"]
    assert footage_of(tmp_path, b'{"asset": {"version": "2.0"}, "nodes": 5}', "d.gltf")[0] \
        == ["LP002"]


def test_external_buffers_resolve_and_may_not_escape(tmp_path: Path) -> None:
    doc, binary = glb_parts(WAVE)
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "wave.bin").write_bytes(binary)
    doc["buffers"][0]["uri"] = "wave.bin"
    (tmp_path / "sub" / "ok.gltf").write_text(json.dumps(doc))
    sink = Sink()
    gf = open_gltf(tmp_path / "sub" / "ok.gltf", sink, SPAN)
    assert gf is not None and gltf_footage(gf, "wave", sink, SPAN) is not None
    assert not sink.diagnostics
    (tmp_path / "secret.bin").write_bytes(binary)
    for uri in ("../secret.bin", "/etc/passwd", "http://example.com/x.bin"):
        doc["buffers"][0]["uri"] = uri
        (tmp_path / "sub" / "bad.gltf").write_text(json.dumps(doc))
        sink = Sink()
        assert open_gltf(tmp_path / "sub" / "bad.gltf", sink, SPAN) is None
        assert sink.codes() == ["LP002"] and "refused" in sink.diagnostics[0].message


def test_missing_animation_names_the_ones_there(tmp_path: Path) -> None:
    path = tmp_path / "w.glb"
    path.write_bytes(WAVE)
    sink = Sink()
    assert gltf_footage(open_gltf(path, sink, SPAN), "dance", sink, SPAN) is None
    assert sink.codes() == ["LP002"] and "wave" in sink.diagnostics[0].message


# --- BVH ----------------------------------------------------------------------------

GOOD_BVH = footage_gen.bvh_text(footage_gen.nod, 0.5)


def bvh(tmp_path: Path, text: str) -> tuple[object, Sink]:
    path = tmp_path / "f.bvh"
    path.write_text(text)
    sink = Sink()
    return read_bvh(path, sink, SPAN), sink


def test_bvh_missing_channels_on_a_line(tmp_path: Path) -> None:
    lines = GOOD_BVH.splitlines()
    motion = lines.index("MOTION")
    lines[motion + 5] = " ".join(lines[motion + 5].split()[:-2])
    result, sink = bvh(tmp_path, "\n".join(lines) + "\n")
    assert result is None and sink.codes() == ["LP002"]
    assert f"line {motion + 6}" in sink.diagnostics[0].message


def test_bvh_frame_count_too_high_warns_and_uses_frames_present(tmp_path: Path) -> None:
    text = GOOD_BVH.replace("Frames: 31", "Frames: 50")
    result, sink = bvh(tmp_path, text)
    assert result is not None and result.frames == 31
    assert [(d.code, d.severity.value) for d in sink.diagnostics] == [("LP002", "warning")]


def test_bvh_last_line_cut_short_is_dropped(tmp_path: Path) -> None:
    result, sink = bvh(tmp_path, GOOD_BVH.rstrip()[:-20])
    assert result is not None and result.frames == 30
    assert [d.severity.value for d in sink.diagnostics] == ["warning", "warning"]


def test_bvh_crlf_tabs_and_other_orders(tmp_path: Path) -> None:
    text = GOOD_BVH.replace("Zrotation Xrotation Yrotation", "Xrotation Yrotation Zrotation")
    result, sink = bvh(tmp_path, text.replace("  ", "\t").replace("\n", "\r\n"))
    assert result is not None and not sink.diagnostics


@pytest.mark.parametrize("change", [
    ("HIERARCHY", "HIERARCH"), ("CHANNELS 3", "CHANNELS 4"), ("Zrotation", "Wrotation"),
    ("MOTION", "MOTIONS"), ("Frame Time: 0.016667", "Frame Time: -1"),
    ("OFFSET 0.000000 10.000000", "OFFSET 0.000000 abc"), ("}", "")])
def test_bvh_broken_structure(tmp_path: Path, change: tuple[str, str]) -> None:
    result, sink = bvh(tmp_path, GOOD_BVH.replace(*change, 1))
    assert result is None and sink.codes() == ["LP002"]
    assert "line" in sink.diagnostics[0].message


def test_bvh_nan_and_garbage_values(tmp_path: Path) -> None:
    lines = GOOD_BVH.splitlines()
    lines[-1] = lines[-1].replace(lines[-1].split()[3], "inf", 1)
    assert bvh(tmp_path, "\n".join(lines))[1].codes() == ["LP041"]
    lines[-1] = lines[-1].replace("inf", "1.2.3", 1)
    assert bvh(tmp_path, "\n".join(lines))[1].codes() == ["LP002"]


def test_bvh_empty_and_binary(tmp_path: Path) -> None:
    assert bvh(tmp_path, "")[1].codes() == ["LP002"]
    path = tmp_path / "bin.bvh"
    path.write_bytes(bytes(range(256)) * 10)
    sink = Sink()
    assert read_bvh(path, sink, SPAN) is None and sink.codes() == ["LP002"]


def test_rest_pose_bvh_past_float32_at_the_library_scale(tmp_path: Path) -> None:
    """A <RestPose> BVH is read at the library's skeletonScale like every sample: a root
    position of 1e37 units at scale 100 is past float32 and must be LP041 at the RestPose,
    not pass lint and then fail the bake as a skeleton that 'does not span a body frame'."""
    from click.testing import CliRunner

    from mpmlc.cli import main

    data = Path(__file__).parents[1] / "data" / "libraries"
    (tmp_path / "footage").mkdir()
    (tmp_path / "footage" / "skel.bvh").write_bytes((data / "footage" / "skel.bvh").read_bytes())
    head, motion = (data / "footage" / "nod.bvh").read_text().split("MOTION")
    lines = motion.strip().splitlines()
    first = next(i for i, line in enumerate(lines) if line.startswith("Frame Time")) + 1
    frames = [" ".join(["1e37", *line.split()[1:]]) for line in lines[first:]]
    (tmp_path / "footage" / "huge.bvh").write_text(
        head + "MOTION\n" + "\n".join(lines[:first] + frames) + "\n")
    library = (data / "lp005_rest_pose.xml").read_text().replace(
        'footage/nod.bvh" frame="5000"', 'footage/huge.bvh" frame="0"').replace(
        'transitionRate="0.5"', 'transitionRate="0.5" skeletonScale="100"')
    (tmp_path / "lib.xml").write_text(library)
    result = CliRunner().invoke(main, ["lint-phases", "--no-color", str(tmp_path / "lib.xml")])
    assert result.exit_code == 1, result.output
    assert "lib.xml:4:3: error[LP041]: rest pose: huge.bvh has lengths up to 1e+37" in result.output
