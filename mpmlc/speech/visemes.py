"""Lip sync: eSpeak NG's phonemes become mouth shapes (visemes) over time, and blinks.

`PHONEME_VISEME` maps eSpeak NG's phoneme names (its English set, docs/speech.md) to one
of `VISEMES` and a weight; a name not in the table is looked up without its length or
variant marks (`:`, `#`, digits), then by its first letter, else it is a slight `ih`.
Pauses (`_`, `_:`, `_!`) open no viseme.

Smoothing (coarticulation): each phoneme's viseme rises over `ATTACK` seconds that begin
before the phoneme (the mouth anticipates), holds, and falls over `RELEASE` seconds that
end after it; neighbours overlap and each viseme's curve is the maximum of its phonemes'
(so it never exceeds 1 and a viseme's peak lies inside one of its phonemes). A very short
phoneme rises and falls inside itself at a lower peak (it is not held), so the mouth
neither flickers nor lags. Weights are within [0, 1] and 0 outside the utterances.
"""

from __future__ import annotations

import re
import zlib
from collections.abc import Iterable

import numpy as np

VISEMES = ("aa", "ih", "ou", "ee", "oh", "closed")
BLINK = "blink"
ATTACK = 0.06  # seconds, of which ANTICIPATE before the phoneme begins
ANTICIPATE = 0.03
RELEASE = 0.08  # seconds, of which LINGER after the phoneme ends
LINGER = 0.05

# eSpeak NG phoneme name -> (viseme, weight)
PHONEME_VISEME: dict[str, tuple[str, float]] = {
    # open vowels and diphthongs that begin open
    "a": ("aa", 1.0), "aa": ("aa", 1.0), "A:": ("aa", 1.0), "A@": ("aa", 1.0),
    "a#": ("aa", 0.8), "aI": ("aa", 0.9), "aU": ("aa", 0.9), "a@": ("aa", 0.9),
    "V": ("aa", 0.8), "&": ("aa", 0.8),
    # mid and central vowels
    "I": ("ih", 0.7), "I2": ("ih", 0.6), "I#": ("ih", 0.6), "e": ("ih", 0.8),
    "E": ("ih", 0.8), "e@": ("ih", 0.8), "@": ("ih", 0.5), "@2": ("ih", 0.5),
    "@L": ("ih", 0.5), "3": ("ih", 0.6), "3:": ("ih", 0.7), "eI": ("ee", 0.8),
    # close front vowels, and the consonants said with spread lips and teeth together
    "i": ("ee", 0.8), "i:": ("ee", 0.9), "i@": ("ee", 0.8), "j": ("ee", 0.5),
    "s": ("ee", 0.4), "z": ("ee", 0.4), "S": ("ee", 0.5), "Z": ("ee", 0.5),
    "tS": ("ee", 0.5), "dZ": ("ee", 0.5), "t": ("ee", 0.3), "d": ("ee", 0.3),
    "n": ("ee", 0.3), "T": ("ee", 0.3), "D": ("ee", 0.3),
    # rounded
    "u": ("ou", 0.8), "u:": ("ou", 0.9), "U": ("ou", 0.7), "U@": ("ou", 0.8),
    "w": ("ou", 0.8), "r": ("ou", 0.4), "r-": ("ou", 0.4),
    "0": ("oh", 0.9), "O": ("oh", 0.9), "O:": ("oh", 1.0), "O@": ("oh", 0.9),
    "o": ("oh", 0.8), "oU": ("oh", 0.9), "OI": ("oh", 0.9), "o@": ("oh", 0.9),
    # lips together (and the lip-teeth fricatives, nearly so)
    "p": ("closed", 1.0), "b": ("closed", 1.0), "m": ("closed", 1.0),
    "f": ("closed", 0.6), "v": ("closed", 0.6),
    # back consonants: the jaw a little open
    "k": ("ih", 0.3), "g": ("ih", 0.3), "N": ("ih", 0.3), "h": ("ih", 0.4),
    "l": ("ih", 0.4), "x": ("ih", 0.3),
}
_MARKS = re.compile(r"[:#0-9;!'\",]+$")
_DEFAULT = ("ih", 0.3)


def viseme_of(phoneme: str) -> tuple[str, float] | None:
    """The viseme and weight of an eSpeak NG phoneme name; None for a pause.

    >>> viseme_of("aI"), viseme_of("b"), viseme_of("_:"), viseme_of("a#2")
    (('aa', 0.9), ('closed', 1.0), None, ('aa', 1.0))
    """
    if not phoneme or phoneme.startswith("_"):
        return None
    found = PHONEME_VISEME.get(phoneme)
    if found is None:
        base = _MARKS.sub("", phoneme)
        found = PHONEME_VISEME.get(base) or PHONEME_VISEME.get(base[:1]) or _DEFAULT
    return found


def viseme_weights(phonemes: Iterable[tuple[str, float, float]],
                   times: np.ndarray) -> np.ndarray:
    """`(F, len(VISEMES))` float64 weights at sorted `times` (F,) of phonemes given as
    (eSpeak NG name, start s, end s), presentation time. Vectorised over the (phoneme,
    frame) pairs that a phoneme's ramps touch.

    >>> w = viseme_weights([("b", 0.0, 0.1), ("a", 0.1, 0.4), ("_", 0.4, 1.0)],
    ...                    np.array([0.25, 0.9]))
    >>> w.round(2).tolist()
    [[1.0, 0.0, 0.0, 0.0, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0, 0.0, 0.0]]
    """
    times = np.asarray(times, dtype=np.float64)
    out = np.zeros((times.shape[0], len(VISEMES)), dtype=np.float64)
    column = {name: i for i, name in enumerate(VISEMES)}
    rows = []
    for name, first, last in phonemes:
        found = viseme_of(name)
        if found is not None and last > first:
            rows.append((first, last, found[1], column[found[0]]))
    if not rows:
        return out
    table = np.array(rows)  # (P, 4): start, end, weight, column
    start, end, weight = table[:, 0], table[:, 1], table[:, 2]
    col = table[:, 3].astype(np.int64)
    length = end - start
    rise0, fall1 = start - ANTICIPATE, end + LINGER
    rise1 = np.minimum(start + (ATTACK - ANTICIPATE), start + length / 2)
    fall0 = np.maximum(end - (RELEASE - LINGER), start + length / 2)
    # a phoneme shorter than its ramps peaks lower: the mouth does not reach each shape
    peak = weight * np.minimum(1.0, length / (ATTACK + RELEASE - ANTICIPATE - LINGER))
    a = np.searchsorted(times, rise0, side="left")
    b = np.searchsorted(times, fall1, side="left")
    count = b - a
    which = np.repeat(np.arange(len(rows)), count)  # the phoneme of each pair
    frame = np.arange(int(count.sum())) - np.repeat(np.cumsum(count) - count, count) \
        + np.repeat(a, count)
    t = times[frame]
    up = np.clip((t - rise0[which]) / np.maximum(rise1 - rise0, 1e-9)[which], 0.0, 1.0)
    down = np.clip((fall1[which] - t) / np.maximum(fall1 - fall0, 1e-9)[which], 0.0, 1.0)
    shape = np.minimum(up, down)
    np.maximum.at(out, (frame, col[which]), peak[which] * shape * shape * (3.0 - 2.0 * shape))
    return out


def blink_weights(times: np.ndarray, seed: str, duration: float) -> np.ndarray:
    """`(F,)` eyelid weights: a blink (0.08 s closing, 0.16 s opening) every 2 to 6 s,
    irregular but the same for the same `seed` (the entity's name) on every run.

    >>> w = blink_weights(np.linspace(0.0, 20.0, 2001), "yuki", 20.0)
    >>> 0.99 < float(w.max()) <= 1.0, float(w.min())
    (True, 0.0)
    """
    times = np.asarray(times, dtype=np.float64)
    rng = np.random.default_rng(zlib.crc32(seed.encode("utf-8")))
    out = np.zeros(times.shape, dtype=np.float64)
    at = float(rng.uniform(0.8, 3.0))
    while at < duration:
        close, open_ = at + 0.08, at + 0.24
        a, b = np.searchsorted(times, [at, open_])
        t = times[a:b]
        u = np.where(t < close, (t - at) / 0.08, (open_ - t) / 0.16)
        u = np.clip(u, 0.0, 1.0)
        out[a:b] = np.maximum(out[a:b], u * u * (3.0 - 2.0 * u))
        at = open_ + float(rng.uniform(1.8, 5.8))
    return out
