"""A presentation in which nobody speaks loads no speech machinery: neither the eSpeak NG
binding nor the voice tables (nor signal, which only a write needs), and its timeline
is the same as before (no voice in the trace, the estimate's label)."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from mpmlc.diagnostics import Sink
from mpmlc.front import load_document
from mpmlc.front.model import Document
from mpmlc.speech.synth import Speech

SILENT = ('<MPML3D version="1.0"><Head><Scene name="s">'
          '<Entity type="human" name="a" resourcePath="girl"/></Scene></Head>'
          '<Body startImmediately="t"><Task name="t"><Action>a.wait(1)</Action></Task>'
          '</Body></MPML3D>')


def test_nobody_speaks_nothing_is_loaded(tmp_path: Path) -> None:
    path = tmp_path / "silent.mpml"
    path.write_text(SILENT, encoding="utf-8")
    code = ("import sys\nfrom mpmlc.cli import main\n"
            f"sys.argv=['mpmlc','simulate',{str(path)!r}]\n"
            "try:\n    main()\nexcept SystemExit:\n    pass\n"
            "print([m for m in ('mpmlc.speech.espeak','mpmlc.speech.voices',"
            "'mpmlc.speech.worker','signal') if m in sys.modules], file=sys.stderr)\n")
    loaded = []
    for espeak in ("none", "none", "libespeak-ng.so.1"):  # the first may write the cache
        run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             env={**os.environ, "MPMLC_ESPEAK": espeak}, check=True)
        assert "wait" in run.stdout, run.stdout
        loaded.append(run.stderr.strip().splitlines()[-1])
    assert loaded[0] in ("[]", "['signal']") and loaded[1:] == ["[]", "[]"], loaded


def test_nobody_speaks_is_the_estimate_without_voices(tmp_path: Path) -> None:
    path = tmp_path / "silent.mpml"
    path.write_text(SILENT, encoding="utf-8")
    sink = Sink()
    document = load_document(path, sink)
    assert isinstance(document, Document)
    for library in (None, "libespeak-ng.so.1", "/no/such/library.so"):
        speech = Speech.for_document(document, sink, library)
        assert speech.engine is None and speech.voices == {} and speech.label == "estimate"
    assert sink.diagnostics == []  # no T311: nothing to say, nothing missing
