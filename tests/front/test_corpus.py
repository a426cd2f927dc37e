"""One test walks the broken-document corpus: code, line and column of every error and
warning must be exactly what the file says, and the rendered text must match its golden
file (refresh with `pytest --update-golden`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from front.corpus import DOCUMENTS, GOLDEN, documents, expectations, run
from mpmlc.diagnostics.render import SourceCache, plain, render_text
from mpmlc.paths import bundled_resources

pytestmark = pytest.mark.skipif(not (bundled_resources() / "girl" / "library.xml").is_file(),
                                reason="the bundled girl library is not there yet")


def test_the_corpus_is_large_enough() -> None:
    assert len(documents()) >= 40
    for path in documents():
        assert expectations(path), f"{path.name} says nothing it expects"


@pytest.mark.parametrize("path", documents(), ids=lambda p: p.stem)
def test_document(path: Path, update_golden: bool) -> None:
    diagnostics, sink = run(path)
    got = sorted((d.span.line if d.span else 0, d.span.column if d.span else 0, d.code)
                 for d in diagnostics)
    want = sorted((e.line, e.column, e.code) for e in expectations(path))
    assert got == want, "\n".join(f"{d.code} {d.span}: {d.message}" for d in diagnostics)
    text = plain(render_text(diagnostics, SourceCache(sink.redact)))
    text = (text.replace(str(DOCUMENTS) + "/", "").replace(str(DOCUMENTS), ".")
            .replace(str(bundled_resources().resolve()), "<bundled>"))
    golden = GOLDEN / f"{path.stem}.txt"
    if update_golden or not golden.exists():
        golden.parent.mkdir(parents=True, exist_ok=True)
        golden.write_text(text, encoding="utf-8")
        if not update_golden:
            pytest.fail(f"wrote the missing golden file {golden.name}; check it and rerun")
    assert text == golden.read_text(encoding="utf-8")
