"""eSpeak NG in a worker process, so that each text's audio depends on that text, voice,
rate and pitch only.

eSpeak NG 1.51 carries state from one text to the next (the same text comes out a few
samples longer, and after "Not yet. Is it any good?" the words of "Well, fine." move by
14 ms), and neither espeak_Terminate nor espeak_Initialize resets it. So the worker loads
and initialises the library once and forks a child for every text: each child starts
from that pristine state, synthesises, answers and exits (a fork costs about a
millisecond). Where there is no fork (Windows) the worker synthesises in its own state.

`Synthesizer.start(library)` runs `python -m mpmlc.speech.serve LIBRARY` and talks to
it over its stdin and stdout: one JSON line per request, one JSON line per answer,
the answer's samples after it as raw bytes. `Synthesizer.start` returns None when the
library cannot be loaded there. The worker ends when its stdin closes.
"""

from __future__ import annotations

import contextlib
import json
import re
import subprocess
import sys
from typing import Any

import numpy as np

from mpmlc.records import dataclass
from mpmlc.speech.espeak import PhonemeEvent, WordEvent


@dataclass(frozen=True)
class Synthesis:
    """One text spoken by one voice. samples: (N,) int16 mono at `rate` Hz, read-only."""

    samples: np.ndarray
    rate: int
    words: tuple[WordEvent, ...]
    phonemes: tuple[PhonemeEvent, ...]

    @property
    def duration(self) -> float:
        return len(self.samples) / self.rate


# what an eSpeak NG voice name looks like: a voice file (`en-us`, `gmw/en`), a variant
VOICE_NAME = re.compile(r"[A-Za-z0-9_.-]{1,20}(/[A-Za-z0-9_.-]{1,20})?(\+[A-Za-z0-9_.-]{1,20})?")


class SynthesisFailed(RuntimeError):
    """The worker stopped answering (it crashed or was killed)."""


class Synthesizer:
    """The client side: the same calls as `Engine`, answered by the worker."""

    def __init__(self, process: subprocess.Popen[bytes], version: str, rate: int) -> None:
        self._process = process
        self.version = version
        self.sample_rate = rate

    @staticmethod
    def start(library: str) -> Synthesizer | None:
        """A worker with `library` loaded, or None when it cannot load it."""
        try:
            process = subprocess.Popen([sys.executable, "-m", "mpmlc.speech.serve", library],
                                       stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                       stderr=subprocess.DEVNULL)
        except OSError:
            return None
        client = Synthesizer(process, "", 0)
        try:
            hello, _ = client._read()
        except SynthesisFailed:
            client.close()
            return None
        if not hello.get("ok"):
            client.close()
            return None
        client.version, client.sample_rate = str(hello["version"]), int(hello["rate"])
        return client

    def resolve(self, name: str) -> str | None:
        """The voice as the library takes it, or None (unknown, or not a voice name at
        all: eSpeak NG 1.51 overflows a buffer on a name of a few thousand characters)."""
        if not VOICE_NAME.fullmatch(name):
            return None
        try:
            answer, _ = self._ask({"op": "resolve", "name": name})
        except SynthesisFailed:
            return None
        voice = answer.get("voice")
        return voice if isinstance(voice, str) else None

    def synthesize(self, text: str, voice: str, rate: int, pitch: int) -> Synthesis | None:
        """The audio and events, or None when the library does not know `voice`."""
        answer, data = self._ask({"op": "synth", "text": text, "voice": voice, "rate": rate,
                                  "pitch": pitch})
        if not answer.get("ok"):
            return None
        samples = np.frombuffer(data, dtype=np.int16).copy()
        samples.flags.writeable = False  # cached and shared
        return Synthesis(samples, self.sample_rate,
                         tuple(WordEvent(*w) for w in answer["words"]),
                         tuple(PhonemeEvent(*p) for p in answer["phonemes"]))

    def close(self) -> None:
        if self._process.stdin is not None:
            with contextlib.suppress(OSError):  # the worker is gone already
                self._process.stdin.close()
        try:
            self._process.wait(timeout=5)
        except subprocess.TimeoutExpired:
            self._process.kill()
            self._process.wait()
        if self._process.stdout is not None:
            self._process.stdout.close()

    def _ask(self, request: dict[str, Any]) -> tuple[dict[str, Any], bytes]:
        stdin = self._process.stdin
        assert stdin is not None
        try:
            stdin.write(json.dumps(request).encode("utf-8") + b"\n")
            stdin.flush()
        except OSError as exc:
            raise SynthesisFailed(str(exc)) from exc
        return self._read()

    def _read(self) -> tuple[dict[str, Any], bytes]:
        stdout = self._process.stdout
        assert stdout is not None
        line = stdout.readline()
        if not line:
            raise SynthesisFailed("the eSpeak NG worker stopped")
        answer: dict[str, Any] = json.loads(line)
        size = int(answer.get("bytes", 0))
        data = stdout.read(size) if size else b""
        if len(data) != size:
            raise SynthesisFailed("the eSpeak NG worker stopped")
        return answer, data
