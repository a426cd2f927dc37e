"""An entity's model resource (its own .glb/.gltf) as a skinned mesh on the library's
skeleton, for libraries whose skeleton has no mesh of its own (BVH).

Read in the library stage with real diagnostics: a model that cannot be used is a
warning (S254), and bake draws capsules along the bones instead, as it always did.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.library.rest import inverse_bind_matrices
from mpmlc.library.types import Skeleton, SkinnedMesh


def load_model_mesh(path: Path, skeleton: Skeleton, sink: Sink,
                    span: Span) -> SkinnedMesh | None:
    """The skinned mesh of the model at `path`, rebound to `skeleton` by joint name;
    None, with an S254 warning at `span`, when it cannot be read, has no skinned mesh,
    or uses a joint the skeleton lacks."""
    from mpmlc.library.skeleton import read_skeleton

    name = path.name
    if path.suffix.lower() not in (".glb", ".gltf"):
        sink.warning(codes.MODEL_UNUSABLE, f"the model '{name}' is not a glTF (.glb, .gltf); "
                     "capsules are baked instead", span)
        return None
    local = Sink()
    model = read_skeleton(path, 1.0, local, Span(str(path)))
    if model is None or model.mesh is None:
        why = local.errors[0].message if local.errors else "it has no skinned mesh"
        sink.warning(codes.MODEL_UNUSABLE, f"the model '{name}' cannot be used: {why}; "
                     "capsules are baked instead", span)
        return None
    index = {joint: j for j, joint in enumerate(skeleton.names)}
    used = np.unique(np.asarray(model.mesh.joints)[np.asarray(model.mesh.weights) > 0])
    missing = [model.names[int(j)] for j in used if model.names[int(j)] not in index]
    if missing:
        sink.warning(codes.MODEL_UNUSABLE, f"the model '{name}' is skinned to joints the "
                     f"motion library's skeleton lacks ({', '.join(missing[:6])}); capsules "
                     "are baked instead", span,
                     hint="name the model's joints as the library's skeleton names them")
        return None
    remap = np.array([index.get(joint, 0) for joint in model.names], dtype=np.int64)
    inverse = inverse_bind_matrices(skeleton).copy()
    known = np.array([joint in index for joint in model.names])
    inverse[remap[known]] = np.asarray(model.mesh.inverse_bind)[known]
    mesh = model.mesh
    return SkinnedMesh(mesh.positions, mesh.normals,
                       remap[np.asarray(mesh.joints, dtype=np.int64)].astype(np.uint16),
                       mesh.weights, mesh.indices, inverse, mesh.base_color)
