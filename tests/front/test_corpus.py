"""One test walks the broken-document corpus: code, line and column of every error and
warning must be exactly what the file says, and the rendered text must match its golden
file (refresh with `pytest --update-golden`)."""

from __future__ import annotations

from pathlib import Path

import pytest

from front.corpus import DOCUMENTS, GOLDEN, documents, expectations, run
from mpmlc.diagnostics.render import SourceCache, plain, render_text
from mpmlc.paths import bundled_resources


def test_the_bundled_girl_is_there() -> None:
    """The corpus resolves resourcePath="girl": without it every test would be wrong, so
    its absence is a failure, not a reason to skip."""
    assert (bundled_resources() / "girl" / "library.xml").is_file()


def matches(got: list[tuple[int, int, str]], want: list[tuple[int, int | None, str]]) -> bool:
    """Every diagnostic expected and no other: line and code always, the column when the
    expectation gives one (`<!-- E: S201 -->` takes any column on its line)."""
    left = list(got)
    for line, column, code in sorted(want, key=lambda w: w[1] is None):
        hit = next((g for g in left if g[0] == line and g[2] == code
                    and (column is None or g[1] == column)), None)
        if hit is None:
            return False
        left.remove(hit)
    return not left


def test_an_expectation_without_a_column_takes_any_column(tmp_path: Path) -> None:
    path = tmp_path / "nocolumn.mpml"
    path.write_text('<MPML3D version="1.0"><Head><Scene><Entity type="human" name="yuki" '
                    'resourcePath="girl"/></Scene></Head><Body startImmediately="t">\n'
                    '<Task name="t"><Action>yuko.wait(1)</Action></Task> <!-- E: S201 -->\n'
                    "</Body></MPML3D>\n", encoding="utf-8")
    diagnostics, _ = run(path)
    got = [(d.span.line if d.span else 0, d.span.column if d.span else 0, d.code)
           for d in diagnostics]
    want = [(e.line, e.column, e.code) for e in expectations(path)]
    assert want == [(2, None, "S201")] and [g[::2] for g in got] == [(2, "S201")]
    assert matches(got, want)
    assert not matches(got, [(2, 99, "S201")]) and not matches(got, [(3, None, "S201")])
    assert not matches([*got, (2, 5, "S211")], want)


def test_the_corpus_is_large_enough() -> None:
    assert len(documents()) >= 40
    for path in documents():
        assert expectations(path), f"{path.name} says nothing it expects"


@pytest.mark.parametrize("path", documents(), ids=lambda p: p.stem)
def test_document(path: Path, update_golden: bool) -> None:
    diagnostics, sink = run(path)
    got = [(d.span.line if d.span else 0, d.span.column if d.span else 0, d.code)
           for d in diagnostics]
    want = [(e.line, e.column, e.code) for e in expectations(path)]
    assert matches(got, want), "\n".join(f"{d.code} {d.span}: {d.message}" for d in diagnostics)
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
