"""Diagnostic codes are named constants: a misspelt one fails at import, an unregistered
string is refused by the sink (a bug in mpmlc, not bad input)."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mpmlc.diagnostics import CODES, Sink, codes

CODES_PY = Path(codes.__file__).read_text(encoding="utf-8")


def test_each_constant_is_named_after_its_slug_and_registered_once() -> None:
    defined = re.findall(r'^([A-Z_0-9]+): Final = _code\(\s*"(\w+)", "([a-z-]+)"', CODES_PY,
                         re.MULTILINE)
    assert len(defined) == len(CODES)
    for name, code, slug in defined:
        assert name == slug.upper().replace("-", "_")
        assert getattr(codes, name) is CODES[code]
        assert CODES[code].slug == slug


def test_a_code_is_its_id_as_a_string() -> None:
    assert codes.UNKNOWN_ENTITY == "S201"
    assert f"{codes.UNKNOWN_ENTITY}" == "S201"
    assert codes.UNKNOWN_ENTITY.severity == "error"


def test_the_sink_refuses_a_plain_string() -> None:
    sink = Sink()
    with pytest.raises(KeyError, match="unregistered"):
        sink.add("S201", "a string is not a registered code")  # type: ignore[arg-type]
    sink.add(codes.UNKNOWN_ENTITY, "the constant is")
    assert sink.codes() == ["S201"]


def test_a_code_registered_twice_is_a_bug() -> None:
    with pytest.raises(ValueError, match="registered twice"):
        codes._code("S201", "another-slug", "error", "a second S201")
    assert CODES["S201"].slug == "unknown-entity"
