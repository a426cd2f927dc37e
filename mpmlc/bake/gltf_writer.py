"""The glTF 2.0 writer: one builder per glTF concept, objects by reference, packed once.

Layout of a bake (one scene):

- per animated entity a root node named after the entity, placed by its ``position``
  (metres) and ``orientation`` (yaw degrees about +Y), holding the skeleton's joint nodes
  (rest translation and rotation, joint names as in the library) and, in ``extras``, the
  entity's public properties (password-like ones are never copied);
- per animated entity a skinned mesh node at the scene root (a skinned mesh ignores its
  node's transform, and the validator warns about one under a parent): the character's
  own mesh when its skeleton has one, else a figure of capsules along the bones;
- per static entity (a prop) an empty node at its place, with its metadata;
- one animation, ``presentation``: per entity a LINEAR rotation channel for every joint
  that leaves its rest rotation, and a translation channel for the root joint when it
  moves; float32 unit quaternions, sign-continuous; shared key-time accessors; per
  character with morph targets (lip sync, blinks: bake/mouth.py) a `weights` channel of
  its mesh node, every frame;
- the timeline (trace events) and captions in the scene's ``extras.mpmlc``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable
from dataclasses import replace
from typing import Any

import numpy as np
import pygltflib

from mpmlc.bake.avatar import (
    LIP_SYNC,
    expression_weights,
    proxy,
    root_in_parent,
    scene_roots,
)
from mpmlc.bake.evaluate import BakedTrack
from mpmlc.bake.figure import capsule_figure
from mpmlc.bake.gltf_pack import (
    Accessor,
    Animation,
    Channel,
    Material,
    Mesh,
    Node,
    Primitive,
    Scene,
    Skin,
)
from mpmlc.bake.keys import reduce_rotation_keys, reduce_translation_keys
from mpmlc.bake.mouth import (
    has_visemes,
    jaw_joint,
    jaw_rotations,
    morph_weights,
    morph_weights_channel,
)
from mpmlc.front.model import Entity
from mpmlc.library.types import MaterialData, Skeleton, SkinnedMesh
from mpmlc.motion import quat
from mpmlc.timeline.types import EntityTrack, Timeline
from mpmlc.vrm.avatar import VrmAvatar

_STILL = 1e-7  # radians / metres: a channel that never leaves rest by more is not written
_COARSE_STEP = 16  # frames between the first look at each joint's angle from rest


def entity_metadata(entity: Entity) -> dict[str, Any]:
    """What an entity tells a viewer: never a password-like property, never a full path."""
    meta: dict[str, Any] = {"entity": entity.name, "type": entity.type,
                            "position": list(entity.position), "orientation": entity.orientation,
                            "properties": entity.public_properties()}
    if entity.resource_path:
        meta["resourcePath"] = entity.resource_path
    if entity.voice:
        meta["voice"] = entity.voice
    if entity.state_parameters:
        meta["stateParameters"] = {p.name: {"min": p.min, "max": p.max, "default": p.default}
                                   for p in entity.state_parameters}
    return meta


def placement(entity: Entity) -> tuple[tuple[float, float, float] | None,
                                       tuple[float, float, float, float] | None]:
    """Root node translation and rotation (yaw about +Y); None where it is the identity.

    >>> from mpmlc.diagnostics import Span
    >>> placement(Entity("human", "a", Span("f"), position=(1.0, 0, 0), orientation=180.0))
    ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0, 6.123233995736766e-17))
    """
    t = tuple(float(v) for v in entity.position)
    half = math.radians(entity.orientation) / 2.0
    r = (0.0, math.sin(half), 0.0, math.cos(half))
    return (t if any(t) else None,  # type: ignore[return-value]
            r if abs(r[1]) > 0.0 else None)


def build_joints(skeleton: Skeleton) -> list[Node]:
    """Joint nodes in skeleton order, linked parent to child."""
    joints = [Node(name=name,
                   translation=tuple(float(v) for v in skeleton.rest_translations[j]),  # type: ignore[arg-type]
                   rotation=tuple(float(v) for v in quat.normalize(skeleton.rest_rotations[j])))  # type: ignore[arg-type]
              for j, name in enumerate(skeleton.names)]
    for j, parent in enumerate(np.asarray(skeleton.parents)):
        if parent >= 0:
            joints[int(parent)].children.append(joints[j])
    return joints


def build_material(material: MaterialData) -> Material:
    return Material(name=material.name,
                    base_color=tuple(float(c) for c in material.base_color),  # type: ignore[arg-type]
                    metallic=material.metallic, roughness=material.roughness,
                    emissive=material.emissive, double_sided=material.double_sided,
                    alpha_mode=material.alpha_mode, alpha_cutoff=material.alpha_cutoff)


def _unit_normals(mesh: SkinnedMesh) -> np.ndarray:
    """The mesh's normals made unit; missing (zero) ones from the area-weighted faces."""
    normals = np.asarray(mesh.normals, dtype=np.float64).copy()
    length = np.linalg.norm(normals, axis=-1)
    missing = length < 1e-12
    if missing.any():
        pos = np.asarray(mesh.positions, dtype=np.float64)
        tri = np.asarray(mesh.indices, dtype=np.int64).reshape(-1, 3)
        face = np.cross(pos[tri[:, 1]] - pos[tri[:, 0]], pos[tri[:, 2]] - pos[tri[:, 0]])
        acc = np.zeros_like(pos)
        for corner in range(3):
            np.add.at(acc, tri[:, corner], face)
        normals[missing] = acc[missing]
        length = np.linalg.norm(normals, axis=-1)
    ok = length > 1e-12
    normals[ok] /= length[ok, None]
    normals[~ok] = (0.0, 1.0, 0.0)
    return normals


def build_mesh(name: str, mesh: SkinnedMesh) -> Mesh:
    """Vertex data as glTF wants it: float32 unit normals, normalised weights."""
    normals = _unit_normals(mesh)
    weights = np.asarray(mesh.weights, dtype=np.float64)
    total = weights.sum(axis=-1, keepdims=True)
    weights = np.where(total > 0, weights / np.where(total > 0, total, 1.0), [1.0, 0, 0, 0])
    attributes = {
        "POSITION": Accessor(np.asarray(mesh.positions, dtype=np.float32), "VEC3",
                             pygltflib.ARRAY_BUFFER, bounds=True),
        "NORMAL": Accessor(normals.astype(np.float32), "VEC3", pygltflib.ARRAY_BUFFER),
        "JOINTS_0": Accessor(np.asarray(mesh.joints, dtype=np.uint16), "VEC4",
                             pygltflib.ARRAY_BUFFER),
        "WEIGHTS_0": Accessor(weights.astype(np.float32), "VEC4", pygltflib.ARRAY_BUFFER),
    }
    indices = np.asarray(mesh.indices, dtype=np.uint32)
    # the morph targets (lip sync, blinks: bake/mouth.py), shared by every primitive
    targets = [Accessor(np.ascontiguousarray(t), "VEC3", bounds=True, sparse=True)
               for t in mesh.morph_positions] if mesh.morph_positions is not None else []
    # one primitive per part of the model (each keeps its own material)
    return Mesh(name=name, attributes=attributes, primitives=[
        Primitive(Accessor(indices[p.first:p.first + p.count], "SCALAR",
                           pygltflib.ELEMENT_ARRAY_BUFFER), build_material(p.material))
        for p in mesh.primitives()], targets=targets,
        target_names=list(mesh.morph_names) if targets else [])


def build_skin(name: str, skeleton: Skeleton, joints: list[Node], mesh: SkinnedMesh) -> Skin:
    ibm = np.asarray(mesh.inverse_bind, dtype=np.float32).reshape(len(joints), 16)
    return Skin(name=name, joints=joints, inverse_bind=Accessor(ibm, "MAT4"),
                skeleton=joints[skeleton.root])


def body_mesh(baked: BakedTrack) -> SkinnedMesh:
    """The character's mesh: its skeleton's own (the entity's model, onto which the
    library was retargeted, or the library's skeleton file), else capsules."""
    skeleton = baked.skeleton
    return skeleton.mesh if skeleton.mesh is not None else capsule_figure(skeleton)


def lip_sync(track: EntityTrack) -> str | None:
    """How the track's character moves its mouth in its own file and in a .vrma: "morph"
    (a VRM avatar's aa, ih, ou, ee, oh expressions; another model's viseme targets),
    "jaw", or None (neither; the bake notes it, G506)."""
    skeleton = track.library.skeleton
    if skeleton.avatar is not None:  # its mouth is its expressions (bake/avatar.py)
        by_morphs = bool(skeleton.avatar.info.mouth())
    else:
        by_morphs = has_visemes(skeleton.mesh)
    if by_morphs:
        return "morph"
    return "jaw" if jaw_joint(skeleton) is not None else None


class _Times:
    """Key-time accessors shared between channels that keep the same keys."""

    def __init__(self, times: np.ndarray) -> None:
        self.times = times
        self._cache: dict[bytes, Accessor] = {}

    def get(self, keep: np.ndarray) -> Accessor:
        key = keep.astype(np.int64).tobytes()
        if key not in self._cache:
            self._cache[key] = Accessor(self.times[keep].astype(np.float32), "SCALAR",
                                        bounds=True)
        return self._cache[key]


def build_channels(baked: BakedTrack, joints: list[Node], times: _Times,
                   tolerance: float, rest: np.ndarray | None = None,
                   rest_root: np.ndarray | None = None) -> list[Channel]:
    """Rotation channels of the joints that move, and the root translation if it moves
    (from the skeleton's rest, or from `rest` (J, 4) and `rest_root` (3,) when given)."""
    skeleton = baked.skeleton
    rest = quat.normalize(skeleton.rest_rotations if rest is None else rest)
    rotations = baked.rotations
    # a joint that is its rest rotation bit for bit in every frame has angle 0 (q^-1 q
    # has an exactly zero vector part): only the others need the angle
    moving = np.zeros(rest.shape[0], dtype=bool)  # (J,)
    # every 16th frame first: a joint off its rest there is a candidate; only the others
    # are compared on every frame (the same test, frame by frame)
    off_rest = ~np.all(rotations[::_COARSE_STEP] == rest[None], axis=(0, 2))
    open_joints = np.flatnonzero(~off_rest)
    if open_joints.size:
        off_rest[open_joints] = ~np.all(np.take(rotations, open_joints, axis=1)
                                        == rest[open_joints][None], axis=(0, 2))
    candidates = np.flatnonzero(off_rest)
    if candidates.size:
        # the angle is computed per quaternion, so an angle above _STILL on every 16th
        # frame settles a joint as moving; only the joints it leaves open need all frames
        coarse = np.max(quat.angle_between(rest[candidates][None],
                                           rotations[::_COARSE_STEP, candidates]), axis=0)
        moving[candidates[coarse > _STILL]] = True
        undecided = candidates[~(coarse > _STILL)]
        if undecided.size:
            moving[undecided] = np.max(quat.angle_between(rest[undecided][None],
                                                          rotations[:, undecided]),
                                       axis=0) > _STILL
    channels = []
    all_keys = np.arange(baked.times.shape[0])
    moving_joints = np.flatnonzero(moving)
    if tolerance <= 0:
        # every key kept: the moving joints normalised in one call (normalize works per
        # quaternion, so the bits are those of one call per joint), then cast to float32
        # joint by joint (M, F, 4), so that each channel's data is a contiguous row
        normalised = quat.normalize(np.take(rotations, moving_joints, axis=1), in_place=True)
        every = np.empty((moving_joints.size, *normalised.shape[::2]), dtype=np.float32)
        np.copyto(every, normalised.transpose(1, 0, 2))
        del normalised
        every_times = times.get(all_keys)
    for c, j in enumerate(moving_joints):
        if tolerance > 0:
            curve = rotations[:, j]
            keep = reduce_rotation_keys(baked.times, curve, tolerance)
            data, key_times = quat.normalize(curve[keep]).astype(np.float32), times.get(keep)
        else:
            data, key_times = every[c], every_times
        channels.append(Channel(joints[j], "rotation", key_times, Accessor(data, "VEC4")))
    root = skeleton.root
    still = skeleton.rest_translations[root] if rest_root is None else rest_root
    offset = np.linalg.norm(baked.root_translation - still, axis=-1)
    if np.max(offset, initial=0.0) > _STILL:
        lever = max(float(skeleton.limb_lengths[root]), 0.05)
        keep = (reduce_translation_keys(baked.times, baked.root_translation, tolerance * lever)
                if tolerance > 0 else all_keys)
        channels.append(Channel(joints[root], "translation", times.get(keep),
                                Accessor(baked.root_translation[keep].astype(np.float32), "VEC3")))
    return channels


def timeline_extras(timeline: Timeline, fps: float, version: str) -> dict[str, Any]:
    from mpmlc.bake.captions import captions_json
    from mpmlc.bake.trace import trace_document

    return {"mpmlc": {**trace_document(timeline, fps, version),
                      "captions": captions_json(timeline)}}


def _placed(entity: Entity, avatar: VrmAvatar | None
            ) -> tuple[tuple[float, float, float] | None, tuple[float, float, float, float] | None]:
    """The entity's placement, turned half a turn about +Y for a VRM 0.x avatar (0.x
    faces -Z; every other body faces +Z)."""
    translation, rotation = placement(entity)
    if avatar is None or not avatar.info.faces_minus_z:
        return translation, rotation
    turn = quat.multiply(np.asarray(rotation or (0.0, 0.0, 0.0, 1.0)),
                         np.array([0.0, 1.0, 0.0, 0.0]))
    return translation, (float(turn[0]), float(turn[1]), float(turn[2]), float(turn[3]))


def _avatar_entity(timeline: Timeline, entry: BakedTrack, times: _Times, tolerance: float,
                   vrm_frame: bool) -> tuple[Node, list[Node], list[Channel]]:
    """A VRM avatar's entity node, the proxies of its skinned meshes (scene roots) and its
    channels, aimed at the avatar's own nodes (bake/avatar.py). In a .vrm
    (`vrm_frame`) the avatar stays where VRM puts it; in a glTF scene the entity's node
    places it, and turns a VRM 0.x avatar (which faces -Z) to face +Z like every body."""
    skeleton, entity = entry.skeleton, entry.track.entity
    avatar = skeleton.avatar
    assert avatar is not None
    joints = [proxy(n, name) for n, name in zip(avatar.joint_nodes, skeleton.names)]
    root = skeleton.root
    rotations, root_translation = root_in_parent(avatar, entry.rotations,
                                                 entry.root_translation, root)
    # channels wherever the pose leaves the file's own rest (its nodes keep that rest)
    rest = np.array(skeleton.bind, dtype=np.float64, copy=True)
    rest[root] = avatar.root_local[1]
    if lip_sync(entry.track) != "morph":  # lip sync by the jaw, where there is one
        rotations = jaw_rotations(timeline, entity.name, skeleton, entry.times, rotations)
    channels = build_channels(replace(entry, rotations=rotations,
                                      root_translation=root_translation),
                              joints, times, tolerance, rest, np.asarray(avatar.root_local[0]))
    weights = morph_weights(timeline, entity.name, LIP_SYNC, entry.times)
    every = times.get(np.arange(entry.times.shape[0]))
    for mesh_node, w in expression_weights(avatar, {n: weights[:, k] for k, n in
                                                    enumerate(LIP_SYNC)}).items():
        channels.append(morph_weights_channel(proxy(mesh_node), every, w))
    skinned, others = scene_roots(avatar)
    translation, rotation = (None, None) if vrm_frame else _placed(entity, avatar)
    node = Node(name=entity.name, translation=translation, rotation=rotation,
                children=[] if vrm_frame else [proxy(r) for r in others],
                extras={"mpmlc": entity_metadata(entity)})
    return node, [proxy(r) for r in (skinned + others if vrm_frame else skinned)], channels


def build_scene(timeline: Timeline, baked: Iterable[BakedTrack], fps: float, tolerance: float,
                version: str, vrm_frame: bool = False) -> Scene:
    """Every entity's nodes, meshes and skins, and the one animation. `baked` may be a
    generator (evaluate.iter_timeline): each track is dropped once its float32 channels
    are built, before the next one is evaluated. The first VRM avatar keeps its own file
    (`Scene.base`); `vrm_frame`: the output is that avatar's .vrm."""
    roots: list[Node] = []
    bodies: list[Node] = []
    channels: list[Channel] = []
    times: _Times | None = None
    base: VrmAvatar | None = None
    tracks = iter(baked)
    while (entry := next(tracks, None)) is not None:
        times = times or _Times(entry.times)
        entity = entry.track.entity
        if entry.skeleton.avatar is not None and base is None:
            base = entry.skeleton.avatar
            node, extra_roots, own = _avatar_entity(timeline, entry, times, tolerance,
                                                    vrm_frame)
            roots.append(node)
            bodies.extend(extra_roots)
            channels.extend(own)
            del entry
            continue
        joints = build_joints(entry.skeleton)
        translation, rotation = _placed(entity, entry.skeleton.avatar)
        roots.append(Node(name=entity.name, translation=translation, rotation=rotation,
                          children=[joints[entry.skeleton.root]],
                          extras={"mpmlc": entity_metadata(entity)}))
        mesh = body_mesh(entry)
        body = Node(name=f"{entity.name}_body", mesh=build_mesh(f"{entity.name}_body", mesh),
                    skin=build_skin(entity.name, entry.skeleton, joints, mesh))
        bodies.append(body)
        if not has_visemes(mesh):  # lip sync by the jaw, where there is one
            entry = replace(entry, rotations=jaw_rotations(
                timeline, entity.name, entry.skeleton, entry.times, entry.rotations))
        channels.extend(build_channels(entry, joints, times, tolerance))
        if mesh.morph_names and mesh.morph_positions is not None:
            weights = morph_weights(timeline, entity.name, mesh.morph_names, entry.times)
            channels.append(morph_weights_channel(body, times.get(
                np.arange(entry.times.shape[0])), weights))
        del entry  # its float64 poses go before the next track is evaluated
    for entity in timeline.static_entities:
        translation, rotation = placement(entity)
        roots.append(Node(name=entity.name, translation=translation, rotation=rotation,
                          extras={"mpmlc": entity_metadata(entity)}))
    return Scene(name="presentation", roots=roots + bodies,
                 animations=[Animation("presentation", channels)],
                 extras=timeline_extras(timeline, fps, version),
                 generator=f"mpmlc {version}", base=base)
