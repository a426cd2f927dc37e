"""VRM Animation 1.0 out: one agent's bake as a `.vrma` (a GLB with VRMC_vrm_animation).

What the file holds (VRMC_vrm_animation-1.0, and what three-vrm-animation reads):

- a node per humanoid bone of the agent's character (VRM 1.0 names), linked as VRM's
  humanoid hierarchy links them (`bones.PARENT`), at rest in the T-pose (`bones.t_pose`
  of the pose the character's file is built in) facing +Z at the origin;
  `extensions.VRMC_vrm_animation.humanoid.humanBones` names them. A player turns each
  bone's rotation `q(t)` into a normalized one,
  `W0_parent * q(t) * W0_bone^-1` with the rest world rotations `W0` of this file, so the
  channels hold world rotations of the bake relative to the humanoid parent: the bone
  then points, on any T-posed VRM, where the baked bone points (the rest offset of the
  character from a T-pose is part of the motion);
- a rotation channel for every bone that leaves its rest, and the hips' translation in
  the presentation's world (the entity's position and orientation included; a player
  scales it by the ratio of the avatar's hips height to the file's rest hips height);
- a node per expression whose translation x is the weight (y and z stay 0): the
  presets `aa`, `ih`, `ou`, `ee`, `oh` (lip sync from the phonemes, mpmlc/bake/mouth.py)
  and `blink`, and the custom `closed` (mpmlc's closed-mouth viseme);
- no lookAt: the timeline has no gaze target to follow (docs/characters.md).

Every frame of the bake is a key (LINEAR, float32), the times those of the glTF bake.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pygltflib

from mpmlc.bake.evaluate import BakedTrack
from mpmlc.bake.gltf_pack import Accessor, Animation, Channel, Node, Scene, pack
from mpmlc.bake.gltf_writer import lip_sync, placement
from mpmlc.bake.mouth import jaw_rotations, morph_weights
from mpmlc.library.humanoid import HumanoidMap, guess_map, vrm1_name
from mpmlc.library.types import Skeleton
from mpmlc.motion import quat
from mpmlc.motion.retarget import world_positions, world_rotations
from mpmlc.speech.visemes import BLINK, VISEMES
from mpmlc.timeline.types import Timeline
from mpmlc.vrm.bones import BONES_V1, present_parent, t_pose

EXTENSION = "VRMC_vrm_animation"
PRESETS = ("aa", "ih", "ou", "ee", "oh", "blink", "happy", "angry", "sad", "relaxed",
           "surprised", "lookUp", "lookDown", "lookLeft", "lookRight", "blinkLeft",
           "blinkRight", "neutral")
EXPRESSIONS = (*VISEMES, BLINK)  # what the bake knows how to move
_STILL = 1e-7  # radians: a bone that never leaves its rest by more gets no channel


def humanoid_of(skeleton: Skeleton) -> HumanoidMap:
    """The character's humanoid map: the one the library stage found, else a guess."""
    return skeleton.humanoid or guess_map(skeleton.names)


def _placement(baked: BakedTrack) -> tuple[np.ndarray, np.ndarray]:
    translation, rotation = placement(baked.track.entity)
    return (np.asarray(translation or (0.0, 0.0, 0.0), dtype=np.float64),
            np.asarray(rotation or (0.0, 0.0, 0.0, 1.0), dtype=np.float64))


def _hips_positions(baked: BakedTrack, world: np.ndarray, hips: int) -> np.ndarray:
    """`(F, 3)` skeleton-space positions of joint `hips` (forward kinematics down the
    chain from the root, vectorised over frames)."""
    skeleton = baked.skeleton
    parents = np.asarray(skeleton.parents)
    chain = [hips]
    while parents[chain[-1]] >= 0:
        chain.append(int(parents[chain[-1]]))
    chain.reverse()
    pos = np.asarray(baked.root_translation, dtype=np.float64)
    for parent, joint in itertools.pairwise(chain):
        pos = pos + quat.rotate(world[:, parent], skeleton.rest_translations[joint][None])
    return pos


def _rest_pose(baked: BakedTrack, bones: dict[str, int]
               ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    skeleton = baked.skeleton
    parents = np.asarray(skeleton.parents)
    # the pose the character's file is built in (a T-pose already, for a VRM-ready
    # model) rather than where it rests between gestures: either would do, as long as
    # the channels are world rotations of the same skeleton, but the closer the start is
    # to a T-pose the less the generic T-pose has to guess (the twist of a hand)
    rest = world_rotations(parents, quat.normalize(skeleton.bind))
    pos = world_positions(parents, np.asarray(skeleton.rest_translations), rest)
    return t_pose({b: rest[j] for b, j in bones.items()}, {b: pos[j] for b, j in bones.items()})


def build_vrma(timeline: Timeline, baked: BakedTrack, version: str) -> Scene:
    """The `.vrma` of one baked agent, as glTF objects to `pack` (its extension JSON in
    the scene's ``extras["vrma"]``, node names for indices: `vrma_document` resolves)."""
    entity = baked.track.entity
    humanoid = humanoid_of(baked.skeleton)
    bones = {vrm1_name(b): j for b, j in humanoid.bones.items() if vrm1_name(b) in BONES_V1}
    rest_world, rest_pos = _rest_pose(baked, bones)
    rotations = baked.rotations
    if lip_sync(baked.track) != "morph":  # the jaw opens as in the glTF bake
        rotations = jaw_rotations(timeline, entity.name, baked.skeleton, baked.times, rotations)
    world = world_rotations(np.asarray(baked.skeleton.parents), rotations)  # (F, J, 4)
    offset, turn = _placement(baked)
    times = Accessor(baked.times.astype(np.float32), "SCALAR", bounds=True)

    nodes: dict[str, Node] = {}
    channels: list[Channel] = []
    for bone in BONES_V1:
        if bone not in bones:
            continue
        parent = present_parent(bone, bones)
        if parent is None:
            rest = rest_world[bone]
            local = quat.multiply(turn[None], world[:, bones[bone]])
            translation = rest_pos[bone]
        else:
            back = quat.inverse(rest_world[parent])
            rest = quat.multiply(back, rest_world[bone])
            local = quat.multiply(quat.inverse(world[:, bones[parent]]), world[:, bones[bone]])
            translation = quat.rotate(back, rest_pos[bone] - rest_pos[parent])
        rest = quat.normalize(rest)
        node = Node(name=bone, translation=tuple(float(v) for v in translation),  # type: ignore[arg-type]
                    rotation=tuple(float(v) for v in rest))  # type: ignore[arg-type]
        nodes[bone] = node
        if parent is not None:
            nodes[parent].children.append(node)
        local = quat.make_continuous(quat.normalize(local), axis=0)
        if np.max(quat.angle_between(rest[None], local), initial=0.0) > _STILL:
            channels.append(Channel(node, "rotation", times,
                                    Accessor(local.astype(np.float32), "VEC4")))
        if parent is None:
            hips = _hips_positions(baked, world, bones[bone])
            moved = quat.rotate(turn[None], hips) + offset[None]
            channels.append(Channel(node, "translation", times,
                                    Accessor(moved.astype(np.float32), "VEC3")))

    weights = np.clip(morph_weights(timeline, entity.name, EXPRESSIONS, baked.times), 0.0, 1.0)
    expression_nodes = []
    for k, name in enumerate(EXPRESSIONS):
        node = Node(name=f"expression_{name}")
        expression_nodes.append(node)
        moved = np.zeros((baked.times.shape[0], 3), dtype=np.float32)
        moved[:, 0] = weights[:, k]
        channels.append(Channel(node, "translation", times, Accessor(moved, "VEC3")))
    return Scene(name=entity.name, roots=[nodes["hips"], *expression_nodes],
                 animations=[Animation(entity.name, channels)],
                 extras={"mpmlc": {"entity": entity.name, "fps": _fps(baked.times)}},
                 generator=f"mpmlc {version}")


def _fps(times: np.ndarray) -> float | None:
    return round(1.0 / float(times[1] - times[0]), 6) if times.shape[0] > 1 else None


def vrma_document(scene: Scene) -> tuple[pygltflib.GLTF2, bytes]:
    """`pack` the scene and add VRMC_vrm_animation: humanoid bones and expressions by
    node index."""
    gltf, blob = pack(scene)
    index = {node.name: i for i, node in enumerate(gltf.nodes)}
    assert len(index) == len(gltf.nodes), "vrma node names must be unique"  # a bug
    human = {name: {"node": i} for name, i in index.items() if name in BONES_V1}
    preset: dict[str, Any] = {}
    custom: dict[str, Any] = {}
    for name, i in index.items():
        if name.startswith("expression_"):
            expression = name.removeprefix("expression_")
            (preset if expression in PRESETS else custom)[expression] = {"node": i}
    extension: dict[str, Any] = {"specVersion": "1.0", "humanoid": {"humanBones": human}}
    if preset or custom:
        extension["expressions"] = {k: v for k, v in (("preset", preset), ("custom", custom))
                                    if v}
    gltf.extensionsUsed = [EXTENSION]
    gltf.extensions = {EXTENSION: extension}
    return gltf, blob
