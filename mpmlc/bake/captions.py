"""``--captions``: WebVTT of what the agents say (``speak``) and type (``write``).

A speak cue lasts as long as its speech; a ``write`` takes no time on the timeline, so its
cue stays on screen for `WRITE_SECONDS`. Each cue names its speaker with a ``<v>`` tag.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from mpmlc.timeline.types import Caption, Timeline

WRITE_SECONDS = 3.0


def timestamp(seconds: float) -> str:
    """WebVTT time ``hh:mm:ss.ttt``.

    >>> timestamp(3725.5)
    '01:02:05.500'
    """
    millis = round(max(seconds, 0.0) * 1000.0)
    h, rest = divmod(millis, 3_600_000)
    m, rest = divmod(rest, 60_000)
    s, ms = divmod(rest, 1000)
    return f"{h:02d}:{m:02d}:{s:02d}.{ms:03d}"


def _escape(text: str) -> str:
    """Cue text may not hold '&', '<' or '-->'; line breaks become spaces.

    >>> _escape("a < b --> c & d")
    'a &lt; b --&gt; c &amp; d'
    """
    text = " ".join(text.split())
    return text.replace("&", "&amp;").replace("<", "&lt;").replace(">", "&gt;")


def _end(caption: Caption) -> float:
    if caption.kind == "write" or caption.end <= caption.start:
        return max(caption.end, caption.start + WRITE_SECONDS)
    return caption.end


def _ordered(timeline: Timeline) -> list[Caption]:
    return sorted(timeline.captions, key=lambda c: (c.start, c.end, c.entity, c.text))


def captions_json(timeline: Timeline) -> list[dict[str, Any]]:
    """The captions for the glTF extras."""
    return [{"start": round(c.start, 6), "end": round(c.end, 6), "entity": c.entity,
             "kind": c.kind, "text": c.text} for c in _ordered(timeline)]


def webvtt(timeline: Timeline, secrets: Iterable[str] = ()) -> bytes:
    """The caption file's bytes (UTF-8, LF line ends); secrets masked (diagnostics/core.py)."""
    from mpmlc.diagnostics.core import mask

    lines = ["WEBVTT", ""]
    for i, c in enumerate(_ordered(timeline), start=1):
        lines += [str(i), f"{timestamp(c.start)} --> {timestamp(_end(c))}",
                  f"<v {_escape(mask(c.entity, secrets))}>{_escape(mask(c.text, secrets))}",
                  ""]
    return "\n".join(lines).encode("utf-8")
