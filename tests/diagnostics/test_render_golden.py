"""The JSON and SARIF renderings of a few corpus documents, against golden files
(refresh with `pytest --update-golden`)."""

from __future__ import annotations

import pytest
from front.corpus import DOCUMENTS, GOLDEN, run

from mpmlc import __version__
from mpmlc.diagnostics.render import render_json, render_sarif

CASES = ["s201_unknown_entity", "s215_typographic_call_quotes", "x104_attribute_quotes"]


def _normalise(text: str) -> str:
    return (text.replace(DOCUMENTS.as_uri() + "/", "").replace(str(DOCUMENTS) + "/", "")
            .replace(f'"version": "{__version__}"', '"version": "<mpmlc>"'))


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("fmt", ["json", "sarif"])
def test_rendering(name: str, fmt: str, update_golden: bool) -> None:
    diagnostics, _ = run(DOCUMENTS / f"{name}.mpml")
    text = _normalise(render_json(diagnostics) if fmt == "json" else render_sarif(diagnostics))
    golden = GOLDEN / f"{name}.{fmt}"
    if update_golden or not golden.exists():
        golden.write_text(text + "\n", encoding="utf-8")
        if not update_golden:
            pytest.fail(f"wrote the missing golden file {golden.name}; check it and rerun")
    assert text + "\n" == golden.read_text(encoding="utf-8")
