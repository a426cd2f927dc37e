"""A fast way to a library's declaration for `validate` (no xmlschema import).

`mpmlc.library.reader.read_library_decl` checks the library against its XSD 1.1 with
xmlschema, which costs about 0.3 s of imports and schema building: too slow for
`mpmlc validate` (cli.md). A library that passes libxml2's check against a 1.0 copy of
schema/motion-library.xsd (assertions stripped) and the two assertions redone here is
built with the reader's own builder; any other library goes through the full reader, so
its diagnostics are the library stage's own.
"""

from __future__ import annotations

import functools
from pathlib import Path
from typing import Any

from lxml import etree

from mpmlc.diagnostics import Sink, codes
from mpmlc.library.decl import LibraryDecl

_XS = "{http://www.w3.org/2001/XMLSchema}"


@functools.lru_cache(maxsize=1)
def _schema() -> etree.XMLSchema | None:
    from mpmlc.paths import schema_path

    try:
        tree = etree.parse(str(schema_path("library")),
                           etree.XMLParser(resolve_entities=False, no_network=True))
        for node in list(tree.iter(_XS + "assert", _XS + "assertion")):
            node.getparent().remove(node)
        return etree.XMLSchema(tree)
    except (OSError, etree.Error):
        return None


def _assertions_hold(root: Any) -> bool:
    """The XSD 1.1 assertions of motion-library.xsd, redone in Python."""
    for motion in root.iter("Motion"):
        if motion.get("loop") in ("true", "1") and motion.get("kind") != "secondary":
            return False
        for adverb in motion.iter("Adverb"):
            low, high, default = (float(adverb.get(k)) for k in ("min", "max", "default"))
            if not (low < high and low <= default <= high):
                return False
    return True


def read_library_decl_fast(path: Path, sink: Sink) -> LibraryDecl | None:
    """Same result as read_library_decl; fast when the library is valid."""
    from mpmlc.diagnostics.lines import split_lines
    from mpmlc.library import reader
    from mpmlc.xmlsafe import check_encoding, parse, read_bytes

    schema = _schema()
    build = getattr(reader, "_build", None)
    if schema is not None and build is not None:
        scratch = Sink()
        data = read_bytes(path, scratch, codes.LIBRARY_SCHEMA)
        text = check_encoding(data, str(path), scratch, codes.LIBRARY_SCHEMA) if data else None
        root = parse(data, str(path), scratch, codes.LIBRARY_SCHEMA) if data and text else None
        if root is not None and not scratch.diagnostics and schema.validate(root):
            try:
                if _assertions_hold(root):
                    decl: LibraryDecl = build(root, path, split_lines(text))  # type: ignore[arg-type]
                    return decl
            except (TypeError, ValueError):
                pass
    return reader.read_library_decl(path, sink)
