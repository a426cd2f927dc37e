"""The bake's audio track (`--audio FILE.wav`, by default `<output stem>.wav`).

`audio_track(timeline)` is the API (the browser preview plays it next to the GLB): the
mixed samples of every utterance, as long as the animation, or None when nothing was
synthesised (nobody speaks, or eSpeak NG is missing).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from mpmlc.speech.mixer import mix, wav_bytes
from mpmlc.timeline.types import Timeline

if TYPE_CHECKING:
    from mpmlc.bake.options import BakeOptions


def audio_track(timeline: Timeline) -> tuple[np.ndarray, int] | None:
    """(samples (N,) int16 mono, rate Hz) of the whole presentation, N = duration * rate
    rounded; None when no utterance has audio."""
    spoken = [u for u in timeline.utterances if u.audio is not None]
    if not spoken:
        return None
    rate = spoken[0].audio.rate if spoken[0].audio is not None else 22050
    parts = [(u.start, u.end, u.audio.samples, u.cut) for u in spoken if u.audio is not None]
    return mix(parts, timeline.duration, rate), rate


def audio_wav(timeline: Timeline) -> bytes | None:
    """The audio track as the bytes of a WAV file (16-bit PCM), or None."""
    track = audio_track(timeline)
    return None if track is None else wav_bytes(*track)


def audio_path(timeline: Timeline, options: BakeOptions) -> Path | None:
    """Where the bake writes the audio: `--audio`, else beside the glTF when the document
    speaks with sound; None with `--no-audio` or when there is nothing to hear."""
    if options.no_audio or not any(u.audio is not None for u in timeline.utterances):
        return None
    return options.audio if options.audio is not None else options.output.with_suffix(".wav")
