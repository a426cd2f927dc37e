"""Pictures for docs/characters.md: the girl and RiggedFigure saying hello side by side.

    .venv/bin/python tests/e2e/render_characters.py [OUT_DIR]   (default docs/images/characters)

Bakes a two-agent document (the bundled girl, and the Khronos RiggedFigure with the bone
map of samples/presentations/RiggedFigure/, © Cesium, CC-BY 4.0) where both play
`hello`, then renders moments of it (0, 0.6, 1.2, 1.8, 2.7 s) in Blender (headless,
Workbench; this same file run inside Blender) -> the strip ``hello_frames.png``; the
same with the girl and ken (``girl_and_ken.png``), and the shipped models at rest
(``bundled_models.png``: girl.glb, girl.vrm, ken.vrm). With
../shared/real-data present, also ``rest_pose.png``: two girls on CMU capture, resting
(0.5 s) and waving (2.2 s), without a declared rest pose (the CMU T-pose) and with one.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile

try:
    import bpy  # type: ignore[import-not-found]
except ImportError:
    bpy = None

HERE = os.path.dirname(os.path.abspath(__file__))
REPO = os.path.dirname(os.path.dirname(HERE))
sys.path.insert(0, HERE)

DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="Hello">
      <Entity type="human" name="yuki" resourcePath="girl">
        <Property name="position">-0.55 0 0</Property>
      </Entity>
      <Entity type="human" name="robo" resourcePath="RiggedFigure">
        <Property name="position">0.55 0 0</Property>
      </Entity>
    </Scene>
  </Head>
  <Body startImmediately="girl figure">
    <Task name="girl" priority="0">
      <Action>yuki.gesture("hello")</Action>
    </Task>
    <Task name="figure" priority="0">
      <Action>robo.gesture("hello")</Action>
    </Task>
  </Body>
</MPML3D>
"""
MOMENTS = (0.0, 0.6, 1.2, 1.8, 2.7)
# the two bundled characters: the girl on her own footage, ken on it retargeted
KEN_DOCUMENT = DOCUMENT.replace('name="robo" resourcePath="RiggedFigure"',
                                'name="ken" resourcePath="ken"').replace("robo.", "ken.")
REAL = os.path.join(REPO, "..", "shared", "real-data", "bvh")
# two girls on CMU capture (subject 141, "wave hello"): without a rest pose (left), and
# with one declared at frame 272, where the actor's arms hang (right)
REST_DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0">
  <Head>
    <Scene name="Rest">
      <Entity type="human" name="raw" resourcePath="girl">
        <Resource type="motions">raw/library.xml</Resource>
        <Property name="position">-0.45 0 0</Property>
      </Entity>
      <Entity type="human" name="rested" resourcePath="girl">
        <Resource type="motions">rested/library.xml</Resource>
        <Property name="position">0.45 0 0</Property>
      </Entity>
    </Scene>
  </Head>
  <Body startImmediately="a b">
    <Task name="a" priority="0">
      <Action>raw.wait(1)</Action><Action>raw.gesture("wave")</Action>
    </Task>
    <Task name="b" priority="0">
      <Action>rested.wait(1)</Action><Action>rested.gesture("wave")</Action>
    </Task>
  </Body>
</MPML3D>
"""
REST_LIBRARY = """<?xml version="1.0" encoding="UTF-8"?>
<MotionLibrary version="1.0" skeleton="cmu_141_16_wave.bvh" skeletonScale="0.0564">
  {rest}
  <Motion name="wave" kind="gesture">
    <Phase name="raise"/><Phase name="wave"/><Phase name="lower"/>
    <Sample name="wave" footage="cmu_141_16_wave.bvh" scale="0.0564" position="">
      <Boundary time="0.1"/><Boundary time="0.5"/><Boundary time="3.3"/><Boundary time="3.9"/>
    </Sample>
  </Motion>
</MotionLibrary>
"""
REST_MOMENTS = (0.5, 2.2)


RESOURCES = os.path.join(REPO, "mpmlc", "resources")
# the files as shipped, at rest: the girl's GLB (her A pose), her VRM and ken's (T-pose)
MODELS = ("girl/girl.glb", "girl/girl.vrm", "ken/ken.vrm")


def bake_document(folder: str, text: str = DOCUMENT) -> str:
    from pathlib import Path

    os.makedirs(folder)
    from mpmlc.bake.options import BakeOptions
    from mpmlc.diagnostics import Sink
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import bake

    shutil.copytree(os.path.join(REPO, "samples", "presentations", "RiggedFigure"),
                    os.path.join(folder, "RiggedFigure"))
    doc = os.path.join(folder, "hello.mpml")
    with open(doc, "w", encoding="utf-8") as f:
        f.write(text)
    glb = os.path.join(folder, "hello.glb")
    sink = Sink()
    assert bake(Path(doc), FrontOptions(), BakeOptions(Path(glb)), sink) is not None, \
        sink.diagnostics
    return glb


def bake_rest_document(folder: str) -> str | None:
    """The CMU rest-pose comparison, or None without ../shared/real-data."""
    from pathlib import Path

    from mpmlc.bake.options import BakeOptions
    from mpmlc.diagnostics import Sink
    from mpmlc.front.options import FrontOptions
    from mpmlc.pipeline import bake

    if not os.path.isdir(REAL):
        return None
    for name, rest in (("raw", ""), ("rested",
                                     '<RestPose footage="cmu_141_16_wave.bvh" frame="272"/>')):
        os.makedirs(os.path.join(folder, name))
        shutil.copy(os.path.join(REAL, "cmu_141_16_wave.bvh"), os.path.join(folder, name))
        with open(os.path.join(folder, name, "library.xml"), "w", encoding="utf-8") as f:
            f.write(REST_LIBRARY.format(rest=rest))
    doc = os.path.join(folder, "rest.mpml")
    with open(doc, "w", encoding="utf-8") as f:
        f.write(REST_DOCUMENT)
    glb = os.path.join(folder, "rest.glb")
    sink = Sink()
    assert bake(Path(doc), FrontOptions(), BakeOptions(Path(glb)), sink) is not None, \
        sink.diagnostics
    return glb


def main() -> None:
    out = os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                          os.path.join(REPO, "docs", "images", "characters"))
    os.makedirs(out, exist_ok=True)
    with tempfile.TemporaryDirectory() as tmp:
        from e2e_support import client_env

        jobs = [(bake_document(os.path.join(tmp, "hello")), MOMENTS, "hello_frames.png"),
                (bake_document(os.path.join(tmp, "ken"), KEN_DOCUMENT), MOMENTS,
                 "girl_and_ken.png")]
        rest = bake_rest_document(os.path.join(tmp, "rest"))
        if rest is not None:
            jobs.append((rest, REST_MOMENTS, "rest_pose.png"))
        specs = [{"glb": glb, "out": os.path.join(out, name), "frames": tmp, "fps": 30,
                  "moments": moments} for glb, moments, name in jobs]
        specs.append({"models": [os.path.join(RESOURCES, m) for m in MODELS], "frames": tmp,
                      "out": os.path.join(out, "bundled_models.png"), "fps": 30,
                      "moments": [0.0] * len(MODELS)})
        for k, job in enumerate(specs):
            spec = os.path.join(tmp, f"jobs{k}.json")
            with open(spec, "w", encoding="utf-8") as f:
                json.dump(job, f)
            subprocess.run(["blender", "-b", "--factory-startup", "-P",
                            os.path.abspath(__file__), "--", spec], check=True,
                           env=client_env(shutil.which("blender") or "blender"))


def blender_main() -> None:
    import math

    import numpy
    from render_docs import strip

    numpy.bool = bool  # Debian's Blender 3.4 glTF importer still uses numpy.bool
    with open(sys.argv[sys.argv.index("--") + 1], encoding="utf-8") as f:
        spec = json.load(f)
    bpy.ops.wm.read_factory_settings(use_empty=True)
    sc = bpy.context.scene
    sc.render.fps = spec["fps"]
    if "glb" in spec:
        bpy.ops.import_scene.gltf(filepath=spec["glb"])
    for k, model in enumerate(spec.get("models", [])):
        # the importer wants .glb; a VRM is one. Each model in a picture of its own.
        copy = os.path.join(spec["frames"], f"model{k}.glb")
        shutil.copy(model, copy)
        before = set(bpy.data.objects)
        bpy.ops.import_scene.gltf(filepath=copy)
        for o in set(bpy.data.objects) - before:
            o.hide_render = True
            o["picture"] = k
    cam = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
    cam.data.lens = 40
    sc.collection.objects.link(cam)
    sc.camera = cam
    cam.location, cam.rotation_euler = (0.0, -4.4, 1.05), (math.radians(87), 0, 0)
    sc.render.engine = "BLENDER_WORKBENCH"
    sc.display.shading.light = "STUDIO"
    sc.display.shading.color_type = "MATERIAL"
    sc.display.shading.show_shadows = True
    sc.display.shading.show_object_outline = True
    sc.world = bpy.data.worlds.new("w")
    sc.render.resolution_x, sc.render.resolution_y = 420, 380
    sc.render.resolution_percentage = 100
    bpy.ops.mesh.primitive_plane_add(size=6, location=(0, 0, 0))
    paths = []
    for i, t in enumerate(spec["moments"]):
        for o in bpy.data.objects:
            if "picture" in o:
                o.hide_render = o["picture"] != i
        frame = t * spec["fps"]
        sc.frame_set(math.floor(frame), subframe=frame - math.floor(frame))
        path = os.path.join(spec["frames"], f"hello_{i}.png")
        sc.render.filepath = path
        bpy.ops.render.render(write_still=True)
        paths.append(path)
    strip(paths, spec["out"])


if __name__ == "__main__":
    if bpy is None:
        main()
    else:
        blender_main()
