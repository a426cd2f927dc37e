"""Pictures for the docs: the interruption sample, baked and looked at.

    .venv/bin/python tests/e2e/render_docs.py [OUT_DIR]      (default docs/images/bake)

1. Bakes samples/presentations/interruption.mpml at 30 fps (frames) and 240 fps (plot).
2. Plot (matplotlib, installed in the venv only for this script; not a dependency of
   mpmlc): the angle from rest and the angular speed of the most-moving joint of yuki
   around the interruption, read back from the baked GLB, with the interruption and the
   transition marked -> ``interruption_plot.png``.
3. Blender, headless (this same file run inside Blender): frames at the moments of
   interest (before, at the interruption, mid-transition, its end, after) rendered with
   Workbench -> ``interruption_<n>.png`` and a strip ``interruption_frames.png``.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

try:
    import bpy  # type: ignore[import-not-found]
except ImportError:
    bpy = None

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))


def moments(trace: list[dict], entity: str) -> list[tuple[str, float]]:
    inter = next(e for e in trace if e["event"] == "interrupted" and e["entity"] == entity)
    trans = next(e for e in trace if e["event"] == "transition" and e["entity"] == entity
                 and e["time"] >= inter["time"] - 1e-9)
    t0, dur = inter["time"], trans["duration"]
    return [("before", max(t0 - 0.45, 0.0)), ("interrupted", t0), ("mid-transition", t0 + dur / 2),
            ("transition end", t0 + dur), ("after", t0 + dur + 0.8)]


def plot(glb: str, trace: list[dict], out: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    from pathlib import Path

    import matplotlib.pyplot as plt
    import numpy as np

    sys.path.insert(0, os.path.join(REPO, "tests", "bake"))
    from bake_readback import read_bake

    from mpmlc.motion import quat

    yuki = read_bake(Path(glb))["yuki"]
    marks = moments(trace, "yuki")
    t0, t_end = marks[1][1], marks[3][1]
    window = (yuki.times >= t0 - 1.2) & (yuki.times <= t_end + 1.2)
    t = yuki.times[window]
    q = yuki.rotations[window]
    omega = quat.angular_velocity(q, float(np.median(np.diff(t))))
    speed = np.linalg.norm(omega, axis=-1)
    joint = int(np.argmax(speed.max(axis=0)))
    doc_rest = yuki.rotations[0, joint]
    angle = quat.angle_between(doc_rest, q[:, joint])
    fig, (a1, a2) = plt.subplots(2, 1, figsize=(8, 5), sharex=True, dpi=110)
    a1.plot(t, np.degrees(angle), color="#1f5fa8")
    a1.set_ylabel(f"{yuki.joints[joint]}\nangle from t=0 (deg)")
    a2.plot(t, speed[:, joint], color="#b5401f")
    a2.set_ylabel("angular speed (rad/s)")
    a2.set_xlabel("time (s), read back from the baked GLB at 240 fps")
    for ax in (a1, a2):
        ax.axvspan(t0, t_end, color="#f0c040", alpha=0.25, lw=0)
        ax.axvline(t0, color="k", lw=0.8, ls="--")
        ax.grid(alpha=0.3)
    a1.set_title("interruption.mpml: show_size interrupted (dashed), C1 transition (shaded)")
    fig.tight_layout()
    fig.savefig(out)
    print("wrote", out)


def main() -> None:
    from pathlib import Path

    from mpmlc.bake.options import BakeOptions
    from mpmlc.diagnostics import Sink
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import bake

    out = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                          os.path.join(REPO, "docs", "images", "bake"))
    os.makedirs(out, exist_ok=True)
    sample = Path(REPO) / "samples" / "presentations" / "interruption.mpml"
    with tempfile.TemporaryDirectory() as tmp:
        glb30, glb240 = os.path.join(tmp, "i30.glb"), os.path.join(tmp, "i240.glb")
        for path, fps in ((glb30, 30.0), (glb240, 240.0)):
            sink = Sink()
            timeline = bake(sample, FrontOptions(), BakeOptions(Path(path), fps=fps), sink)
            assert timeline is not None, sink.diagnostics
        trace = timeline.trace_json()
        plot(glb240, trace, os.path.join(out, "interruption_plot.png"))
        spec = os.path.join(tmp, "jobs.json")
        with open(spec, "w", encoding="utf-8") as f:
            json.dump({"glb": glb30, "out": out, "fps": 30,
                       "moments": moments(trace, "yuki")}, f)
        subprocess.run(["blender", "-b", "--factory-startup", "-P", os.path.abspath(__file__),
                        "--", spec], check=True)


def blender_main() -> None:
    import math

    import numpy

    numpy.bool = bool  # Debian's Blender 3.4 glTF importer still uses numpy.bool
    with open(sys.argv[sys.argv.index("--") + 1], encoding="utf-8") as handle:
        spec = json.load(handle)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.fps = spec["fps"]
    bpy.ops.import_scene.gltf(filepath=spec["glb"])
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    cam.data.lens = 40
    sc.collection.objects.link(cam)
    sc.camera = cam
    cam.location, cam.rotation_euler = (1.6, -4.6, 1.15), (math.radians(85), 0, math.radians(17))
    sc.render.engine = "BLENDER_WORKBENCH"
    sc.display.shading.light = "STUDIO"
    sc.display.shading.color_type = "MATERIAL"
    sc.display.shading.show_shadows = True
    sc.display.shading.show_object_outline = True
    sc.world = bpy.data.worlds.new("w")
    sc.render.resolution_x, sc.render.resolution_y = 480, 400
    sc.render.resolution_percentage = 100
    bpy.ops.mesh.primitive_plane_add(size=6, location=(0.7, 0, 0))
    paths = []
    for i, (_label, t) in enumerate(spec["moments"]):
        frame = t * spec["fps"]
        sc.frame_set(math.floor(frame), subframe=frame - math.floor(frame))
        path = os.path.join(spec["out"], f"interruption_{i}.png")
        sc.render.filepath = path
        bpy.ops.render.render(write_still=True)
        paths.append(path)
    strip(paths, os.path.join(spec["out"], "interruption_frames.png"))


def strip(paths: list[str], out: str) -> None:
    import numpy as np

    tiles = []
    for p in paths:
        img = bpy.data.images.load(p)
        w, h = img.size
        tiles.append(np.array(img.pixels[:], dtype=np.float32).reshape(h, w, 4))
        bpy.data.images.remove(img)
    sheet = np.concatenate(tiles, axis=1)
    h, w = sheet.shape[:2]
    image = bpy.data.images.new("strip", w, h, alpha=True)
    image.pixels[:] = sheet.ravel()
    image.filepath_raw = out
    image.file_format = "PNG"
    image.save()


if __name__ == "__main__":
    if bpy is None:
        main()
    else:
        blender_main()
