"""A loaded motion library: the skeleton and every sample's footage as numpy arrays.

Conventions (motion.md): seconds, metres, quaternions (x, y, z, w) in the parent's frame,
float64. Footage is resampled on reading so that every sample track has all J joints of
the skeleton (joints a footage does not animate keep their rest rotation).
"""

from __future__ import annotations

from dataclasses import field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from mpmlc.library.decl import LibraryDecl, MotionDecl, SampleDecl
from mpmlc.library.humanoid import HumanoidMap
from mpmlc.motion.blend import SampleTrack
from mpmlc.motion.shepard import shepard_weights
from mpmlc.motion.timewarp import blended_boundaries
from mpmlc.records import dataclass

if TYPE_CHECKING:  # annotations only: a run from the cache reads no footage, no VRM
    from mpmlc.library.footage import Footage
    from mpmlc.vrm.avatar import VrmAvatar


@dataclass(frozen=True)
class MaterialData:
    """A glTF material's factors, copied into the bake (textures are not carried)."""

    name: str
    base_color: tuple[float, float, float, float] = (0.8, 0.6, 0.5, 1.0)
    metallic: float = 0.0
    roughness: float = 0.8
    emissive: tuple[float, float, float] = (0.0, 0.0, 0.0)
    double_sided: bool = False
    alpha_mode: str = "OPAQUE"
    alpha_cutoff: float | None = None


@dataclass(frozen=True)
class MeshPart:
    """One primitive of a mesh: ``indices[first:first + count]`` with its material."""

    first: int
    count: int
    material: MaterialData


@dataclass(frozen=True, eq=False)
class SkinnedMesh:
    """A mesh bound to the skeleton, ready to copy into the baked glTF.

    positions/normals (V, 3) float32, joints (V, 4) uint16 (skeleton joint indices),
    weights (V, 4) float32, indices (I,) uint32, inverse_bind (J, 4, 4) float32
    column-major as glTF stores them; parts: the primitives, each with its material, in
    the order of the model file (empty: one primitive of `base_color`, for the capsule
    figure and synthetic meshes); morph targets (position deltas) for lip sync and blinks.
    """

    positions: np.ndarray
    normals: np.ndarray
    joints: np.ndarray
    weights: np.ndarray
    indices: np.ndarray
    inverse_bind: np.ndarray
    base_color: tuple[float, float, float, float] = (0.8, 0.6, 0.5, 1.0)
    parts: tuple[MeshPart, ...] = ()
    # morph targets: their names (mesh extras targetNames) and position deltas
    # (T, V, 3) float32; none when the mesh has no targets
    morph_names: tuple[str, ...] = ()
    morph_positions: np.ndarray | None = None

    def primitives(self) -> tuple[MeshPart, ...]:
        return self.parts or (MeshPart(0, int(self.indices.shape[0]),
                                       MaterialData("body", self.base_color)),)


@dataclass(frozen=True, eq=False)
class Skeleton:
    """A joint tree. parents[j] < j is not required; parents[root] == -1.

    names: J joint names; parents (J,) int64; rest_translations (J, 3);
    rest_rotations (J, 4) xyzw, where the body rests between gestures; limb_lengths (J,)
    metres (motion.md section 1); bind_rotations (J, 4): the pose the file's skeleton is
    built in (what retargeting compares), when a declared rest pose or a retargeted one
    differs from it (None: the same as rest_rotations); humanoid: which joint plays each
    humanoid bone, once known; avatar: the VRM file's own content when the skeleton is a
    VRM avatar's (the bake keeps it and adds the animation).
    """

    names: tuple[str, ...]
    parents: np.ndarray
    rest_translations: np.ndarray
    rest_rotations: np.ndarray
    limb_lengths: np.ndarray
    mesh: SkinnedMesh | None = None
    source: Path | None = None
    bind_rotations: np.ndarray | None = None
    humanoid: HumanoidMap | None = None
    avatar: VrmAvatar | None = None

    @property
    def bind(self) -> np.ndarray:
        return self.rest_rotations if self.bind_rotations is None else self.bind_rotations

    def index(self, name: str) -> int:
        return self.names.index(name)

    @property
    def root(self) -> int:
        return int(np.flatnonzero(self.parents < 0)[0])


@dataclass(frozen=True, eq=False)
class MotionData:
    """One motion (verb) with its samples as arrays, ready for the motion core.

    positions (K, D) sample positions; lo/hi/default (D,) adverb ranges;
    boundaries (K, n+1) phase times per sample; vital/hold (n,) bool;
    tracks: K SampleTrack (times (F,), rotations (F, J, 4), translations (F, 3)).
    """

    decl: MotionDecl
    positions: np.ndarray
    lo: np.ndarray
    hi: np.ndarray
    default: np.ndarray
    boundaries: np.ndarray
    vital: np.ndarray
    hold: np.ndarray
    tracks: tuple[SampleTrack, ...]

    @property
    def name(self) -> str:
        return self.decl.name

    @property
    def phase_count(self) -> int:
        return int(self.boundaries.shape[1] - 1)

    def weights(self, values: np.ndarray) -> np.ndarray:
        """The samples' Shepard weights (Q, K) at adverb values `values (Q, D)`
        (motion.md section 2)."""
        return shepard_weights(self.positions, values, self.lo, self.hi)

    def blended_boundaries(self, values: np.ndarray) -> np.ndarray:
        """The phase boundaries (Q, n+1) the samples blend to at `values (Q, D)`: the
        Shepard weights, then the weighted sum of the samples' boundaries (summed row by
        row: a matrix product sums one row in another order than many, and the timeline
        asks at one time and over grid steps alike)."""
        return blended_boundaries(self.weights(values), self.boundaries)


@dataclass(frozen=True)
class Library:
    """A loaded library: its declaration, skeleton and motions by name."""

    decl: LibraryDecl
    skeleton: Skeleton
    motions: dict[str, MotionData]

    @property
    def transition_rate(self) -> float:
        return self.decl.transition_rate


def motion_data(motion: MotionDecl, tracks: dict[tuple[str, str], SampleTrack]) -> MotionData:
    """A motion's arrays: its declaration's numbers and its samples' tracks, by (motion,
    sample) name (a fresh load's, or the cache's)."""
    dims = len(motion.adverbs)
    return MotionData(
        decl=motion,
        positions=np.array([s.position for s in motion.samples],
                           dtype=np.float64).reshape(len(motion.samples), dims),
        lo=np.array([a.min for a in motion.adverbs], dtype=np.float64),
        hi=np.array([a.max for a in motion.adverbs], dtype=np.float64),
        default=np.array([a.default for a in motion.adverbs], dtype=np.float64),
        boundaries=np.array([s.boundaries for s in motion.samples], dtype=np.float64),
        vital=np.array([p.vital for p in motion.phases], dtype=bool),
        hold=np.array([p.hold for p in motion.phases], dtype=bool),
        tracks=tuple(tracks[(motion.name, s.name)] for s in motion.samples))


@dataclass
class LoadedLibrary:
    """Everything read from a library, good or bad, for lint and for load."""

    decl: LibraryDecl
    skeleton: Skeleton | None
    footage: dict[tuple[str, str], Footage | None] = field(default_factory=dict)
    tracks: dict[tuple[str, str], SampleTrack] = field(default_factory=dict)

    def samples(self, motion: MotionDecl) -> list[tuple[SampleDecl, SampleTrack | None,
                                                       Footage | None]]:
        return [(s, self.tracks.get((motion.name, s.name)),
                 self.footage.get((motion.name, s.name))) for s in motion.samples]
