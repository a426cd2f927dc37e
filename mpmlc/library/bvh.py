"""BVH motion capture: hierarchy and motion, Euler angles to quaternions once on reading.

Handles any hierarchy and channel order (each joint's rotation channels apply in the
order listed, as intrinsic rotations, BVH's convention), End Sites, CRLF and tab
indentation, position channels on any joint, and a declared frame count that does not
match the motion lines (a warning; the frames present are used). Lengths are multiplied
by `scale` (library: 0.01 turns centimetres into metres). Hostile or broken files give a
diagnostic (LP002 structure, LP041 NaN/infinite values), never an exception.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.diagnostics.lines import split_lines
from mpmlc.library.footage import Footage, read_regular_file
from mpmlc.motion import quat
from mpmlc.records import dataclass

MAX_BYTES = 256 * 1024 * 1024
_AXES = {"X": 0, "Y": 1, "Z": 2}


@dataclass(frozen=True)
class BvhJoint:
    name: str
    parent: int  # -1 for the root
    offset: tuple[float, float, float]  # file units
    channels: tuple[str, ...]  # as written, e.g. ("Xposition", ..., "Zrotation")
    end_site: tuple[float, float, float] | None = None  # the End Site offset, if any
    line: int = 0


@dataclass(frozen=True)
class BvhFile:
    path: Path
    joints: tuple[BvhJoint, ...]
    frame_time: float
    values: np.ndarray  # (F, C) float64, file units and degrees
    declared_frames: int

    @property
    def frames(self) -> int:
        return int(self.values.shape[0])


class _BvhError(Exception):
    """A structural problem at a line of the file (turned into LP002 by read_bvh)."""

    def __init__(self, line: int, message: str) -> None:
        super().__init__(message)
        self.line = line


def _tokens(lines: list[str]) -> list[tuple[str, int]]:
    return [(tok, n) for n, text in enumerate(lines, 1) for tok in text.split()]


def _number(tok: tuple[str, int]) -> float:
    try:
        value = float(tok[0])
    except ValueError:
        raise _BvhError(tok[1], f"'{tok[0][:20]}' is not a number") from None
    if not np.isfinite(value):
        raise _BvhError(tok[1], f"'{tok[0][:20]}' is not a finite number")
    return value


def _parse_hierarchy(toks: list[tuple[str, int]]) -> tuple[list[BvhJoint], int]:
    """Joints in file order (parents first) and the index of the MOTION token."""
    joints: list[BvhJoint] = []
    stack: list[int] = []  # joint indices; -2 marks an End Site block
    i = 0
    if not toks or toks[0][0].upper() != "HIERARCHY":
        raise _BvhError(toks[0][1] if toks else 1, "a BVH file starts with HIERARCHY")
    i = 1
    pending: dict[str, object] | None = None
    while i < len(toks):
        word, line = toks[i]
        key = word.upper()
        if key in ("ROOT", "JOINT"):
            if key == "ROOT" and stack:
                raise _BvhError(line, "ROOT inside another joint")
            if key == "JOINT" and not stack:
                raise _BvhError(line, "JOINT outside any ROOT")
            parts = []
            i += 1
            while i < len(toks) and toks[i][1] == line and toks[i][0] != "{":
                parts.append(toks[i][0])
                i += 1
            if not parts:
                raise _BvhError(line, f"{word} without a name")
            if joints and key == "ROOT":
                raise _BvhError(line, "a second ROOT (only one skeleton per file is read)")
            parent = stack[-1] if stack else -1
            if parent == -2:
                raise _BvhError(line, "a JOINT inside an End Site")
            pending = {"name": " ".join(parts), "parent": parent, "line": line}
            continue
        if key == "END":
            if i + 1 < len(toks) and toks[i + 1][0].upper() == "SITE":
                i += 1
            if not stack or stack[-1] == -2:
                raise _BvhError(line, "End Site outside a joint")
            pending = {"end": True, "line": line}
            i += 1
            continue
        if word == "{":
            if pending is None:
                raise _BvhError(line, "'{' without ROOT, JOINT or End Site before it")
            if pending.get("end"):
                stack.append(-2)
                pending = None  # a second '{' after an End Site opens nothing
            else:
                joints.append(BvhJoint(str(pending["name"]), int(pending["parent"]),  # type: ignore[call-overload]
                                       (0.0, 0.0, 0.0), (), None, int(pending["line"])))  # type: ignore[call-overload]
                stack.append(len(joints) - 1)
                pending = None
            i += 1
            continue
        if word == "}":
            if not stack:
                raise _BvhError(line, "'}' without an open joint")
            stack.pop()
            pending = None
            i += 1
            continue
        if key == "OFFSET":
            if not stack:
                raise _BvhError(line, "OFFSET outside a joint")
            if i + 3 >= len(toks):
                raise _BvhError(line, "OFFSET needs three numbers")
            offset = (_number(toks[i + 1]), _number(toks[i + 2]), _number(toks[i + 3]))
            if stack[-1] == -2:
                j = stack[-2]
                joints[j] = _replace(joints[j], end_site=offset)
            else:
                joints[stack[-1]] = _replace(joints[stack[-1]], offset=offset)
            i += 4
            continue
        if key == "CHANNELS":
            if not stack or stack[-1] == -2:
                raise _BvhError(line, "CHANNELS outside a joint")
            if i + 1 >= len(toks):
                raise _BvhError(line, "CHANNELS needs a count")
            try:
                count = int(toks[i + 1][0])
            except ValueError:
                raise _BvhError(line, f"CHANNELS count '{toks[i + 1][0][:20]}' is not an "
                                "integer") from None
            names = [t for t, _ in toks[i + 2:i + 2 + count]]
            if (count < 0 or count > 9 or len(names) < count
                    or any(t[1] != line for t in toks[i + 2:i + 2 + count])):
                raise _BvhError(line, f"CHANNELS {count} does not list {count} channels "
                                "on its line")
            for name in names:
                if len(name) != 9 or name[0].upper() not in _AXES or \
                        name[1:].lower() not in ("rotation", "position"):
                    raise _BvhError(line, f"unknown channel '{name[:20]}' (Xposition .. "
                                    "Zrotation)")
            joints[stack[-1]] = _replace(joints[stack[-1]], channels=tuple(names))
            i += 2 + count
            continue
        if key == "MOTION":
            if stack:
                raise _BvhError(line, "MOTION before every joint's '}' (unbalanced braces)")
            if not joints:
                raise _BvhError(line, "the hierarchy has no joints")
            return joints, i
        raise _BvhError(line, f"unexpected '{word[:20]}' in the hierarchy")
    raise _BvhError(toks[-1][1] if toks else 1, "no MOTION section")


def _replace(joint: BvhJoint, **changes: object) -> BvhJoint:
    from dataclasses import replace

    return replace(joint, **changes)  # type: ignore[arg-type]


def _header_value(line: str, prefix: str, n: int) -> str:
    if not line.lower().startswith(prefix.lower()):
        raise _BvhError(n, f"expected '{prefix} ...' after MOTION")
    return line[len(prefix):].strip()


def read_bvh(path: Path, sink: Sink, span: Span, label: str | None = None) -> BvhFile | None:
    """Parse a BVH file; None with an LP002/LP041 diagnostic at `span` when it is broken.

    A declared `Frames:` count that differs from the motion lines is a warning (LP002);
    the frames present are used. A last motion line cut short is dropped with a warning.
    """
    label = label or path.name
    try:
        text = read_regular_file(path, MAX_BYTES).decode("utf-8", errors="replace")
    except OSError as exc:
        sink.error(codes.FOOTAGE_UNREADABLE,
                   f"{label}: cannot read the footage ({exc.strerror or exc})", span,
                   hint="check the footage path, relative to the library file")
        return None
    lines = split_lines(text)
    try:
        return _parse(path, lines, sink, span, label)
    except _BvhError as exc:
        sink.error(codes.FOOTAGE_UNREADABLE, f"{label} line {exc.line}: {exc}", span,
                   hint="the file is not a valid BVH; re-export it")
        return None


def _parse(path: Path, lines: list[str], sink: Sink, span: Span, label: str) -> BvhFile | None:
    motion_line = next((n for n, text in enumerate(lines) if text.strip().upper() == "MOTION"),
                       None)
    if motion_line is None:
        raise _BvhError(len(lines), "no MOTION section")
    joints, _ = _parse_hierarchy(_tokens(lines[:motion_line + 1]))
    rest = [(n, text.strip()) for n, text in enumerate(lines[motion_line + 1:], motion_line + 2)]
    rest = [(n, t) for n, t in rest if t]
    if len(rest) < 2:
        raise _BvhError(motion_line + 1, "MOTION needs 'Frames:' and 'Frame Time:' lines")
    (n1, frames_line), (n2, time_line) = rest[0], rest[1]
    try:
        declared = int(_header_value(frames_line, "Frames:", n1))
    except ValueError:
        raise _BvhError(n1, "the Frames: count is not an integer") from None
    frame_time = _number((_header_value(time_line, "Frame Time:", n2), n2))
    if frame_time <= 0:
        raise _BvhError(n2, f"Frame Time {frame_time} must be positive")
    channels = sum(len(j.channels) for j in joints)
    data = rest[2:]
    counts = np.fromiter((len(t.split()) for _, t in data), dtype=np.int64, count=len(data))
    wrong = np.flatnonzero(counts != channels)
    if wrong.size and wrong[0] == len(data) - 1 and counts[-1] < channels:
        sink.warning(codes.FOOTAGE_UNREADABLE,
                     f"{label} line {data[-1][0]}: the last motion line has "
                     f"{counts[-1]} of {channels} values (cut short); it is dropped", span)
        data, wrong = data[:-1], wrong[:-1]
    if wrong.size:
        n = data[int(wrong[0])][0]
        raise _BvhError(n, f"this motion line has {counts[wrong[0]]} values, but the "
                        f"hierarchy declares {channels} channels "
                        f"({wrong.size} line(s) differ)")
    if not data:
        raise _BvhError(n2, "no motion lines (no frames)")
    if declared != len(data):
        sink.warning(codes.FOOTAGE_UNREADABLE,
                     f"{label}: declares Frames: {declared} but has {len(data)} "
                     f"motion lines; the {len(data)} frames present are used", span,
                     hint=f"set 'Frames: {len(data)}' in the file")
    try:
        values = np.array(" ".join(t for _, t in data).split(), dtype=np.float64)
    except ValueError:
        for n, t in data:
            for tok in t.split():
                try:
                    float(tok)
                except ValueError:
                    raise _BvhError(n, f"'{tok[:20]}' is not a number") from None
        raise
    values = values.reshape(len(data), channels)
    bad = ~np.isfinite(values)
    if bad.any():
        f, c = (int(v) for v in np.argwhere(bad)[0])
        names = [(j.name, ch) for j in joints for ch in j.channels]
        sink.error(codes.BAD_VALUES, f"{label} line {data[f][0]}: {int(bad.sum())} NaN or infinite "
                   f"value(s), the first in frame {f}, channel {c + 1} ({names[c][0]} "
                   f"{names[c][1]})", span, hint="re-export the footage; every channel value "
                   "must be a finite number")
        return None
    return BvhFile(path, tuple(joints), frame_time, values, declared)


def _rotation_of(joint_values: np.ndarray, axes: str) -> np.ndarray:
    """Euler channels (F, k) in the listed axis order -> (F, 4), intrinsic."""
    if len(axes) == 3:
        return quat.from_euler(joint_values, axes)
    q = np.zeros((joint_values.shape[0], 4))
    q[:, 3] = 1.0
    for k, axis in enumerate(axes):
        v = np.zeros((joint_values.shape[0], 3))
        v[:, _AXES[axis]] = np.deg2rad(joint_values[:, k])
        q = quat.multiply(q, quat.exp_map(v))
    return q


_FLOAT32_MAX = float(np.finfo(np.float32).max)


def scale_fits(bvh: BvhFile, scale: float, sink: Sink, span: Span, what: str) -> bool:
    """Whether the file's lengths times `scale` are metres a glTF float32 accessor can
    hold; LP041 otherwise. Checked before multiplying, which would overflow float64 too."""
    offsets = [abs(v) for j in bvh.joints for v in (*j.offset, *(j.end_site or ()))]
    columns = [c for c, ch in enumerate(ch for j in bvh.joints for ch in j.channels)
               if ch[1:].lower() == "position"]
    largest = max(offsets + ([float(np.abs(bvh.values[:, columns]).max())] if columns and
                             bvh.values.size else []), default=0.0)
    if largest == 0.0 or abs(scale) <= _FLOAT32_MAX / largest:
        return True
    sink.error(codes.BAD_VALUES, f"{what}: {bvh.path.name} has lengths up to {largest:g} file "
               f"units; at scale {scale:g} they exceed float32's 3.4e38 m (glTF's accessors)", span,
               hint="the scale turns file units into metres: 0.01 for centimetres")
    return False


def bvh_footage(bvh: BvhFile, scale: float, label: str | None = None) -> Footage:
    """The motion as a Footage: rotations of every joint with rotation channels, the
    translation of every joint with position channels (in metres, x `scale`). Joints that
    share a channel order are converted together (one from_euler per order)."""
    names: list[str] = []
    groups: dict[str, tuple[list[int], list[list[int]]]] = {}  # order -> (slots, columns)
    translations: dict[str, np.ndarray] = {}
    column = 0
    frames = bvh.frames
    for joint in bvh.joints:
        cols = list(range(column, column + len(joint.channels)))
        column += len(joint.channels)
        rot = [(c, ch[0].upper()) for c, ch in zip(cols, joint.channels)
               if ch[1:].lower() == "rotation"]
        pos = [(c, ch[0].upper()) for c, ch in zip(cols, joint.channels)
               if ch[1:].lower() == "position"]
        if rot:
            order = "".join(a for _, a in rot)
            slots, columns = groups.setdefault(order, ([], []))
            slots.append(len(names))
            columns.append([c for c, _ in rot])
            names.append(joint.name)
        if pos:
            t = np.tile(np.asarray(joint.offset, dtype=np.float64), (frames, 1))
            for c, axis in pos:
                t[:, _AXES[axis]] = bvh.values[:, c]
            translations[joint.name] = t * scale
    rot_array = np.zeros((frames, len(names), 4), dtype=np.float64)
    for order, (slots, columns) in groups.items():
        angles = bvh.values[:, np.array(columns)]  # (F, n, k)
        rot_array[:, slots] = _rotation_of(angles.reshape(-1, len(order)), order).reshape(
            frames, len(slots), 4)
    rot_array = quat.make_continuous(rot_array, axis=0)
    times = np.arange(frames, dtype=np.float64) * bvh.frame_time
    return Footage(bvh.path, label or bvh.path.name, tuple(names), times, rot_array,
                   translations, (), bvh.frame_time)


def bvh_hierarchy(bvh: BvhFile, scale: float) -> tuple[tuple[str, ...], np.ndarray, np.ndarray,
                                                       np.ndarray]:
    """names, parents (J,), rest translations (J, 3) metres, end-site offsets (J, 3) metres
    (NaN where a joint has no End Site)."""
    names = tuple(j.name for j in bvh.joints)
    parents = np.array([j.parent for j in bvh.joints], dtype=np.int64)
    offsets = np.array([j.offset for j in bvh.joints], dtype=np.float64) * scale
    ends = np.array([j.end_site if j.end_site is not None else (np.nan,) * 3
                     for j in bvh.joints], dtype=np.float64) * scale
    return names, parents, offsets, ends
