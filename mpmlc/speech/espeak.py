"""A ctypes binding to the eSpeak NG C library (`libespeak-ng.so.1`, speak_lib.h).

The library runs in AUDIO_OUTPUT_SYNCHRONOUS mode: `espeak_Synth` returns when the text
is spoken, having called our synth callback with every buffer of 16-bit samples and,
with them, the events (word starts, phonemes, clause ends) and their sample positions.
No command line is parsed. The library keeps global state (one voice, one callback), so
one `Engine` per process is shared, behind a lock; and its wave generator carries state
from one text to the next (the same text comes out a few samples longer or shorter,
even after espeak_Terminate), so the bake runs it in a worker process of its own
(worker.py): the same document then makes the same calls from a fresh start, and the
same bytes. Imports the standard library only, and the speech package for its constants
(the worker starts fast).
"""

from __future__ import annotations

import ctypes
import threading

from mpmlc.records import dataclass
from mpmlc.speech import DEFAULT_LIBRARY, MAX_RATE, MIN_RATE

# speak_lib.h: espeak_AUDIO_OUTPUT, espeak_EVENT_TYPE, espeak_PARAMETER, option bits
_AUDIO_OUTPUT_SYNCHRONOUS = 2
_INITIALIZE_PHONEME_EVENTS = 0x0001
_EVENT_LIST_TERMINATED = 0
_EVENT_WORD = 1
_EVENT_PHONEME = 7
_EVENT_SAMPLERATE = 8
_POS_CHARACTER = 1
_CHARS_UTF8 = 1
_PARAM_RATE = 1
_PARAM_PITCH = 3
_EE_OK = 0


class _EventId(ctypes.Union):
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p),
                ("string", ctypes.c_char * 8)]


class _Event(ctypes.Structure):
    """espeak_EVENT, field for field."""

    _fields_ = [("type", ctypes.c_int), ("unique_identifier", ctypes.c_uint),
                ("text_position", ctypes.c_int), ("length", ctypes.c_int),
                ("audio_position", ctypes.c_int), ("sample", ctypes.c_int),
                ("user_data", ctypes.c_void_p), ("id", _EventId)]


_Callback = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int,
                             ctypes.POINTER(_Event))


@dataclass(frozen=True)
class WordEvent:
    """espeakEVENT_WORD: the word at characters [position - 1, position - 1 + length)
    of the text (eSpeak counts from 1) begins at `sample`; `millis` is its
    audio_position."""

    position: int
    length: int
    sample: int
    millis: int


@dataclass(frozen=True)
class PhonemeEvent:
    """espeakEVENT_PHONEME: eSpeak's phoneme name (`_` and `_:` are pauses) at `sample`."""

    name: str
    sample: int


@dataclass(frozen=True)
class RawSynthesis:
    """One text spoken by one voice: 16-bit native-endian mono samples and the events."""

    samples: bytes
    words: tuple[WordEvent, ...]
    phonemes: tuple[PhonemeEvent, ...]


class VoiceError(ValueError):
    """eSpeak NG does not know the voice name."""


class _Voice(ctypes.Structure):
    """espeak_VOICE, field for field."""

    _fields_ = [("name", ctypes.c_char_p), ("languages", ctypes.c_void_p),
                ("identifier", ctypes.c_char_p), ("gender", ctypes.c_ubyte),
                ("age", ctypes.c_ubyte), ("variant", ctypes.c_ubyte), ("xx1", ctypes.c_ubyte),
                ("score", ctypes.c_int), ("spare", ctypes.c_void_p)]


def _languages(address: int | None) -> list[str]:
    """espeak_VOICE.languages: (priority byte, name, zero byte)*, then a zero byte."""
    out: list[str] = []
    if not address:
        return out
    offset = 0
    while ctypes.string_at(address + offset, 1) != b"\0":
        name = ctypes.string_at(address + offset + 1)
        out.append(name.decode("utf-8", "replace"))
        offset += len(name) + 2
    return out


class Engine:
    """The loaded library (`load_engine`)."""

    def __init__(self, lib: ctypes.CDLL, rate: int, version: str) -> None:
        self._lib = lib
        self.sample_rate = rate
        self.version = version
        self._lock = threading.Lock()
        self._voice: str | None = None
        self._languages: dict[str, str] | None = None
        self._chunks: list[bytes] = []
        self._words: list[WordEvent] = []
        self._phonemes: list[PhonemeEvent] = []
        self._callback = _Callback(self._collect)  # kept alive as long as the engine
        lib.espeak_SetSynthCallback(self._callback)

    def forget_voice(self) -> None:
        """Select the next voice through the library even if it is the current one."""
        self._voice = None

    def has_voice(self, name: str) -> bool:
        with self._lock:
            return self._select(name)

    def resolve(self, name: str) -> str | None:
        """The voice name as the library takes it, or None when it knows no such voice.

        A voice file name (`en-us`, `de`, `gmw/en`) is taken as it is; a language code
        that names no file (1.51 calls British English `en`, so `en-gb`) becomes the
        identifier of the first voice listed for that language. A `+variant` (`+f3`,
        `+m2`, `+Mike`) is kept."""
        with self._lock:
            if self._select(name):
                return name
            base, plus, variant = name.partition("+")
            ident = self._by_language().get(base.lower())
            if ident is None:
                return None
            candidate = ident + plus + variant
            return candidate if self._select(candidate) else None

    def _by_language(self) -> dict[str, str]:
        if self._languages is None:
            found: dict[str, str] = {}
            voices = self._lib.espeak_ListVoices(None)
            i = 0
            while voices and voices[i]:
                v = voices[i].contents
                ident = (v.identifier or b"").decode("utf-8", "replace")
                if ident and not ident.startswith("mb/"):  # MBROLA voices need extra data
                    for lang in _languages(v.languages):
                        found.setdefault(lang.lower(), ident)
                i += 1
            self._languages = found
        return self._languages

    def synthesize(self, text: str, voice: str, rate: int, pitch: int) -> RawSynthesis:
        """Speak `text` with `voice` (an eSpeak NG name) at `rate` wpm and `pitch` (0-100).

        Raises VoiceError for a voice the library does not know."""
        data = text.encode("utf-8")
        with self._lock:
            if not self._select(voice):
                raise VoiceError(voice)
            self._lib.espeak_SetParameter(_PARAM_RATE, min(max(rate, MIN_RATE), MAX_RATE), 0)
            self._lib.espeak_SetParameter(_PARAM_PITCH, min(max(pitch, 0), 100), 0)
            self._chunks, self._words, self._phonemes = [], [], []
            self._lib.espeak_Synth(data, len(data) + 1, 0, _POS_CHARACTER, 0, _CHARS_UTF8,
                                   None, None)
            return RawSynthesis(b"".join(self._chunks), tuple(self._words),
                                tuple(self._phonemes))

    def _select(self, voice: str) -> bool:
        if voice == self._voice:
            return True
        ok = bool(self._lib.espeak_SetVoiceByName(voice.encode("utf-8")) == _EE_OK)
        self._voice = voice if ok else None
        return ok

    def _collect(self, wav: ctypes._Pointer[ctypes.c_short], count: int,
                 events: ctypes._Pointer[_Event]) -> int:
        """The synth callback: keep the samples and the word and phoneme events."""
        if wav and count > 0:
            self._chunks.append(ctypes.string_at(wav, count * 2))
        i = 0
        while events and events[i].type != _EVENT_LIST_TERMINATED:
            e = events[i]
            if e.type == _EVENT_WORD:
                self._words.append(WordEvent(e.text_position, e.length, e.sample,
                                             e.audio_position))
            elif e.type == _EVENT_PHONEME:
                name = bytes(e.id.string).split(b"\0", 1)[0].decode("utf-8", "replace")
                self._phonemes.append(PhonemeEvent(name, e.sample))
            i += 1
        return 0  # go on


def _declare(lib: ctypes.CDLL) -> None:
    """The prototypes of the functions used, as speak_lib.h declares them."""
    lib.espeak_Initialize.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_char_p, ctypes.c_int]
    lib.espeak_Initialize.restype = ctypes.c_int
    lib.espeak_Info.argtypes = [ctypes.c_void_p]
    lib.espeak_Info.restype = ctypes.c_char_p
    lib.espeak_SetSynthCallback.argtypes = [_Callback]
    lib.espeak_SetSynthCallback.restype = None
    lib.espeak_SetVoiceByName.argtypes = [ctypes.c_char_p]
    lib.espeak_SetVoiceByName.restype = ctypes.c_int
    lib.espeak_SetParameter.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_int]
    lib.espeak_SetParameter.restype = ctypes.c_int
    lib.espeak_Synth.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_uint, ctypes.c_int,
                                 ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p]
    lib.espeak_Synth.restype = ctypes.c_int
    lib.espeak_ListVoices.argtypes = [ctypes.c_void_p]
    lib.espeak_ListVoices.restype = ctypes.POINTER(ctypes.POINTER(_Voice))


_LOADING = threading.Lock()
_ENGINES: dict[str, Engine | None] = {}


def load_engine(path: str = DEFAULT_LIBRARY) -> Engine | None:
    """Load and initialise the library at `path` once per process; None if it is
    missing or fails to start."""
    with _LOADING:
        if path in _ENGINES:
            return _ENGINES[path]
        engine = None
        try:
            lib = ctypes.CDLL(path)
            _declare(lib)
            # options: phoneme events, and do not exit() when the data is missing
            rate = lib.espeak_Initialize(_AUDIO_OUTPUT_SYNCHRONOUS, 0, None,
                                         _INITIALIZE_PHONEME_EVENTS | 0x8000)
            if rate > 0:
                version = (lib.espeak_Info(None) or b"").decode("utf-8", "replace")
                engine = Engine(lib, int(rate), version)
        except (OSError, AttributeError):
            engine = None
        _ENGINES[path] = engine
        return engine
