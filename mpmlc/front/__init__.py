"""The front stage: document text -> immutable `Document` plus diagnostics.

    read (xmlsafe: size, encoding, DTD refusal, depth) -> typographic markup (X104)
    -> schema (X110) -> build (names, calls, bindings, properties, resources)

One public function, `load_document`. It imports neither numpy nor pygltflib, so that
`mpmlc validate` starts fast.
"""

from __future__ import annotations

import gc
from pathlib import Path
from typing import Any

from mpmlc.atomic import write_all
from mpmlc.diagnostics import Sink, Span, codes
from mpmlc.front.build import Builder, ReadLibrary
from mpmlc.front.locate import Locator
from mpmlc.front.model import Document
from mpmlc.front.source import Source
from mpmlc.front.typography import apply, describe, markup_spots

__all__ = ["load_document"]


def _default_reader() -> ReadLibrary | None:
    try:
        from mpmlc.front.libdecl import read_library_decl_fast
    except ImportError:  # the library stage is not there: no motion checks
        return None
    return read_library_decl_fast


def _read(path: Path, sink: Sink) -> tuple[bytes, str] | None:
    from mpmlc.xmlsafe import check_encoding, read_bytes

    data = read_bytes(path, sink, codes.NOT_WELL_FORMED)
    if data is None:
        return None
    from mpmlc.front.build import textual_secrets

    # before the decoding and the parse, either of which may fail and show a source line
    sink.redact.update(textual_secrets(data.decode("utf-8", errors="replace")))
    text = check_encoding(data, str(path), sink, codes.NOT_WELL_FORMED)
    if text is None:
        return None
    return data, text


def _explain(d: Any, text: str) -> Any:
    """An X103 (already in plain words, xmlsafe.reword) at the place to fix: a missing
    end tag where it belongs."""
    from mpmlc.front.schema import children_of
    from mpmlc.front.unclosed import relocate

    return relocate(d, text, children_of())


def _parse(text: str, file: str, sink: Sink) -> Any:
    """Parse; when that fails because of typographic characters in markup, one X104 per
    character instead of the parser's first complaint."""
    from mpmlc.xmlsafe import parse

    scratch = Sink()
    root = parse(text.encode("utf-8"), file, scratch, codes.NOT_WELL_FORMED)
    if root is not None:
        return root
    if not any(d.code == codes.NOT_WELL_FORMED for d in scratch.diagnostics):
        sink.extend(scratch.diagnostics)
        return None
    spots = [s for s in markup_spots(text) if not s.silent]
    if not spots:
        sink.extend([_explain(d, text) for d in scratch.diagnostics])
        return None
    source = Source(file, text)
    for spot in spots:
        if spot.where == "attribute":
            message = (f"typographic quote {describe(spot.char)} where an attribute value "
                       "needs an ASCII quote")
            hint = f"write {spot.replacement} (or run mpmlc validate --fix-typography)"
        else:
            message = (f"typographic dash {describe(spot.char)} in a comment delimiter; a "
                       "comment is written <!-- ... -->")
            hint = "write two ASCII hyphens -- (or run mpmlc validate --fix-typography)"
        sink.error(codes.TYPOGRAPHIC_MARKUP, message, source.span(spot.start, spot.end), hint)
    fixed = apply(text, [(s.start, s.end, s.replacement) for s in markup_spots(text)])
    again = Sink()
    if parse(fixed.encode("utf-8"), file, again, codes.NOT_WELL_FORMED) is None:
        # something else is wrong as well: say so, once
        sink.extend([d for d in again.diagnostics if d.code != codes.TYPOGRAPHIC_MARKUP][:1])
    return None


def _check(path: Path, text: str, sink: Sink, roots: tuple[Path, ...],
           read_library: ReadLibrary | None) -> tuple[Document | None, Builder | None]:
    from mpmlc.front.schema import check_schema
    from mpmlc.paths import bundled_resources

    file = str(path)
    root = _parse(text, file, sink)
    if root is None:
        return None, None
    source = Source(file, text)
    locate = Locator(source, root)
    if not check_schema(root, source, locate.tags, sink):
        return None, None
    builder = Builder(locate, sink, roots, bundled_resources(), read_library)
    document = builder.document(root, path)
    return document, builder


def _roots(path: Path, resource_dirs: tuple[Path, ...] | list[Path]) -> tuple[Path, ...]:
    from mpmlc.paths import bundled_resources

    folder = path.resolve().parent if path.name else Path.cwd()
    return (folder, *(Path(d) for d in resource_dirs), bundled_resources())


def rewrite_typography(path: Path, sink: Sink, resource_dirs: tuple[Path, ...] = (),
                   read_library: ReadLibrary | None = None) -> int:
    """Rewrite typographic quotes and dashes in markup and around action strings to ASCII,
    atomically; returns how many characters were rewritten (0: the file is untouched)."""
    scratch = Sink()
    read = _read(path, scratch)
    if read is None:
        return 0
    data, text = read
    original = Source(str(path), text)
    count = 0
    where: list[int] = []  # offsets in the original text of what was rewritten
    spots = markup_spots(text) if _parse(text, str(path), Sink()) is None else []
    markup = [(s.start, s.end, s.replacement) for s in spots]
    if spots:
        count += sum(not s.silent for s in spots)
        where += [s.start for s in spots if not s.silent]
        text = apply(text, markup)
    _, builder = _check(path, text, Sink(), _roots(path, resource_dirs), read_library)
    if builder is not None and builder.fixes:
        count += len(builder.fixes)
        # back through the markup fixes, which may have lengthened the text ("–" -> "--")
        where += [a - sum(len(r) - (e - s) for s, e, r in markup if s < a)
                  for a, _, _ in builder.fixes]
        text = apply(text, builder.fixes)
    if count:
        try:
            bom = b"\xef\xbb\xbf" if data.startswith(b"\xef\xbb\xbf") else b""
            write_all([(path, bom + text.encode("utf-8"))], keep_mode=True)
        except OSError as exc:
            sink.error(codes.UNREADABLE_FILE,
                       f"cannot rewrite the file: {exc.strerror or type(exc).__name__}",
                       Span(str(path)))
            return 0
        places = [original.position(offset) for offset in sorted(where)]
        shown = ", ".join(f"{line}:{column}" for line, column in places[:12])
        more = f" and {len(places) - 12} more" if len(places) > 12 else ""
        first = min(where) if where else 0
        sink.note(codes.TYPOGRAPHY_FIXED,
                  f"rewrote {count} typographic character{'s' * (count != 1)} to ASCII, at "
                  f"{shown}{more} (line:column)", original.span(first, first + 1))
    return count


def load_document(path: Path, sink: Sink, resource_dirs: tuple[Path, ...] = (),
                  fix_typography: bool = False,
                  read_library: ReadLibrary | None = None) -> Document | None:
    """Read, check and build one document. Returns None when it could not be built (the
    reasons are in `sink`); a Document may still come with errors in `sink`.

    `read_library` reads a motion library's declaration (default:
    mpmlc.library.reader.read_library_decl); tests pass a stub.
    """
    path = Path(path)
    if read_library is None:
        read_library = _default_reader()
    if fix_typography:
        rewrite_typography(path, sink, resource_dirs, read_library)
    read = _read(path, sink)
    if read is None:
        return None
    # the build makes many small objects and no cycles: the cyclic collector would only
    # rescan them (a third of the time on a 6 MB document)
    collecting = gc.isenabled()
    gc.disable()
    try:
        document, builder = _check(path, read[1], sink, _roots(path, resource_dirs),
                                   read_library)
        if document is not None and builder is not None:
            from mpmlc.front.modelcheck import check_models

            check_models(document, builder._entity_libraries, sink)
    finally:
        if collecting:
            _age_young_objects()
            gc.enable()
    return document


def _age_young_objects() -> None:
    """Move every object the collector tracks into its oldest generation, untraversed.

    While the collector was off, the build's objects (a million for a 6 MB document) piled
    up in the youngest generation, and the first young collection after `gc.enable` would
    traverse them all (0.4 s), only to find them alive: the Document outlives the call.
    `gc.freeze()` moves the tracked objects to the permanent generation and `gc.unfreeze()`
    puts them back into the oldest one (both documented, neither traverses anything), so
    they are looked at again only by a full collection, as any long-lived object is. When
    the caller has frozen objects of its own, they are left frozen (nothing is done).
    """
    if gc.get_freeze_count() == 0:
        gc.freeze()
        gc.unfreeze()
