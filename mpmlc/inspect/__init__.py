"""`mpmlc inspect FILE`: what is inside a footage (BVH, glTF, GLB), for annotating it.

Joints, frames, frame rate, duration and root motion; for a chosen joint set, the
distance from the rest pose and the speed over time (mpmlc/inspect/analysis.py), a
compact plot for the terminal and an SVG (plot.py), and suggested phase boundaries.
Nothing here prints: `inspect_footage` returns the text (or JSON) and the SVG for cli.py.
"""

from __future__ import annotations

import fnmatch
import json
import math
import textwrap
from pathlib import Path
from typing import Any

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.records import dataclass


@dataclass(frozen=True)
class InspectOptions:
    joints: tuple[str, ...] = ()  # fnmatch patterns; () = every joint but the root
    animation: str | None = None  # glTF: the animation's name; None = the first
    scale: float = 0.01  # BVH units to metres
    rest_at: float | None = None  # seconds: this frame's pose is the rest; None = the file's
    as_json: bool = False


@dataclass(frozen=True)
class Inspection:
    text: str  # the report (text or JSON)
    svg: str  # the plot, for --plot


def _select(names: tuple[str, ...], root: str | None, patterns: tuple[str, ...],
            sink: Sink, span: Span) -> list[int] | None:
    if not patterns:
        chosen = [i for i, n in enumerate(names) if n != root]
        return chosen or list(range(len(names)))
    chosen = [i for i, n in enumerate(names) if any(fnmatch.fnmatchcase(n, p) for p in patterns)]
    if not chosen:
        sink.error(codes.BAD_OPTION, f"--joints {','.join(patterns)} matches none of the "
                   f"{len(names)} animated joints", span,
                   hint="joints: " + ", ".join(names[:40]) + (" ..." * (len(names) > 40)))
        return None
    return chosen


def _root_motion(root: np.ndarray | None) -> dict[str, float] | None:
    if root is None or root.shape[0] == 0:
        return None
    steps = np.linalg.norm(np.diff(root, axis=0), axis=1)
    away = np.linalg.norm(root - root[0], axis=1)
    return {"start_to_end_m": float(away[-1]), "farthest_from_start_m": float(away.max()),
            "path_m": float(steps.sum()), "height_range_m": float(np.ptp(root[:, 1]))}


def inspect_footage(path: Path, options: InspectOptions, sink: Sink) -> Inspection | None:
    """Read and analyse one footage; None (with diagnostics) when it cannot be read."""
    from mpmlc.inspect.analysis import analyse
    from mpmlc.inspect.plot import svg_plot, terminal_plot
    from mpmlc.inspect.source import read_source
    from mpmlc.motion import quat

    source = read_source(path, options.animation, options.scale, sink)
    if source is None:
        return None
    chosen = _select(source.joints, source.root_name, options.joints, sink, Span(str(path)))
    if chosen is None:
        return None
    rest = source.rest[chosen]
    if options.rest_at is not None:  # mocap: a neutral frame is a better rest than a T-pose
        frame = int(np.argmin(np.abs(source.times - options.rest_at)))
        rest = source.rotations[frame, chosen]
    curves = analyse(source.times, source.rotations[:, chosen], rest)
    root = _root_motion(source.root)
    root_index = source.joints.index(source.root_name) if source.root_name in source.joints \
        else None
    turn = (float(np.degrees(quat.angle_between(source.rotations[:, root_index],
                                                source.rotations[0, root_index]).max()))
            if root_index is not None else None)
    document: dict[str, Any] = {
        "file": source.label, "kind": source.kind, "frames": int(source.times.size),
        "keys": source.keys, "fps": source.fps, "duration": source.duration,
        "animations": list(source.animations),
        "joints": [{"name": n, "parent": p} for n, p in zip(source.joints, source.parents)],
        "root": {"joint": source.root_name, "turn_deg": turn, **(root or {})},
        "analysed": [source.joints[i] for i in chosen], "rest_at": options.rest_at,
        "times": curves.times.tolist(), "distance_deg": curves.distance.tolist(),
        "speed_deg_s": curves.speed.tolist(),
        "rests": [[float(curves.times[a]), float(curves.times[b])] for a, b in curves.rests],
        "suggestions": [s.__dict__ for s in curves.suggestions]}
    svg = svg_plot(curves, f"{source.label}: {len(chosen)} joints")
    if options.as_json:
        return Inspection(json.dumps(document, indent=1) + "\n", svg)
    return Inspection(_text(document, terminal_plot(curves), bool(options.joints)), svg)


def _wrap(text: str) -> list[str]:
    return textwrap.wrap(text, 92, subsequent_indent="  ", break_on_hyphens=False)


def _text(doc: dict[str, Any], plot: list[str], chosen: bool) -> str:
    fps = doc["fps"]
    lines = [f"{doc['file']}: {doc['kind']}, {len(doc['joints'])} animated joints, "
             f"{doc['frames']} frames at {fps:.4g} fps, {doc['duration']:.3f} s"
             + (f" (resampled from {doc['keys']} keys)" if doc["keys"] != doc["frames"] else "")]
    if len(doc["animations"]) > 1:
        lines += _wrap("animations: " + ", ".join(doc["animations"]))
    lines += _wrap("joints: " + ", ".join(
        j["name"] + ("" if j["parent"] else " (root)") for j in doc["joints"]))
    root = doc["root"]
    if root.get("path_m") is not None:
        lines += _wrap(f"root '{root['joint']}': {root['start_to_end_m']:.3f} m from start to "
                       f"end, at most {root['farthest_from_start_m']:.3f} m from the start, "
                       f"path {root['path_m']:.3f} m, height range "
                       f"{root['height_range_m']:.3f} m" + (
                           f", turns up to {root['turn_deg']:.1f} deg" if root["turn_deg"]
                           else ""))
    else:
        lines.append("root: not translated in this footage")
    analysed = doc["analysed"]
    lines += _wrap(f"analysed ({len(analysed)}): " + (", ".join(analysed) if chosen else
                                                     "every animated joint but the root"))
    distance, speed = doc["distance_deg"], doc["speed_deg_s"]
    if doc["rest_at"] is not None:
        lines.append(f"rest pose: the frame nearest {doc['rest_at']:g} s")
    lines += _wrap(f"distance from rest: {min(distance):.1f} .. {max(distance):.1f} deg "
                   f"(the joint farthest from its rest rotation); speed: up to "
                   f"{max(speed):.0f} deg/s (mean over the joints)")
    rests = doc["rests"]
    lines.append("at rest (every joint within 15 deg): " + (
        ", ".join(f"{a:.3f} .. {b:.3f} s" for a, b in rests) if rests else "never"))
    lines += ["", *plot, ""]
    suggestions = doc["suggestions"]
    if not suggestions:
        lines.append("suggested boundaries: none (no rest and no clear speed minimum)")
    else:
        lines.append("suggested boundaries:")
        lines.append(f"  {'time':>8}  {'frame':>5}  {'distance':>8}  {'speed':>7}  reason")
        for s in suggestions:
            lines.append(f"  {s['time']:8.3f}  {s['frame']:5d}  {s['distance']:6.1f}°  "
                         f"{s['speed']:5.0f}°/s  {s['reason']}")
        lines.append("  as library.xml: " + " ".join(
            f'<Boundary time="{_short(s["time"])}"/>' for s in suggestions))
    return "\n".join(lines) + "\n"


def _short(seconds: float) -> str:
    """Seconds as library.xml would say them.

    >>> _short(0.4000001), _short(1.25)
    ('0.4', '1.25')
    """
    return f"{seconds:.3f}".rstrip("0").rstrip(".") if math.isfinite(seconds) else "nan"


def write_plot(path: Path, result: Inspection, sink: Sink) -> bool:
    """Write the SVG atomically; G500 when it cannot be written."""
    from mpmlc.atomic import write_all

    if path.suffix.lower() != ".svg":
        sink.error(codes.BAD_OUTPUT_NAME, f"'{path}': the plot is written as SVG; name it .svg",
                   Span(str(path)))
        return False
    try:
        write_all([(path, result.svg.encode("utf-8"))])
    except OSError as exc:
        sink.error(codes.OUTPUT_UNWRITABLE, f"cannot write the plot: {exc.strerror or exc}",
                   Span(str(path)))
        return False
    return True
