"""Render the bundled girl at the stroke of every bundled gesture (headless Blender).

Run from the repository root with the project's Python (not with Blender)::

    .venv/bin/python samples/characters/girl/render_gestures.py [OUT_DIR]

Step 1 (project Python, pygltflib): merge ``mpmlc/resources/girl/girl.glb`` (mesh, skin)
with the animations of ``footage.glb`` into a temporary preview GLB, and read
``library.xml`` to find each gesture's stroke time (the middle of its essential part,
phases 1..n-2) for its first sample (the sample at the default position, if any).
Step 2: run ``blender -b -P`` on this same file; inside Blender it imports the preview,
switches the armature to each animation, sets the frame, and renders a 640x480 PNG per
gesture with Workbench from a camera in front, plus a contact sheet ``overview.png``.
Default OUT_DIR: ``docs/images/gestures``.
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
REPO = os.path.dirname(os.path.dirname(os.path.dirname(HERE)))
RES = os.path.join(REPO, "mpmlc", "resources", "girl")


# ----------------------------------------------------------------- step 1: project python
def stroke_times() -> list[dict]:
    import xml.etree.ElementTree as ET

    root = ET.parse(os.path.join(RES, "library.xml")).getroot()
    jobs = []
    for m in root.iter("Motion"):
        if m.get("kind") != "gesture":
            continue
        n = len(m.findall("Phase"))
        adverbs = [float(a.get("default")) for a in m.findall("Adverb")]
        samples = m.findall("Sample")
        chosen = samples[0]
        for s in samples:  # prefer the sample nearest the default position
            pos = [float(v) for v in s.get("position", "").replace(",", " ").split()]
            if pos == adverbs:
                chosen = s
        b = [float(x.get("time")) for x in chosen.findall("Boundary")]
        jobs.append({"motion": m.get("name"), "animation": chosen.get("animation"),
                     "time": 0.5 * (b[1] + b[n - 1]), "duration": b[-1]})
    return jobs


def merged_preview(path: str) -> None:
    import pygltflib as G

    girl = G.GLTF2().load(os.path.join(RES, "girl.glb"))
    foot = G.GLTF2().load(os.path.join(RES, "footage.glb"))
    blob = bytearray(girl.binary_blob())
    while len(blob) % 4:
        blob.append(0)
    off_bv, off_acc = len(girl.bufferViews), len(girl.accessors)
    base = len(blob)
    blob += foot.binary_blob()
    for bv in foot.bufferViews:
        bv.byteOffset = (bv.byteOffset or 0) + base
        girl.bufferViews.append(bv)
    for acc in foot.accessors:
        acc.bufferView += off_bv
        girl.accessors.append(acc)
    by_name = {n.name: i for i, n in enumerate(girl.nodes)}
    for anim in foot.animations:
        for s in anim.samplers:
            s.input += off_acc
            s.output += off_acc
        for c in anim.channels:
            c.target.node = by_name[foot.nodes[c.target.node].name]
        girl.animations.append(anim)
    girl.buffers[0].byteLength = len(blob)
    girl.set_binary_blob(bytes(blob))
    girl.save_binary(path)


def main() -> None:
    out = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                          os.path.join(REPO, "docs", "images", "gestures"))
    os.makedirs(out, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        glb = os.path.join(tmp, "preview.glb")
        merged_preview(glb)
        jobs = {"glb": glb, "out": out, "tmp": tmp, "jobs": stroke_times()}
        spec = os.path.join(tmp, "jobs.json")
        with open(spec, "w") as f:
            json.dump(jobs, f)
        subprocess.run(["blender", "-b", "--factory-startup", "-P", os.path.abspath(__file__),
                        "--", spec], check=True)


# ----------------------------------------------------------------- step 2: inside blender
def blender_main() -> None:
    import math

    with open(sys.argv[sys.argv.index("--") + 1]) as handle:
        spec = json.load(handle)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.fps = 30
    import numpy  # the 3.4 glTF importer still uses numpy.bool

    numpy.bool = bool
    bpy.ops.import_scene.gltf(filepath=spec["glb"])
    arm = next(o for o in sc.objects if o.type == "ARMATURE")
    ad = arm.animation_data or arm.animation_data_create()
    for tr in list(ad.nla_tracks):
        ad.nla_tracks.remove(tr)

    cam_data = bpy.data.cameras.new("cam")
    cam_data.lens = 50
    cam = bpy.data.objects.new("cam", cam_data)
    sc.collection.objects.link(cam)
    sc.camera = cam
    sc.render.engine = "BLENDER_WORKBENCH"
    sc.display.shading.light = "STUDIO"
    sc.display.shading.color_type = "MATERIAL"
    sc.display.shading.show_shadows = True
    sc.display.shading.show_cavity = False
    sc.display.shading.show_object_outline = True
    sc.render.film_transparent = False
    world = bpy.data.worlds.new("w")
    sc.world = world
    sc.render.resolution_x, sc.render.resolution_y = 640, 480
    sc.render.resolution_percentage = 100
    sc.display_settings.display_device = "sRGB"
    # a floor so feet on y = 0 are visible as such
    bpy.ops.mesh.primitive_plane_add(size=4, location=(0, 0, 0))

    views = {"front": ((0.0, -3.6, 0.84), (math.radians(90), 0, 0)),
             "quarter": ((2.3, -2.8, 1.05), (math.radians(86), 0, math.radians(39.5)))}
    rendered = []
    for job in [{"motion": "rest", "animation": None, "time": 0.0}] + spec["jobs"]:
        if job["animation"] is None:
            ad.action = None
            for pb in arm.pose.bones:
                pb.rotation_quaternion = (1, 0, 0, 0)
                pb.location = (0, 0, 0)
            sc.frame_set(0)
        else:
            act = next(a for a in bpy.data.actions if a.name == job["animation"]
                       or a.name.startswith(job["animation"] + "_"))
            ad.action = act
            f0, f1 = act.frame_range
            fr = f0 + job["time"] / job["duration"] * (f1 - f0)
            sc.frame_set(math.floor(fr), subframe=fr - math.floor(fr))
        for view, (loc, rot) in views.items():
            cam.location, cam.rotation_euler = loc, rot
            if view == "front":
                path = os.path.join(spec["out"], job["motion"] + ".png")
            else:  # only for the contact sheet
                path = os.path.join(spec["tmp"], f"{job['motion']}_{view}.png")
            sc.render.filepath = path
            bpy.ops.render.render(write_still=True)
            rendered.append((view, path))
    contact_sheet(rendered, os.path.join(spec["out"], "overview.png"))
    print("RENDERED", json.dumps(rendered))


def contact_sheet(rendered: list, path: str) -> None:
    """Front views on top, three-quarter views below, each at half size."""
    import numpy as np

    rows = {"front": [], "quarter": []}
    for view, p in rendered:
        img = bpy.data.images.load(p)
        w, h = img.size
        px = np.array(img.pixels[:], dtype=np.float32).reshape(h, w, 4)
        rows[view].append(px.reshape(h // 2, 2, w // 2, 2, 4).mean(axis=(1, 3)))
        bpy.data.images.remove(img)
    sheet = np.concatenate([np.concatenate(rows["quarter"], axis=1),
                            np.concatenate(rows["front"], axis=1)], axis=0)
    h, w = sheet.shape[:2]
    out = bpy.data.images.new("overview", w, h, alpha=True)
    out.pixels[:] = sheet.ravel()
    out.filepath_raw = path
    out.file_format = "PNG"
    out.save()


if __name__ == "__main__":
    if bpy is None:
        main()
    else:
        blender_main()
