"""Blender, headless: import a bake, and at each given frame measure and render the mouth.

usage: blender --background --factory-startup --python blender_mouth.py \
           -- FILE FPS OUT_DIR F1 F2 ...

The mouth is the part of the mesh that the `aa` shape key moves. Its faces are given a
black material (the rest of the body white), the scene is set to each frame (shape key
weights from the glTF `weights` animation), a camera 0.3 m in front of the mouth
(orthographic, 12 cm wide) renders it with Workbench (flat lighting, 160 x 160) to
OUT_DIR/mouth_<frame>.png, and the dark pixels of the picture are counted. Printed as
JSON after the marker: per frame the `aa` shape key value, the dark pixel count and the
mouth's height in metres.
"""

import json
import math
import os
import sys

import numpy

numpy.bool = bool  # type: ignore[attr-defined]  # Debian's Blender 3.4 glTF importer

import bpy  # noqa: E402
from mathutils import Vector  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:]
path, fps, out_dir, frames = args[0], float(args[1]), args[2], [int(f) for f in args[3:]]
bpy.ops.wm.read_factory_settings(use_empty=True)
scene = bpy.context.scene
scene.render.fps = round(fps)
bpy.ops.import_scene.gltf(filepath=path)
body = next(o for o in bpy.data.objects if o.type == "MESH" and o.data.shape_keys)
keys = body.data.shape_keys.key_blocks
basis = numpy.array([v.co[:] for v in keys[0].data])
aa = numpy.array([v.co[:] for v in keys["aa"].data])
mouth = set(numpy.flatnonzero(numpy.abs(aa - basis).max(axis=1) > 1e-6).tolist())

black = bpy.data.materials.new("mouth")
black.diffuse_color = (0.0, 0.0, 0.0, 1.0)
white = bpy.data.materials.new("skin")
white.diffuse_color = (1.0, 1.0, 1.0, 1.0)
body.data.materials.clear()
body.data.materials.append(white)
body.data.materials.append(black)
for poly in body.data.polygons:
    poly.material_index = 1 if any(v in mouth for v in poly.vertices) else 0

scene.render.engine = "BLENDER_WORKBENCH"
scene.display.shading.light = "FLAT"
scene.display.shading.color_type = "MATERIAL"
scene.render.resolution_x = scene.render.resolution_y = 160
scene.render.film_transparent = False
scene.world = bpy.data.worlds.new("w")
scene.world.color = (1.0, 1.0, 1.0)
camera = bpy.data.objects.new("cam", bpy.data.cameras.new("cam"))
camera.data.type = "ORTHO"
camera.data.ortho_scale = 0.12
scene.collection.objects.link(camera)
scene.camera = camera

result = {"frames": {}, "mouth_vertices": len(mouth)}
for frame in frames:
    scene.frame_set(frame)
    depsgraph = bpy.context.evaluated_depsgraph_get()
    evaluated = body.evaluated_get(depsgraph)
    mesh = evaluated.to_mesh()
    world = evaluated.matrix_world
    points = numpy.array([(world @ mesh.vertices[i].co)[:] for i in sorted(mouth)])
    evaluated.to_mesh_clear()
    centre = points.mean(axis=0)
    # glTF's +Y up and +Z (where she faces) are Blender's +Z and -Y after the import
    camera.location = Vector(centre) + Vector((0.0, -0.3, 0.0))
    camera.rotation_euler = (math.pi / 2, 0.0, 0.0)  # looking along +Y, at her
    picture = os.path.join(out_dir, f"mouth_{frame}.png")
    scene.render.filepath = picture
    bpy.ops.render.render(write_still=True)
    image = bpy.data.images.load(picture)
    pixels = numpy.array(image.pixels[:]).reshape(-1, 4)
    dark = int(numpy.sum(pixels[:, :3].max(axis=1) < 0.25))
    result["frames"][str(frame)] = {
        "aa": keys["aa"].value, "dark_pixels": dark,
        "height": float(points[:, 2].max() - points[:, 2].min()), "picture": picture}
print("MPMLC_RESULT " + json.dumps(result))
