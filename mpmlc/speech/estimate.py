"""Estimated speech timing, when eSpeak NG is missing (language.md section 3).

- Words are the whitespace-separated tokens of the text.
- Speaking time is `N * 60 / speech_rate` seconds for `N` words; each word's share of it
  is proportional to its syllable estimate (`syllables`).
- A pause follows every word that ends in `,` (0.25 s) or in `.`, `!`, `?` (0.5 s),
  trailing quotes and brackets ignored. The pause after the last word counts too, so a
  speech that ends a sentence lasts its words plus 0.5 s (the caption covers it).
- `seconds=` given: every word and pause is scaled by the same factor so that the whole
  lasts exactly that long.
- An empty text lasts 0 s (or `seconds`), with no words.
"""

from __future__ import annotations

import re

from mpmlc.records import dataclass

COMMA_PAUSE = 0.25
STOP_PAUSE = 0.5
_VOWELS = re.compile(r"[aeiouy]+")
_TRAILING = "\"'”’)]}»"


def syllables(word: str) -> int:
    """A syllable estimate: groups of vowels, a silent final `e` dropped, at least 1.

    >>> [syllables(w) for w in ("box", "really", "presentation", "make", "table", "42")]
    [1, 2, 4, 1, 2, 1]
    """
    w = "".join(c for c in word.lower() if c.isalpha())
    count = len(_VOWELS.findall(w))
    if count > 1 and w.endswith("e") and not w.endswith(("le", "ee", "ye")):
        count -= 1
    return max(count, 1)


def pause_after(word: str) -> float:
    """The pause that follows a word, from its final punctuation.

    >>> pause_after("big,"), pause_after("done.\\""), pause_after("what")
    (0.25, 0.5, 0.0)
    """
    w = word.rstrip(_TRAILING)
    if w.endswith((".", "!", "?")):
        return STOP_PAUSE
    if w.endswith(","):
        return COMMA_PAUSE
    return 0.0


@dataclass(frozen=True)
class SpeechTiming:
    """Word timings relative to the start of the speech, seconds.

    words: the N tokens; starts/ends: N floats; duration: the whole, pauses included.
    """

    words: tuple[str, ...]
    starts: tuple[float, ...]
    ends: tuple[float, ...]
    duration: float

    def shifted(self, offset: float) -> SpeechTiming:
        return SpeechTiming(self.words, tuple(s + offset for s in self.starts),
                            tuple(e + offset for e in self.ends), self.duration)

    def word_start(self, index: int) -> float:
        """Start of word `index` (1-based); past the last word: the end of the speech."""
        if 1 <= index <= len(self.words):
            return self.starts[index - 1]
        return self.duration if index > len(self.words) else 0.0


def word_timings(text: str, rate_wpm: float = 150.0, seconds: float | None = None) -> SpeechTiming:
    """Times of every word of `text` at `rate_wpm` words per minute.

    >>> t = word_timings("This box is really big", 150.0)
    >>> [round(s, 6) for s in t.starts], round(t.duration, 6)
    ([0.0, 0.333333, 0.666667, 1.0, 1.666667], 2.0)
    >>> word_timings("Hi, there.", 60.0).ends
    (1.0, 2.25)
    """
    words = tuple(text.split())
    n = len(words)
    if n == 0:
        return SpeechTiming((), (), (), max(seconds or 0.0, 0.0))
    rate = rate_wpm if rate_wpm > 0 else 150.0
    syl = [syllables(w) for w in words]
    total_syl = float(sum(syl))
    speaking = n * 60.0 / rate
    durations = [speaking * s / total_syl for s in syl]
    pauses = [pause_after(w) for w in words]
    natural = speaking + sum(pauses)
    scale = 1.0
    if seconds is not None and natural > 0:
        scale = seconds / natural
    starts: list[float] = []
    ends: list[float] = []
    t = 0.0
    for d, p in zip(durations, pauses):
        starts.append(t * scale)
        t += d
        ends.append(t * scale)
        t += p
    duration = seconds if seconds is not None else t
    return SpeechTiming(words, tuple(starts), tuple(ends), float(duration))
