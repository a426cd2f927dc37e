"""The worker process's side of worker.py: load eSpeak NG once, then fork a child per
text (worker.py says why). Run as `python -m mpmlc.speech.serve LIBRARY`; it imports the
standard library and espeak.py only, so that it starts fast.
"""

from __future__ import annotations

import json
import os
import sys
from typing import IO, Any

from mpmlc.speech.espeak import Engine, load_engine


def _serve(engine: Engine, requests: IO[bytes], answers: IO[bytes]) -> None:
    for line in requests:
        request = json.loads(line)
        data = b""
        if request["op"] == "resolve":
            answer: dict[str, Any] = {"voice": engine.resolve(request["name"])}
        else:
            fork = getattr(os, "fork", None)
            child = fork() if fork is not None else 0
            if child:
                os.waitpid(child, 0)  # it answered
                continue
            try:
                answer, data = _synthesize(engine, request)
                answers.write(json.dumps(answer).encode("utf-8") + b"\n" + data)
                answers.flush()
            finally:
                if fork is not None:
                    os._exit(0)
            continue
        answers.write(json.dumps(answer).encode("utf-8") + b"\n" + data)
        answers.flush()


def _synthesize(engine: Engine, request: dict[str, Any]) -> tuple[dict[str, Any], bytes]:
    voice = request["voice"]
    engine.forget_voice()  # select it afresh, whatever resolve() selected last
    if not engine.has_voice(voice):
        return {"ok": False}, b""
    raw = engine.synthesize(request["text"], voice, int(request["rate"]), int(request["pitch"]))
    return {"ok": True, "bytes": len(raw.samples),
            "words": [[w.position, w.length, w.sample, w.millis] for w in raw.words],
            "phonemes": [[p.name, p.sample] for p in raw.phonemes]}, raw.samples


def main(argv: list[str]) -> int:
    engine = load_engine(argv[1] if len(argv) > 1 else "")
    out = sys.stdout.buffer
    if engine is None:
        out.write(b'{"ok": false}\n')
        out.flush()
        return 1
    out.write(json.dumps({"ok": True, "version": engine.version,
                          "rate": engine.sample_rate}).encode("utf-8") + b"\n")
    out.flush()
    _serve(engine, sys.stdin.buffer, out)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
