"""Lip sync and blinks in the bake: morph-target weights per frame, or a jaw rotation.

A character whose mesh has morph targets named after the visemes (`aa`, `ih`, `ou`,
`ee`, `oh`, `closed`; mpmlc/speech/visemes.py) gets their weights from its utterances'
phonemes, and `blink` (when it has one) irregular deterministic blinks. One without such
targets but with a jaw joint gets the jaw opened by the open visemes. One with neither
gets no lip sync (note G506, `bake_timeline`).
"""

from __future__ import annotations

import re

import numpy as np

from mpmlc.bake.gltf_pack import Accessor, Channel, Node
from mpmlc.library.types import Skeleton, SkinnedMesh
from mpmlc.motion import quat
from mpmlc.speech.visemes import BLINK, VISEMES, blink_weights, viseme_weights
from mpmlc.timeline.types import Timeline

_JAW = re.compile(r"jaw", re.IGNORECASE)
JAW_OPEN = 0.3  # radians about the jaw's local x axis at a fully open viseme
# how far each viseme opens the jaw (closed keeps it shut)
JAW_SHARE = {"aa": 1.0, "oh": 0.8, "ou": 0.4, "ih": 0.5, "ee": 0.3, "closed": 0.0}


def phonemes(timeline: Timeline, entity: str) -> list[tuple[str, float, float]]:
    """(eSpeak NG phoneme, start, end) in presentation seconds of everything `entity`
    said; a phoneme ends where the next begins, and nothing goes past a cut."""
    out: list[tuple[str, float, float]] = []
    for spoken in timeline.utterances:
        audio = spoken.audio
        if spoken.entity != entity or audio is None:
            continue
        starts = [spoken.start + p.sample / audio.rate for p in audio.phonemes]
        ends = [*starts[1:], spoken.start + audio.duration]
        for p, start, end in zip(audio.phonemes, starts, ends):
            end = min(end, spoken.end)
            if start < end:
                out.append((p.name, start, end))
    return out


def has_visemes(mesh: SkinnedMesh | None) -> bool:
    return mesh is not None and any(name in VISEMES for name in mesh.morph_names)


def jaw_joint(skeleton: Skeleton) -> int | None:
    """The index of the first joint named like a jaw, or None."""
    return next((j for j, name in enumerate(skeleton.names) if _JAW.search(name)), None)


def morph_weights(timeline: Timeline, entity: str, names: tuple[str, ...],
                  times: np.ndarray) -> np.ndarray:
    """`(F, T)` float64 weights of the targets `names` at `times` (F,): the visemes from
    the entity's phonemes, `blink` from its blinks, any other target 0."""
    visemes = viseme_weights(phonemes(timeline, entity), times)
    out = np.zeros((times.shape[0], len(names)), dtype=np.float64)
    for k, name in enumerate(names):
        if name in VISEMES:
            out[:, k] = visemes[:, VISEMES.index(name)]
        elif name == BLINK:
            out[:, k] = blink_weights(times, entity, timeline.duration)
    return out


def morph_weights_channel(node: Node, times: Accessor, weights: np.ndarray) -> Channel:
    """The glTF `weights` channel of the mesh `node`: `weights` (F, T), one row per key
    time of `times` (glTF stores the F x T values flat, frame by frame)."""
    data = np.clip(weights, 0.0, 1.0).astype(np.float32).reshape(-1)
    return Channel(node, "weights", times, Accessor(data, "SCALAR"))


def jaw_rotations(timeline: Timeline, entity: str, skeleton: Skeleton, times: np.ndarray,
                  rotations: np.ndarray) -> np.ndarray:
    """`rotations` (F, J, 4) with the jaw joint opened by the open visemes (a copy), or
    `rotations` itself when the skeleton has no jaw or the entity says nothing."""
    jaw = jaw_joint(skeleton)
    said = phonemes(timeline, entity)
    if jaw is None or not said:
        return rotations
    visemes = viseme_weights(said, times)
    share = np.array([JAW_SHARE[v] for v in VISEMES])
    angle = JAW_OPEN * np.max(visemes * share[None, :], axis=1)  # (F,)
    half = 0.5 * angle
    opening = np.stack([np.sin(half), np.zeros_like(half), np.zeros_like(half), np.cos(half)],
                       axis=-1)
    out = np.array(rotations, copy=True)
    out[:, jaw] = quat.normalize(quat.multiply(rotations[:, jaw], opening))
    return out
