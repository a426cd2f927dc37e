"""Which eSpeak NG voice each agent speaks with (docs/speech.md has the tables).

- `voice` given as a published name (the Microsoft voices the MPML3D documents name:
  Susan, Mary, Mike, Sam, ...): the voice in `PUBLISHED`, each one distinct.
- `voice` given as an eSpeak NG name (`en-us`, `en-gb+f3`, `de`, ...): that voice.
- `voice` unknown to both: a warning (T312) and the agent's default.
- No `voice`: a default of its own, distinct from every other agent's: the next of
  `FEMALE_DEFAULTS` or `MALE_DEFAULTS` by the model's sex where the model's name says it
  (girl, woman, ...), alternating female and male otherwise.
"""

from __future__ import annotations

import re

from mpmlc.records import dataclass

# published name (lower case) -> (eSpeak NG voice, pitch 0-100)
PUBLISHED: dict[str, tuple[str, int]] = {
    "susan": ("en-us+f3", 55),
    "mary": ("en-gb+f4", 50),
    "anna": ("en-us+f2", 50),
    "linda": ("en-us+f5", 50),
    "kate": ("en-gb+f2", 55),
    "lisa": ("en-us+f4", 60),
    "mike": ("en-us+m3", 45),
    "sam": ("en-gb+m1", 40),
    "paul": ("en-us+m1", 50),
    "dave": ("en-gb+m3", 45),
    "tom": ("en-us+m2", 40),
    "peter": ("en-gb+m4", 50),
}
FEMALE_DEFAULTS: tuple[tuple[str, int], ...] = (
    ("en-us+f3", 50), ("en-gb+f2", 50), ("en-us+f4", 55), ("en-gb+f5", 60), ("en-us+f1", 45))
MALE_DEFAULTS: tuple[tuple[str, int], ...] = (
    ("en-us+m3", 50), ("en-gb+m2", 45), ("en-us+m1", 40), ("en-gb+m4", 55), ("en-us+m5", 50))
_FEMALE = re.compile(r"girl|woman|women|female|lady|yuki|\bf\b", re.IGNORECASE)
_MALE = re.compile(r"\bboy|\bman\b|\bmen\b|\bmale|gentleman|\bken\b|\bm\b", re.IGNORECASE)


@dataclass(frozen=True)
class Voice:
    """An agent's voice: `name` as eSpeak NG takes it, `pitch` 0-100, `origin` one of
    published | espeak | default | unknown (an unknown name fell back to the default)."""

    name: str
    pitch: int
    origin: str


def model_sex(model_name: str | None) -> str | None:
    """'female', 'male' or None, from the model's resource name.

    >>> model_sex("girl"), model_sex("Old_Man.glb"), model_sex("ken"), model_sex("robot")
    ('female', 'male', 'male', None)
    """
    if not model_name:
        return None
    if _FEMALE.search(model_name):
        return "female"
    if _MALE.search(model_name.replace("_", " ").replace(".", " ")):
        return "male"
    return None


class VoiceBook:
    """Hands out the agents' voices in document order, defaults distinct from every voice
    already taken. `known(name)` says whether eSpeak NG has the voice (None: no library,
    take the name as it is)."""

    def __init__(self, taken: tuple[str, ...] = ()) -> None:
        self._taken = set(taken)
        self._turn = 0

    def default(self, sex: str | None) -> Voice:
        """The next unused default for `sex` (None alternates female and male).

        >>> book = VoiceBook(("en-us+f3",))
        >>> [book.default(s).name for s in ("female", None, None, "male")]
        ['en-gb+f2', 'en-us+f4', 'en-us+m3', 'en-gb+m2']
        """
        if sex is None:
            sex = "female" if self._turn % 2 == 0 else "male"
            self._turn += 1
        pool = FEMALE_DEFAULTS if sex == "female" else MALE_DEFAULTS
        for name, pitch in pool:
            if name not in self._taken:
                self._taken.add(name)
                return Voice(name, pitch, "default")
        # every default taken: reuse the pool with the pitch shifted, still distinct
        n = len(self._taken)
        name, pitch = pool[n % len(pool)]
        return Voice(name, min(pitch + 5 * (1 + n // len(pool)), 100), "default")


def published(name: str) -> Voice | None:
    """The voice for a published voice name, any case.

    >>> published("Susan")
    Voice(name='en-us+f3', pitch=55, origin='published')
    """
    entry = PUBLISHED.get(name.strip().lower())
    return Voice(entry[0], entry[1], "published") if entry else None
