"""Blender, headless: import one bake and print what came in, as JSON on one line.

usage: blender --background --factory-startup --python blender_import.py -- FILE [FPS [OUT.json]]

FPS (default 24, Blender's) is set as the scene's frame rate before the import, so the
action's frame range is the presentation's duration times FPS.

Debian's Blender 3.4 glTF importer calls ``numpy.bool``, which numpy 1.24 removed, so the
alias is put back before the add-on is imported. Printed (and written to OUT.json when
given): errors (exceptions and error reports of the import), frame range of the scene
and of the action, fps, armature names with their bone counts, and the action names.
"""

import json
import sys
import traceback

import numpy

numpy.bool = bool  # type: ignore[attr-defined]

import bpy  # noqa: E402

args = sys.argv[sys.argv.index("--") + 1:] if "--" in sys.argv else []
path = args[0]
fps = float(args[1]) if len(args) > 1 else 24.0
out_path = args[2] if len(args) > 2 else None
result = {"file": path, "errors": [], "armatures": {}, "actions": {}, "frame_range": None,
          "fps": None, "blender": bpy.app.version_string}
bpy.context.scene.render.fps = round(fps)
bpy.context.scene.render.fps_base = round(fps) / fps
for obj in list(bpy.data.objects):
    bpy.data.objects.remove(obj, do_unlink=True)
try:
    status = bpy.ops.import_scene.gltf(filepath=path)
    if "FINISHED" not in status:
        result["errors"].append(f"import returned {sorted(status)}")
except Exception as exc:  # the importer reports failures as exceptions
    result["errors"].append("".join(traceback.format_exception_only(type(exc), exc)).strip())
scene = bpy.context.scene
result["frame_range"] = [scene.frame_start, scene.frame_end]
result["fps"] = scene.render.fps / scene.render.fps_base
for obj in bpy.data.objects:
    if obj.type == "ARMATURE":
        action = obj.animation_data.action if obj.animation_data else None
        result["armatures"][obj.name] = {
            "bones": len(obj.data.bones),
            "bone_names": [b.name for b in obj.data.bones],
            "action": action.name if action else None,
            "parent": obj.parent.name if obj.parent else None,
        }
for action in bpy.data.actions:
    result["actions"][action.name] = {"frame_range": list(action.frame_range),
                                      "fcurves": len(action.fcurves)}
result["meshes"] = sorted(o.name for o in bpy.data.objects if o.type == "MESH")
text = json.dumps(result)
if out_path:
    with open(out_path, "w", encoding="utf-8") as handle:
        handle.write(text)
print("MPMLC_RESULT " + text)
