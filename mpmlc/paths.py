"""Where the shipped files are: the XSDs and the bundled resources.

In a wheel the XSDs are at mpmlc/schema/ (hatch force-include); in a source checkout or
an editable install they are at the repository's schema/. Bundled resources are package
data under mpmlc/resources/ either way.
"""

from __future__ import annotations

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
