"""`validate` checks an entity's model as a body: its bone map and its humanoid bones.

Without numpy or pygltflib: the joint names come from the glTF JSON (the first skin's
joints) and a BVH skeleton's hierarchy lines; a .vrm's humanoid is checked by
`mpmlc.vrm.read` (S26x). A model the entity names must map the
required humanoid bones (its sidecar `<stem>.bones.xml`, LP004 for its mistakes, over
the guess; S254 otherwise), unless it rigs the library's own skeleton (the same joint
names), which plays by name. The bake checks the same again with the whole model.
"""

from __future__ import annotations

import json
import struct
from collections.abc import Mapping
from pathlib import Path

from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.front.model import Document, Entity
from mpmlc.library.decl import LibraryDecl

_LIMIT = 64 * 1024 * 1024  # bytes of glTF JSON read for the joint names


def gltf_joint_names(path: Path) -> list[str] | None:
    """The first skin's joint names of a .glb/.gltf, or None when they cannot be read."""
    try:
        with open(path, "rb") as f:
            head = f.read(20)
            if head[:4] == b"glTF":
                length = struct.unpack_from("<I", head, 12)[0]
                if length > _LIMIT:
                    return None
                data = f.read(length)
            else:
                data = head + f.read(_LIMIT)
        doc = json.loads(data.decode("utf-8-sig"))
        nodes = doc["nodes"]
        return [str(nodes[j].get("name") or f"node_{j}") for j in doc["skins"][0]["joints"]]
    except (OSError, ValueError, KeyError, IndexError, TypeError, AttributeError,
            struct.error, RecursionError):
        return None


def _bvh_joint_names(path: Path) -> list[str] | None:
    try:
        with open(path, encoding="utf-8", errors="replace") as f:
            names = []
            for line in f:
                words = line.split()
                if words[:1] in (["ROOT"], ["JOINT"]) and len(words) > 1:
                    names.append(words[1])
                elif words[:1] == ["MOTION"]:
                    break
            return names
    except OSError:
        return None


def _check_vrm(model: Path, span: Span, sink: Sink) -> None:
    """A .vrm's humanoid is the file's (S26x), and a bone map beside it is checked
    against the joints of its skeleton, the hips and below (LP004)."""
    from mpmlc.library.bonemap import explicit_bones, read_sidecar, sidecar_path
    from mpmlc.vrm.read import hips_tree, read_vrm_file

    found = read_vrm_file(model, sink, span)
    sidecar = sidecar_path(model)
    if found is None or not sidecar.is_file():
        return
    decl = read_sidecar(sidecar, sink)
    if decl is not None:
        _, names = hips_tree(found[0], found[2].bones["hips"])
        explicit_bones(names, decl, sink, f"the model {model.name}")


def check_model(entity: Entity, library: LibraryDecl | None, sink: Sink) -> None:
    """S254 / LP004 for an entity's named model that cannot be a body (see above)."""
    from mpmlc.library.bonemap import humanoid_map, read_sidecar, sidecar_path

    model = entity.model_path
    if model is not None and model.suffix.lower() == ".vrm":
        _check_vrm(model, next((r.span for r in entity.resources if r.type == "model"),
                               entity.span), sink)
        return
    if model is None or model.suffix.lower() not in (".glb", ".gltf"):
        return
    # every return before the bone map is silent, so the model's joints are read only
    # when its file is not the library's skeleton (the bundled girl's is)
    skeleton = None
    if library is not None:
        try:  # the library's own skeleton file, only inside its folder (as its loader)
            folder = library.path.parent.resolve()
            skeleton = (folder / library.skeleton).resolve()
            if not skeleton.is_relative_to(folder) or not skeleton.is_file():
                return  # the library's errors are its loader's to report
            if skeleton == model.resolve():
                return
        except (OSError, RuntimeError):
            return
    names = gltf_joint_names(model)
    if names is None:
        return  # unreadable: the bake says exactly why (S254)
    if skeleton is not None:
        theirs = (_bvh_joint_names(skeleton) if skeleton.suffix.lower() == ".bvh"
                  else gltf_joint_names(skeleton))
        if theirs is not None and theirs == names:
            return
    sidecar = sidecar_path(model)
    decl = read_sidecar(sidecar, sink) if sidecar.is_file() else None
    if sidecar.is_file() and decl is None:
        return
    humanoid_map(names, decl, sink, entity.span, f"the model {model.name}",
                 f"write a bone map {sidecar.name} beside the model (docs/characters.md)",
                 code=codes.BONE_MAP if decl is not None else codes.MODEL_UNUSABLE)


def check_models(document: Document, libraries: Mapping[str, LibraryDecl | None],
                 sink: Sink) -> None:
    """Every human entity that names its model (resourcePath or a model Resource)."""
    for entity in document.entities:
        named = entity.resource_path is not None or any(r.type == "model"
                                                        for r in entity.resources)
        if entity.animated and named:
            check_model(entity, libraries.get(entity.name), sink)
