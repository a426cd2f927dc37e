"""Where the shipped files are: the XSDs and the bundled resources.

In a wheel the XSDs are at mpmlc/schema/ (hatch force-include); in a source checkout or
an editable install they are at the repository's schema/. Bundled resources are package
data under mpmlc/resources/ either way.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

_PACKAGE = Path(__file__).resolve().parent

SCHEMAS = {"mpml3d": "mpml3d.xsd", "library": "motion-library.xsd", "bonemap": "bone-map.xsd"}


def schema_path(name: str = "mpml3d") -> Path:
    """The path of a shipped XSD: `name` is "mpml3d", "library" or "bonemap".

    >>> schema_path("mpml3d").name
    'mpml3d.xsd'
    """
    filename = SCHEMAS[name]
    for folder in (_PACKAGE / "schema", _PACKAGE.parent / "schema"):
        candidate = folder / filename
        if candidate.is_file():
            return candidate
    raise FileNotFoundError(f"{filename} is not shipped with this installation")


NAME_MAX = 255  # bytes in one file name (Linux, macOS, Windows: ENAMETOOLONG beyond)
PATH_MAX = 4095  # bytes in a whole path


def name_too_long(path: str | Path) -> bool:
    """Whether the system would refuse the path with "File name too long" (ENAMETOOLONG):
    a name of more than 255 bytes, or a path of more than 4095. Python 3.11's
    `Path.exists` and `is_file` raise that error instead of answering False, so every
    resolver asks this first.

    >>> name_too_long("chars/" + "x" * 255 + ".glb"), name_too_long("chars/girl.glb")
    (True, False)
    """
    text = os.fsencode(str(path))
    return len(text) > PATH_MAX or any(len(part) > NAME_MAX for part in text.split(b"/"))


def bundled_resources() -> Path:
    """The folder of the resources bundled with mpmlc (the character `girl`, ...)."""
    return _PACKAGE / "resources"


def documents_matching(incomplete: str) -> list[str]:
    """The .mpml files whose path starts with `incomplete` (for tab completion)."""
    folder, _, stem = incomplete.rpartition("/")
    try:
        entries = sorted(Path(folder or ".").iterdir())
    except OSError:
        return []
    prefix = f"{folder}/" if folder else ""
    return [prefix + p.name for p in entries
            if p.name.startswith(stem) and p.suffix.lower() == ".mpml" and p.is_file()]


def _same_file(a: Path, b: Path) -> bool:
    """Whether two paths name one file: the same path once resolved, or, when both exist,
    the same inode (a hard link, a case-insensitive file system)."""
    try:
        if a.resolve() == b.resolve():
            return True
        return a.exists() and b.exists() and os.path.samefile(a, b)
    except (OSError, RuntimeError):
        return False


def output_collision(document: Path, outputs: Sequence[tuple[str, Path | None]]) -> str | None:
    """What is wrong when two outputs (flag, path) name one file or one names the input
    document, else None.

    >>> output_collision(Path("a.mpml"), [("-o", Path("o.glb")), ("--trace", Path("o.glb"))])
    "-o and --trace name the same file 'o.glb'; give each output its own path"
    """
    given = [(flag, path) for flag, path in outputs if path is not None]
    for i, (flag, path) in enumerate(given):
        if _same_file(path, document):
            return f"{flag} '{path}' is the input document; choose another output path"
        for other_flag, other in given[:i]:
            if _same_file(path, other):
                return (f"{other_flag} and {flag} name the same file '{path}'; give each "
                        "output its own path")
    return None
