"""Retargeting: a source skeleton's motion carried onto a target skeleton (numpy only).

Each paired bone (source joint ``i``, target joint ``j``, the same humanoid bone) keeps
its *world-space* rotation relative to its rest, expressed in the target's rest:

    T_w[j](t) = G * S_w[i](t) * S_w0[i]^-1 * G^-1 * A_j * T_w0[j]

- ``S_w``, ``T_w``: world (skeleton-space) rotations by forward kinematics; ``S_w0``,
  ``T_w0`` the bind (rest) world rotations;
- ``G``: the rotation between the two bodies' frames (up: hips to head; across: right to
  left upper arm), so a skeleton that faces another way still raises its arm forward;
  the motion is also turned back by ``H``, the heading (yaw about up) of the source's
  resting pose, so that a capture taken facing any way rests facing forward;
- ``A_j``: the shortest arc taking the target bone's rest direction (towards its
  humanoid child) onto the source bone's (through ``G``): this makes a T-pose target
  follow an A-pose source, whatever either's bone-local axes are. A bone without a
  humanoid child on both sides (a head, a hand without fingers) takes its parent's.

Target joints without a pair keep their rest rotation (local); so do unpaired source
joints vanish into their paired descendants' world rotations. The root translation's
offset from the source's rest (of the hips, in world space) is turned by ``G`` and
scaled by the ratio of leg lengths. Everything is vectorised over frames; the loop is
over joints (parents first), a few dozen per skeleton.
"""

from __future__ import annotations

import numpy as np

from mpmlc.motion import quat
from mpmlc.records import dataclass


def parents_first(parents: np.ndarray) -> np.ndarray:
    """Joint indices ordered so that every parent comes before its children.

    >>> parents_first(np.array([2, -1, 1])).tolist()
    [1, 2, 0]
    """
    parents = np.asarray(parents)
    order: list[int] = [int(j) for j in np.flatnonzero(parents < 0)]
    children: dict[int, list[int]] = {}
    for j, p in enumerate(parents.tolist()):
        children.setdefault(int(p), []).append(j)
    k = 0
    while k < len(order):
        order.extend(children.get(order[k], []))
        k += 1
    return np.array(order, dtype=np.int64)


def world_rotations(parents: np.ndarray, local: np.ndarray) -> np.ndarray:
    """World rotations ``(..., J, 4)`` from local ones ``(..., J, 4)``.

    >>> q = quat.from_euler([[0, 0, 90], [0, 0, 90]], "xyz")
    >>> np.round(world_rotations(np.array([-1, 0]), q)[1], 6).tolist()
    [0.0, 0.0, 1.0, 0.0]
    """
    out = np.empty_like(local)
    for j in parents_first(parents).tolist():
        p = int(parents[j])
        out[..., j, :] = local[..., j, :] if p < 0 else quat.multiply(out[..., p, :],
                                                                      local[..., j, :])
    return out


def world_positions(parents: np.ndarray, translations: np.ndarray,
                    world: np.ndarray) -> np.ndarray:
    """World positions ``(J, 3)`` from rest translations and world rotations ``(J, 4)``."""
    pos = np.zeros(translations.shape)
    for j in parents_first(parents).tolist():
        p = int(parents[j])
        pos[j] = translations[j] if p < 0 else pos[p] + quat.rotate(world[p], translations[j])
    return pos


def shortest_arc(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Rotations ``(..., 4)`` taking unit vectors ``a`` onto ``b`` by the smallest angle.

    >>> np.round(shortest_arc(np.array([1.0, 0, 0]), np.array([0, 1.0, 0])), 6).tolist()
    [0.0, 0.0, 0.707107, 0.707107]
    """
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    w = 1.0 + np.sum(a * b, axis=-1, keepdims=True)
    q = np.concatenate([np.cross(a, b), w], axis=-1)
    opposite = w[..., 0] < 1e-9  # half a turn about any axis across a
    if np.any(opposite):
        across = np.cross(a, [1.0, 0.0, 0.0])
        small = np.linalg.norm(across, axis=-1) < 1e-6
        across = np.where(small[..., None], np.cross(a, [0.0, 1.0, 0.0]), across)
        q = np.where(opposite[..., None], np.concatenate(
            [across / np.linalg.norm(across, axis=-1, keepdims=True),
             np.zeros((*a.shape[:-1], 1))], axis=-1), q)
    return quat.normalize(q)


def _unit(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v)
    return v / n if n > 1e-9 else np.zeros_like(v)


class DegenerateBody(ValueError):
    """Hips, head and upper arms that do not span a frame (they coincide or line up)."""


def body_frame(up: np.ndarray, across: np.ndarray) -> np.ndarray:
    """The body's frame as a rotation (4,): columns across (x), up (y), forward (z);
    DegenerateBody when `up` is zero or `across` (nearly) parallel to it."""
    up_length = float(np.linalg.norm(up))
    across_length = float(np.linalg.norm(across))
    if not (np.isfinite(up_length) and np.isfinite(across_length)) or up_length < 1e-9 \
            or across_length < 1e-9:
        raise DegenerateBody("the hips, head and upper arms do not span a body frame")
    y = up / up_length
    side = across - np.dot(across, y) * y
    if np.linalg.norm(side) < 0.05 * across_length:  # within 3 degrees of the spine
        raise DegenerateBody("the upper arms lie along the line from the hips to the head")
    x = side / np.linalg.norm(side)
    return quat.from_matrix(np.stack([x, y, np.cross(x, y)], axis=-1))


@dataclass(frozen=True)
class Skel:
    """What retargeting needs of one skeleton: parents (J,), rest translations (J, 3),
    bind (rest) local rotations (J, 4), and its humanoid bones: name -> joint."""

    parents: np.ndarray
    translations: np.ndarray
    rotations: np.ndarray
    bones: dict[str, int]


@dataclass(frozen=True)
class RetargetPlan:
    """Everything constant of one (source, target) pair, computed once.

    pairs (M, 2) source and target joint; frame_turn G (4,); after (M, 4) the constant
    ``S_w0^-1 G^-1 A T_w0`` per pair; target parents and rest rotations; the source
    chain from its root to its hips; the scale of the hips' offset.
    """

    pairs: np.ndarray
    frame_turn: np.ndarray
    after: np.ndarray
    source_parents: np.ndarray
    source_translations: np.ndarray
    source_chain: np.ndarray
    target_parents: np.ndarray
    target_rest: np.ndarray
    target_root: int
    target_root_translation: np.ndarray
    hips_reference: np.ndarray
    scale: float

    def rotations(self, source_local: np.ndarray) -> np.ndarray:
        """Target local rotations ``(F, Jt, 4)`` for source local ones ``(F, Js, 4)``."""
        frames = source_local.shape[0]
        src_world = world_rotations(self.source_parents, source_local)
        g = np.broadcast_to(self.frame_turn, (frames, 4))
        paired = {int(j): k for k, j in enumerate(self.pairs[:, 1].tolist())}
        world = np.empty((frames, self.target_parents.shape[0], 4))
        local = np.empty_like(world)
        for j in parents_first(self.target_parents).tolist():
            p = int(self.target_parents[j])
            k = paired.get(j)
            if k is None:  # no counterpart: keeps its rest rotation
                local[:, j] = self.target_rest[j]
                world[:, j] = local[:, j] if p < 0 else quat.multiply(world[:, p], local[:, j])
                continue
            world[:, j] = quat.multiply(quat.multiply(g, src_world[:, int(self.pairs[k, 0])]),
                                        self.after[k])
            local[:, j] = world[:, j] if p < 0 else quat.multiply(quat.inverse(world[:, p]),
                                                                  world[:, j])
        return quat.make_continuous(quat.normalize(local), axis=0)

    def root_translation(self, source_local: np.ndarray, source_root: np.ndarray) -> np.ndarray:
        """The target root's translation ``(F, 3)``: the source hips' world offset from
        their rest, turned by G and scaled, added to the target root's rest."""
        hips = hips_positions(self.source_chain, self.source_translations, source_local,
                              source_root)
        offset = quat.rotate(np.broadcast_to(self.frame_turn, (*hips.shape[:-1], 4)),
                             hips - self.hips_reference)
        return self.target_root_translation + self.scale * offset


def hips_positions(chain: np.ndarray, translations: np.ndarray, local: np.ndarray,
                   root: np.ndarray) -> np.ndarray:
    """World positions ``(F, 3)`` of the last joint of `chain` (root first), from local
    rotations ``(F, J, 4)`` and the root's translation ``(F, 3)``."""
    hips = np.array(root, dtype=np.float64)
    world = quat.identity((local.shape[0],))
    for a, b in zip(chain[:-1].tolist(), chain[1:].tolist()):
        world = quat.multiply(world, local[:, a])
        hips = hips + quat.rotate(world, translations[b])
    return hips


_AIM = {  # a humanoid bone's direction: towards the first of these mapped on both sides
    "hips": ("spine", "chest", "upperChest", "neck", "head"),
    "spine": ("chest", "upperChest", "neck", "head"), "chest": ("upperChest", "neck", "head"),
    "upperChest": ("neck", "head"), "neck": ("head",),
}
for _side in ("left", "right"):
    for _a, _b in (("Shoulder", "UpperArm"), ("UpperArm", "LowerArm"), ("LowerArm", "Hand"),
                   ("UpperLeg", "LowerLeg"), ("LowerLeg", "Foot"), ("Foot", "Toes")):
        _AIM[_side + _a] = (_side + _b,)
    _AIM[_side + "Hand"] = (_side + "MiddleProximal", _side + "IndexProximal",
                            _side + "RingProximal")
    for _f in ("Thumb", "Index", "Middle", "Ring", "Little"):
        _AIM[_side + _f + "Proximal"] = (_side + _f + "Intermediate",)
        _AIM[_side + _f + "Intermediate"] = (_side + _f + "Distal",)


def _leg_length(bones: dict[str, int], pos: np.ndarray) -> float | None:
    legs = []
    for side in ("left", "right"):
        chain = [bones.get(side + b) for b in ("UpperLeg", "LowerLeg", "Foot")]
        if all(c is not None for c in chain):
            a, b, c = (pos[int(i)] for i in chain)  # type: ignore[arg-type]
            legs.append(float(np.linalg.norm(b - a) + np.linalg.norm(c - b)))
    return float(np.mean(legs)) if legs else None


def plan_retarget(source: Skel, target: Skel, source_rest: np.ndarray,
                  source_rest_root: np.ndarray) -> RetargetPlan:
    """The plan for carrying motion of `source` onto `target` (both need hips, head and
    both upper arms mapped). `source_rest` (Js, 4) and `source_rest_root` (3,) are the
    source's resting pose, the reference of the root translation."""
    s_world = world_rotations(source.parents, source.rotations)
    t_world = world_rotations(target.parents, target.rotations)
    s_pos = world_positions(source.parents, source.translations, s_world)
    t_pos = world_positions(target.parents, target.translations, t_world)

    def frame(bones: dict[str, int], pos: np.ndarray) -> np.ndarray:
        return body_frame(pos[bones["head"]] - pos[bones["hips"]],
                          pos[bones["leftUpperArm"]] - pos[bones["rightUpperArm"]])

    source_frame = frame(source.bones, s_pos)
    g = quat.multiply(frame(target.bones, t_pos), quat.inverse(source_frame))
    heading = _heading(source, s_world, source_frame, source_rest)
    names = [b for b in source.bones if b in target.bones]
    names.sort(key=lambda b: int(target.bones[b]))
    align: dict[str, np.ndarray] = {}
    for name in sorted(names, key=lambda b: _depth(target.parents, target.bones[b])):
        aim = next((c for c in _AIM.get(name, ()) if c in source.bones and c in target.bones),
                   None)
        if aim is None:
            align[name] = _parent_alignment(name, target, align)
            continue
        d_s = _unit(s_pos[source.bones[aim]] - s_pos[source.bones[name]])
        d_t = _unit(t_pos[target.bones[aim]] - t_pos[target.bones[name]])
        align[name] = shortest_arc(d_t, quat.rotate(g, d_s))
    pairs = np.array([[source.bones[b], target.bones[b]] for b in names], dtype=np.int64)
    after = np.array([quat.multiply(quat.multiply(quat.inverse(s_world[source.bones[b]]),
                                                  quat.inverse(g)),
                                    quat.multiply(align[b], t_world[target.bones[b]]))
                      for b in names])
    s_leg, t_leg = _leg_length(source.bones, s_pos), _leg_length(target.bones, t_pos)
    if s_leg and t_leg:
        scale = t_leg / s_leg
    else:  # no legs on one side: the torsos' ratio
        scale = (float(np.linalg.norm(t_pos[target.bones["head"]] - t_pos[target.bones["hips"]]))
                 / max(float(np.linalg.norm(s_pos[source.bones["head"]]
                                            - s_pos[source.bones["hips"]])), 1e-9))
    chain = _chain(source.parents, source.bones["hips"])
    reference = hips_positions(chain, source.translations,
                               np.asarray(source_rest, dtype=np.float64)[None],
                               np.asarray(source_rest_root, dtype=np.float64)[None])[0]
    t_root = int(np.flatnonzero(np.asarray(target.parents) < 0)[0])
    # the motion is turned by the rest pose's heading too (G H^-1): the body faces
    # forward when it rests, wherever the actor faced in the capture
    turn = quat.multiply(g, quat.inverse(heading))
    return RetargetPlan(pairs, turn, after.reshape(-1, 4), np.asarray(source.parents),
                        np.asarray(source.translations), chain, np.asarray(target.parents),
                        np.asarray(target.rotations), t_root,
                        np.asarray(target.translations[t_root], dtype=np.float64),
                        reference, scale)


def _heading(source: Skel, bind_world: np.ndarray, source_frame: np.ndarray,
             source_rest: np.ndarray) -> np.ndarray:
    """H: the turn about the body's up axis from the source's bind pose to its resting
    pose (the yaw of the hips; identity when the body rests as it was built)."""
    hips = source.bones["hips"]
    rest_world = world_rotations(source.parents, np.asarray(source_rest, dtype=np.float64))
    turned = quat.multiply(rest_world[hips], quat.inverse(bind_world[hips]))
    up = quat.rotate(source_frame, np.array([0.0, 1.0, 0.0]))
    forward = quat.rotate(source_frame, np.array([0.0, 0.0, 1.0]))
    seen = quat.rotate(turned, forward)
    seen = seen - np.dot(seen, up) * up
    if np.linalg.norm(seen) < 1e-6:  # lying face down or up: no heading to take
        return quat.identity()
    seen = _unit(seen)
    angle = np.arctan2(np.dot(np.cross(forward, seen), up), np.dot(forward, seen))
    return np.concatenate([up * np.sin(angle / 2.0), [np.cos(angle / 2.0)]])


def _depth(parents: np.ndarray, j: int) -> int:
    d = 0
    while int(parents[j]) >= 0:
        j = int(parents[j])
        d += 1
    return d


def _parent_alignment(name: str, target: Skel, align: dict[str, np.ndarray]) -> np.ndarray:
    """The alignment of the nearest aligned ancestor (by the target's joints)."""
    by_joint = {target.bones[b]: b for b in align}
    j = int(target.parents[target.bones[name]])
    while j >= 0:
        if j in by_joint:
            return align[by_joint[j]]
        j = int(target.parents[j])
    return quat.identity()


def _chain(parents: np.ndarray, joint: int) -> np.ndarray:
    """The joints from the root down to `joint`, root first."""
    chain = [joint]
    while int(parents[chain[-1]]) >= 0:
        chain.append(int(parents[chain[-1]]))
    return np.array(chain[::-1], dtype=np.int64)
