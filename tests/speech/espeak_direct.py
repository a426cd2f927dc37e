"""eSpeak NG asked directly (ctypes, as speak_lib.h declares it), not through mpmlc: the
independent answer the speech tests compare the bake with. Each question runs in a fresh
process (`python espeak_direct.py TEXT VOICE RATE PITCH`), since the library carries
state from one text to the next (mpmlc/speech/worker.py)."""

from __future__ import annotations

import ctypes
import json
import os
import subprocess
import sys

LIBRARY = "libespeak-ng.so.1"


class _Id(ctypes.Union):
    _fields_ = [("number", ctypes.c_int), ("name", ctypes.c_char_p), ("string", ctypes.c_char * 8)]


class _Event(ctypes.Structure):
    _fields_ = [("type", ctypes.c_int), ("unique_identifier", ctypes.c_uint),
                ("text_position", ctypes.c_int), ("length", ctypes.c_int),
                ("audio_position", ctypes.c_int), ("sample", ctypes.c_int),
                ("user_data", ctypes.c_void_p), ("id", _Id)]


_CALLBACK = ctypes.CFUNCTYPE(ctypes.c_int, ctypes.POINTER(ctypes.c_short), ctypes.c_int,
                             ctypes.POINTER(_Event))
_state: dict[str, object] = {}


def available() -> bool:
    """True when the library loads, or when CI requires it (MPMLC_E2E_REQUIRED, set by
    .ci/run): then a missing library fails the tests instead of skipping them."""
    if os.environ.get("MPMLC_E2E_REQUIRED"):
        return True
    try:
        ctypes.CDLL(LIBRARY)
    except OSError:
        return False
    return True


def word_events(text: str, voice: str, rate: int, pitch: int) -> list[tuple[int, int]]:
    """[(text_position (1-based characters), audio_position ms)] of every word event."""
    out = subprocess.run([sys.executable, __file__, text, voice, str(rate), str(pitch)],
                         capture_output=True, check=True, timeout=60).stdout
    return [(int(a), int(b)) for a, b in json.loads(out)]


def _word_events_here(text: str, voice: str, rate: int, pitch: int) -> list[tuple[int, int]]:
    if "lib" not in _state:
        lib = ctypes.CDLL(LIBRARY)
        lib.espeak_Initialize.argtypes = [ctypes.c_int, ctypes.c_int, ctypes.c_char_p,
                                          ctypes.c_int]
        assert lib.espeak_Initialize(2, 0, None, 0) > 0  # AUDIO_OUTPUT_SYNCHRONOUS
        _state["lib"] = lib
    lib = _state["lib"]
    assert isinstance(lib, ctypes.CDLL)
    found: list[tuple[int, int]] = []

    def collect(wav: object, count: int, events: ctypes._Pointer[_Event]) -> int:
        i = 0
        while events[i].type != 0:
            if events[i].type == 1:  # espeakEVENT_WORD
                found.append((events[i].text_position, events[i].audio_position))
            i += 1
        return 0

    callback = _CALLBACK(collect)
    lib.espeak_SetSynthCallback(callback)
    assert lib.espeak_SetVoiceByName(voice.encode()) == 0, voice
    lib.espeak_SetParameter(1, rate, 0)  # espeakRATE
    lib.espeak_SetParameter(3, pitch, 0)  # espeakPITCH
    data = text.encode()
    lib.espeak_Synth.argtypes = [ctypes.c_char_p, ctypes.c_size_t, ctypes.c_uint, ctypes.c_int,
                                 ctypes.c_uint, ctypes.c_uint, ctypes.c_void_p, ctypes.c_void_p]
    lib.espeak_Synth(data, len(data) + 1, 0, 1, 0, 1, None, None)  # POS_CHARACTER, UTF8
    return found


if __name__ == "__main__":
    print(json.dumps(_word_events_here(sys.argv[1], sys.argv[2], int(sys.argv[3]),
                                       int(sys.argv[4]))))
