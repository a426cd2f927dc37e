"""The presentation's audio track: every utterance's samples at its times, one WAV.

An utterance cut by an interruption stops at the cut: its last `FADE` seconds before it
are faded out with a raised cosine, so the track has no click and is silent from the cut
until the next utterance. Overlapping voices add (clipped to 16 bits). The track is
exactly as long as the animation. The same utterances give the same bytes.
"""

from __future__ import annotations

import io
import wave
from collections.abc import Iterable

import numpy as np

FADE = 0.01  # seconds (the issue allows 20 ms)


def fade_out(samples: np.ndarray, count: int) -> np.ndarray:
    """`samples` (N,) float64 with its last `count` samples faded to 0 (raised cosine).

    >>> fade_out(np.ones(6), 4).round(3).tolist()
    [1.0, 1.0, 0.854, 0.5, 0.146, 0.0]
    """
    out = np.array(samples, dtype=np.float64)
    count = min(count, len(out))
    if count > 0:
        ramp = 0.5 * (1.0 + np.cos(np.pi * np.arange(1, count + 1) / count))
        out[len(out) - count:] *= ramp
    return out


def mix(parts: Iterable[tuple[float, float, np.ndarray, bool]], duration: float,
        rate: int) -> np.ndarray:
    """The track `(round(duration * rate),) int16` of `parts`: (start s, end s, samples
    (N,) int16, cut). A part plays from `start` and is cut at `end` when `cut` (faded)
    or when the track ends.

    >>> mix([(0.0, 1.0, np.full(4, 1000, np.int16), False)], 1.0, 6).tolist()
    [1000, 1000, 1000, 1000, 0, 0]
    """
    total = round(max(duration, 0.0) * rate)
    # int32 holds the sum of many int16 voices; a float64 track of 10 minutes would be
    # 100 MB and its clipped and rounded copies as much again
    track = np.zeros(total, dtype=np.int32)
    fade = round(FADE * rate)
    for start, end, samples, cut in parts:
        first = round(start * rate)
        if first >= total:
            continue
        keep = len(samples)
        if cut:
            keep = min(keep, max(round(end * rate) - first, 0))
        keep = min(keep, total - first)
        if keep <= 0:
            continue
        piece = samples[:keep]
        if keep < len(samples):
            piece = np.round(fade_out(piece, fade)).astype(np.int32)
        track[first:first + keep] += piece
    np.clip(track, -32768, 32767, out=track)
    return track.astype(np.int16)


def wav_bytes(samples: np.ndarray, rate: int) -> bytes:
    """A 16-bit mono PCM WAV file of `samples` (N,) int16."""
    buffer = io.BytesIO()
    with wave.open(buffer, "wb") as out:
        out.setnchannels(1)
        out.setsampwidth(2)
        out.setframerate(rate)
        out.writeframes(np.asarray(samples, dtype="<i2").tobytes())
    return buffer.getvalue()
