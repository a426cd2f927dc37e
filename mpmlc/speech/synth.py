"""Speech for one bake: each agent's voice, each utterance's audio and word times.

`Speech.for_document(document, sink, library)` loads eSpeak NG (espeak.py) and picks
every speaking agent's voice (voices.py). `Speech.say(entity, text, seconds)` returns an
`Utterance`: its word timing (a `SpeechTiming`, relative to its start) and its audio.
Word `wN` onsets are the synthesiser's word events; the utterance lasts as long as its
audio. With `seconds=` the text is spoken at the rate that fits (within eSpeak NG's
80-450 wpm) and the audio is cut or padded to exactly that long.

Without the library every utterance falls back to `word_timings` (the estimate of
mpmlc.speech.estimate) and has no audio; one warning (T311) says so. The synthesis is
cached per (voice, rate, pitch, text) for the whole bake, across scheduler passes.
"""

from __future__ import annotations

import re
from typing import TYPE_CHECKING

from mpmlc.diagnostics import Sink, codes
from mpmlc.front.model import Document, Entity
from mpmlc.records import dataclass
from mpmlc.speech import DEFAULT_LIBRARY, MAX_RATE, MIN_RATE
from mpmlc.speech.estimate import SpeechTiming, word_timings

if TYPE_CHECKING:  # the worker (a subprocess) only when somebody speaks through eSpeak,
    # the voices only when somebody speaks at all
    from mpmlc.speech.voices import Voice, VoiceBook
    from mpmlc.speech.worker import Synthesis, Synthesizer

_TOKEN = re.compile(r"\S+")
INSTALL_HINT = ("install eSpeak NG's library (Debian/Ubuntu: apt-get install libespeak-ng1, "
                "or the espeak-ng package; macOS: brew install espeak-ng)")


@dataclass(frozen=True)
class Utterance:
    """One `speak`, relative to its own start: its words' times and, when synthesised,
    its audio (None when estimated)."""

    timing: SpeechTiming
    audio: Synthesis | None


@dataclass(frozen=True)
class AgentVoice:
    """What the trace says of an agent's voice."""

    entity: str
    voice: Voice
    rate: int  # words per minute, as the synthesiser takes it


def token_timing(text: str, synthesis: Synthesis) -> SpeechTiming:
    """Word times from the synthesiser's events: a token's onset is the earliest word
    event that begins inside it (a token eSpeak reads as two words, `42`, has two); a
    token without one (a lone dash) begins where the next one does. eSpeak NG 1.51 adds a
    word event at some clause ends that points at the space after the clause: it lies in
    no token and is ignored. A word ends at the first pause phoneme after its onset, else
    where the next word begins."""
    rate = float(synthesis.rate)
    total = len(synthesis.samples)
    spans = [(m.start(), m.end(), m.group()) for m in _TOKEN.finditer(text)]
    onsets: list[int | None] = [None] * len(spans)
    k = 0
    for event in synthesis.words:
        at = event.position - 1  # eSpeak counts characters from 1
        while k < len(spans) and spans[k][1] <= at:
            k += 1
        if k < len(spans) and spans[k][0] <= at:
            onsets[k] = event.sample if onsets[k] is None else min(onsets[k] or 0, event.sample)
    filled: list[int] = []
    following = total
    for onset in reversed(onsets):
        following = onset if onset is not None else following
        filled.append(following)
    filled.reverse()
    pauses = [p.sample for p in synthesis.phonemes if p.name.startswith("_")]
    ends: list[int] = []
    for i, onset in enumerate(filled):
        nxt = filled[i + 1] if i + 1 < len(filled) else total
        end = next((p for p in pauses if onset < p <= nxt), nxt)
        ends.append(max(end, onset))
    return SpeechTiming(tuple(s[2] for s in spans), tuple(s / rate for s in filled),
                        tuple(e / rate for e in ends), total / rate)


def _fit(synthesis: Synthesis, seconds: float) -> Synthesis:
    """The audio cut (its last 10 ms faded) or padded with silence to `seconds`."""
    import numpy as np

    from mpmlc.speech.worker import Synthesis

    count = round(seconds * synthesis.rate)
    samples = synthesis.samples[:count].astype(np.float64)
    if len(synthesis.samples) > count:
        fade = min(len(samples), int(0.01 * synthesis.rate))
        if fade:
            samples[-fade:] *= np.linspace(1.0, 0.0, fade)
    out = np.zeros(count, dtype=np.int16)
    out[:len(samples)] = np.round(samples).astype(np.int16)
    out.flags.writeable = False
    return Synthesis(out, synthesis.rate, synthesis.words, synthesis.phonemes)


class Speech:
    """The synthesiser of one bake (or the estimate, `engine is None`)."""

    def __init__(self, engine: Synthesizer | None, voices: dict[str, AgentVoice]) -> None:
        self.engine = engine
        self.voices = voices
        self._cache: dict[tuple[str, int, int, str], Synthesis] = {}
        self.failures = 0  # texts the worker did not answer (it crashed): estimated

    @property
    def label(self) -> str:
        """The synthesiser for the trace: `eSpeak NG 1.51`, or `estimate`."""
        return f"eSpeak NG {self.engine.version}" if self.engine is not None else "estimate"

    @staticmethod
    def for_document(document: Document, sink: Sink,
                     library: str | None = DEFAULT_LIBRARY) -> Speech:
        """Load the library and pick the speaking agents' voices. `library` None: estimate
        on purpose (no warning); a library that cannot be loaded: estimate, T311."""
        speakers = _speakers(document)
        if not speakers:
            return Speech(None, {})
        from mpmlc.speech.voices import Voice, VoiceBook, published

        engine = None
        if library and speakers:
            from mpmlc.speech.worker import Synthesizer

            engine = Synthesizer.start(library)
        if speakers and library and engine is None:
            sink.warning(codes.NO_SYNTHESISER, f"eSpeak NG ({library or 'none'}) cannot be "
                         "loaded: speech timing is estimated and the bake has no audio",
                         hint=INSTALL_HINT)
        taken = tuple((published(e.voice) or Voice(e.voice.strip(), 50, "")).name
                      for e in speakers if e.voice)
        book = VoiceBook(taken)
        voices: dict[str, AgentVoice] = {}
        for entity in speakers:
            voice = _choose(entity, engine, book, sink)
            rate = round(min(max(entity.speech_rate, MIN_RATE), MAX_RATE))
            voices[entity.name] = AgentVoice(entity.name, voice, rate)
        return Speech(engine, voices)

    def say(self, entity: str, text: str, seconds: float | None,
            rate_wpm: float = 150.0) -> Utterance:
        """The utterance of `text` by `entity`, `seconds` long when given."""
        if seconds is not None and not seconds >= 0:  # negative or NaN: the rate decides
            seconds = None
        agent = self.voices.get(entity)
        if self.engine is None or agent is None or not text.split():
            return Utterance(word_timings(text, rate_wpm, seconds), None)
        audio = self._synth(agent.voice, agent.rate, text)
        if audio is None:
            return Utterance(word_timings(text, rate_wpm, seconds), None)
        if seconds is not None:
            if audio.duration > 0 and seconds > 0:
                fitted = round(min(max(agent.rate * audio.duration / seconds, MIN_RATE),
                                       MAX_RATE))
                audio = self._synth(agent.voice, fitted, text) or audio
            audio = _fit(audio, seconds)
        return Utterance(token_timing(text, audio), audio)

    def close(self) -> None:
        """Stop the worker (the utterances keep their audio)."""
        if self.engine is not None:
            self.engine.close()

    def _synth(self, voice: Voice, rate: int, text: str) -> Synthesis | None:
        from mpmlc.speech.worker import SynthesisFailed

        assert self.engine is not None
        key = (voice.name, rate, voice.pitch, text)
        if key not in self._cache:
            try:
                found = self.engine.synthesize(text, voice.name, rate, voice.pitch)
            except SynthesisFailed:
                self.failures += 1
                found = None
            if found is None:
                return None
            self._cache[key] = found
        return self._cache[key]


def _speakers(document: Document) -> list[Entity]:
    """The entities that receive a `speak`, in document order."""
    names = {a.call.receiver for t in document.tasks for a in t.actions
             if a.call is not None and a.call.verb == "speak"}
    return [e for e in document.entities if e.name in names]


def _model_name(entity: Entity) -> str | None:
    model = next((r.value for r in entity.resources if r.type == "model"), None)
    return model or entity.resource_path or (entity.model_path.name if entity.model_path
                                             else None)


def _choose(entity: Entity, engine: Synthesizer | None, book: VoiceBook, sink: Sink) -> Voice:
    from mpmlc.speech.voices import Voice, model_sex, published

    if entity.voice:
        chosen = published(entity.voice)
        if chosen is not None:
            resolved = engine.resolve(chosen.name) if engine is not None else chosen.name
            return Voice(resolved or chosen.name, chosen.pitch, chosen.origin)
        resolved = engine.resolve(entity.voice.strip()) if engine is not None else None
        if resolved is not None:
            return Voice(resolved, 50, "espeak")
        if engine is not None:
            fallback = book.default(model_sex(_model_name(entity)))
            prop = next((p for p in entity.properties if p.name == "voice"), None)
            sink.warning(codes.UNKNOWN_VOICE, f"'{entity.voice}' is neither an eSpeak NG voice "
                         f"nor a published voice name; {entity.name} speaks with {fallback.name}",
                         prop.span if prop is not None else entity.span,
                         hint="published names: " + ", ".join(
                             n.capitalize() for n in sorted(_published_names()))
                         + "; or an eSpeak NG voice such as en-us, en-gb+f3, de")
            return Voice(fallback.name, fallback.pitch, "unknown")
        return Voice(entity.voice.strip(), 50, "espeak")
    voice = book.default(model_sex(_model_name(entity)))
    if engine is not None:
        voice = Voice(engine.resolve(voice.name) or voice.name, voice.pitch, voice.origin)
    return voice


def _published_names() -> list[str]:
    from mpmlc.speech.voices import PUBLISHED

    return list(PUBLISHED)
