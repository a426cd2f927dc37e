"""What a VRM file says about its avatar, as plain values (no numpy: `validate` reads it).

`VrmInfo` is the file's humanoid (canonical bone name -> glTF node), its expressions with
their morph-target binds, and its look-at settings, the same for VRM 1.0 (`VRMC_vrm`) and
VRM 0.x (`VRM`: weights 0-100 become 0-1, binds by mesh become binds by node, the 0.x
preset names become 1.0's). `VrmAvatar` adds what the bake needs to keep the avatar's own
content: the file's glTF JSON and binary chunk, untouched, and which node each joint of
the body's skeleton is.
"""

from __future__ import annotations

from dataclasses import field
from typing import Any

from mpmlc.records import dataclass

# VRM 1.0's preset expressions (0.x presets are renamed to these on reading)
PRESETS: tuple[str, ...] = (
    "happy", "angry", "sad", "relaxed", "surprised", "aa", "ih", "ou", "ee", "oh", "blink",
    "blinkLeft", "blinkRight", "lookUp", "lookDown", "lookLeft", "lookRight", "neutral")
MOUTH: tuple[str, ...] = ("aa", "ih", "ou", "ee", "oh")


@dataclass(frozen=True)
class MorphBind:
    """One morph target an expression moves: `node` (has the mesh), target `index`,
    `weight` 0-1 at full expression."""

    node: int
    index: int
    weight: float


@dataclass(frozen=True)
class Expression:
    name: str  # a preset's 1.0 name, or the custom name
    preset: bool
    binds: tuple[MorphBind, ...]
    is_binary: bool = False


@dataclass(frozen=True)
class LookAt:
    """Eye gaze settings: type "bone" (the eye bones) or "expression" (lookUp, ...),
    the offset of the gaze origin from the head, and the range maps (name ->
    (input max degrees, output scale))."""

    type: str
    offset_from_head: tuple[float, float, float]
    range_maps: dict[str, tuple[float, float]] = field(default_factory=dict)


@dataclass(frozen=True)
class VrmInfo:
    version: str  # "1.0" or "0.x"
    spec_version: str  # as the file writes it
    bones: dict[str, int]  # canonical humanoid bone -> glTF node
    expressions: dict[str, Expression]
    look_at: LookAt | None
    extension: str  # "VRMC_vrm" or "VRM"

    @property
    def faces_minus_z(self) -> bool:
        """VRM 0.x avatars face -Z; 1.0 ones face +Z like glTF."""
        return self.version == "0.x"

    def mouth(self) -> tuple[str, ...]:
        """The lip-sync presets this avatar binds to morph targets."""
        return tuple(n for n in MOUTH if n in self.expressions and self.expressions[n].binds)


@dataclass(frozen=True)
class VrmAvatar:
    """A VRM model as the bake keeps it: `document` (the glTF JSON, never changed) and
    `blob` (its binary chunk); `joint_nodes[j]`: the node of skeleton joint j; the root
    joint's parent chain transform in the file (translation, rotation xyzw), which the
    bake takes off again to write the root's channels in its parent's frame, and the
    root's own local rest transform there."""

    info: VrmInfo
    document: dict[str, Any]
    blob: bytes
    joint_nodes: tuple[int, ...]
    root_parent: tuple[tuple[float, float, float], tuple[float, float, float, float]]
    root_local: tuple[tuple[float, float, float], tuple[float, float, float, float]]
    source_name: str

    def morph_counts(self) -> dict[int, int]:
        """Nodes with a mesh that has morph targets -> the number of targets."""
        meshes = self.document.get("meshes", [])
        out: dict[int, int] = {}
        for n, node in enumerate(self.document.get("nodes", [])):
            m = node.get("mesh")
            if isinstance(m, int) and 0 <= m < len(meshes):
                prims = meshes[m].get("primitives") or [{}]
                count = len(prims[0].get("targets") or [])
                if count:
                    out[n] = count
        return out
