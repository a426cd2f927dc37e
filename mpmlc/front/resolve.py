"""Resource resolution (docs/language.md, "Resources"): models and motion libraries.

Roots, in order: the document's folder, each `--resources DIR`, the folder bundled with
mpmlc. A bare name (no slash, no extension) is looked up case-insensitively as a
character folder ROOT/<name>/<name>.glb|.gltf|.vrm (motions: ROOT/<name>/library.xml) or a
file ROOT/<name>.glb|.gltf|.vrm (motions: ROOT/<name>.xml). A path is joined to each root and
must stay inside it once symlinks are resolved; one that leaves every root is refused.
"""

from __future__ import annotations

import os
from pathlib import Path

from mpmlc.paths import name_too_long
from mpmlc.records import dataclass

MODEL_SUFFIXES = (".glb", ".gltf", ".vrm")


@dataclass(frozen=True)
class Resolution:
    """The outcome of looking a resource up: a file, or why not."""

    path: Path | None
    escaped: bool = False  # the name pointed outside every root
    tried: tuple[str, ...] = ()  # where it was looked for (for the hint)
    too_long: bool = False  # a file name longer than the system allows (ENAMETOOLONG)


def _inside(path: Path, root: Path) -> bool:
    try:
        return path.is_relative_to(root)
    except ValueError:
        return False


Listings = dict[Path, "list[str] | None"]  # a folder's sorted entries, read once a lookup


def _child(folder: Path, name: str, want_dir: bool, listings: Listings) -> Path | None:
    """The entry of `folder` whose name equals `name` ignoring case (exact first)."""
    exact = folder / name
    if (exact.is_dir() if want_dir else exact.is_file()):
        return exact
    if folder not in listings:
        try:
            listings[folder] = sorted(os.listdir(folder))
        except OSError:
            listings[folder] = None
    entries = listings[folder]
    if entries is None:
        return None
    lower = name.lower()
    for entry in entries:
        if entry.lower() == lower:
            candidate = folder / entry
            if (candidate.is_dir() if want_dir else candidate.is_file()):
                return candidate
    return None


def is_bare(value: str) -> bool:
    """A bare resource name: no slash and no extension.

    >>> is_bare("Girl"), is_bare("girl.glb"), is_bare("chars/girl")
    (True, False, False)
    """
    return "/" not in value and "\\" not in value and not Path(value).suffix


def _bare(name: str, root: Path, kind: str, listings: Listings | None = None) -> Path | None:
    listings = {} if listings is None else listings
    if kind == "model":
        folder = _child(root, name, True, listings)
        if folder is not None:
            for suffix in MODEL_SUFFIXES:
                found = _child(folder, name + suffix, False, listings)
                if found is not None:
                    return found
        for suffix in MODEL_SUFFIXES:
            found = _child(root, name + suffix, False, listings)
            if found is not None:
                return found
        return None
    folder = _child(root, name, True, listings)
    if folder is not None:
        found = _child(folder, "library.xml", False, listings)
        if found is not None:
            return found
    return _child(root, name + ".xml", False, listings)


def resolve(value: str, roots: tuple[Path, ...], kind: str,
            memo: dict[tuple[str, str], Resolution] | None = None) -> Resolution:
    """Find the file a `model` or `motions` resource names (see the module docstring).
    With `memo` (one document's: its entities share models and libraries), each value
    and kind is looked up once."""
    if memo is None:
        return _resolve(value, roots, kind)
    if (value, kind) not in memo:
        memo[value, kind] = _resolve(value, roots, kind)
    return memo[value, kind]


def _resolve(value: str, roots: tuple[Path, ...], kind: str) -> Resolution:
    value = value.strip()
    if name_too_long(value) or (is_bare(value) and name_too_long(value + ".gltf")):
        return Resolution(None, too_long=True)
    real_roots = []
    for root in roots:
        try:
            real_roots.append(root.resolve())
        except OSError:
            continue
    tried: list[str] = []
    escaped = False
    if is_bare(value) and value not in ("", ".", ".."):
        for root in real_roots:
            tried.append(str(root))
            found = _bare(value, root, kind)
            if found is not None:
                real = found.resolve()
                if _inside(real, root):
                    return Resolution(real, tried=tuple(tried))
                escaped = True
        return Resolution(None, escaped, tuple(tried))
    given = Path(value)
    for root in real_roots:
        tried.append(str(root))
        candidate = given if given.is_absolute() else root / given
        try:
            real = candidate.resolve()
        except (OSError, RuntimeError):  # a symlink loop
            continue
        if not _inside(real, root):
            if candidate.exists() or ".." in given.parts or given.is_absolute():
                escaped = True
            continue
        if real.is_file():
            return Resolution(real, tried=tuple(tried))
    return Resolution(None, escaped, tuple(tried))


def default_library(model: Path | None, bundled: Path) -> Path | None:
    """The motions of an entity that names none: beside its model, else the bundled girl's."""
    if model is not None:
        beside = model.parent / "library.xml"
        if beside.is_file():
            return beside
    girl = bundled / "girl" / "library.xml"
    return girl.resolve() if girl.is_file() else None


def default_model(bundled: Path) -> Path | None:
    """The model of an animated entity that names none: the bundled girl."""
    found = _bare("girl", bundled, "model") if bundled.is_dir() else None
    return found.resolve() if found is not None else None
