"""The page works offline: three.js is vendored unchanged from the pinned npm package, and
every module the page imports is a file the server serves (nothing from elsewhere)."""

from __future__ import annotations

import hashlib
import json
import re
from pathlib import PurePosixPath

import pytest
from preview_support import ROOT

from mpmlc.preview.server import STATIC, static_table

VENDOR = STATIC / "vendor" / "three"
NPM_THREE = ROOT / "tests" / "e2e" / "node_modules" / "three"


def vendored() -> dict[str, tuple[str, str]]:
    """file -> (path in the npm package, sha256), from the vendor README's table."""
    rows = re.findall(r"^\| (\S+) \| (\S+) \| ([0-9a-f]{64}) \|$",
                      (VENDOR / "README.md").read_text(encoding="utf-8"), flags=re.MULTILINE)
    return {name: (source, digest) for name, source, digest in rows}


def test_vendored_files_are_the_listed_bytes() -> None:
    files = vendored()
    on_disk = {p.relative_to(VENDOR).as_posix() for p in VENDOR.rglob("*.js")}
    assert set(files) == on_disk
    for name, (_, digest) in files.items():
        assert hashlib.sha256((VENDOR / name).read_bytes()).hexdigest() == digest, name
    assert "MIT License" in (VENDOR / "LICENSE").read_text(encoding="utf-8")


def test_vendored_files_are_the_pinned_npm_package() -> None:
    lock = json.loads((ROOT / "tests/e2e/package-lock.json").read_text(encoding="utf-8"))
    assert lock["packages"]["node_modules/three"]["version"] == "0.187.0"
    if not NPM_THREE.exists():
        pytest.skip("tests/e2e/node_modules is not installed (npm ci)")
    for name, (source, _) in vendored().items():
        assert (VENDOR / name).read_bytes() == (NPM_THREE / source).read_bytes(), name
    assert (VENDOR / "LICENSE").read_bytes() == (NPM_THREE / "LICENSE").read_bytes()


def test_every_import_is_served() -> None:
    """Follow the import map and every static `import ... from '...'`: each lands on a
    file of the static table; no URL leaves the server."""
    table = static_table(STATIC)
    html = (STATIC / "index.html").read_text(encoding="utf-8")
    imports = json.loads(re.search(r'<script type="importmap">(.*?)</script>', html,
                                   flags=re.DOTALL).group(1))["imports"]  # type: ignore[union-attr]
    for url in re.findall(r'(?:src|href)="([^"]+)"', html):
        assert url.startswith("data:") or url in table, url
    pending, seen = ["/static/preview.js"], set()
    while pending:
        url = pending.pop()
        if url in seen:
            continue
        seen.add(url)
        assert url in table, url
        text = table[url].read_text(encoding="utf-8")
        for target in re.findall(r"^\s*(?:import|export)\b[^'\"]*?from\s+'([^']+)'", text,
                                 flags=re.MULTILINE) + re.findall(r"^import '([^']+)'", text,
                                                                  flags=re.MULTILINE):
            if target in imports:
                pending.append(imports[target])
            elif target.startswith("three/addons/"):
                pending.append(imports["three/addons/"] + target.removeprefix("three/addons/"))
            else:
                assert target.startswith("."), (url, target)
                pending.append(_normalise(f"{PurePosixPath(url).parent}/{target}"))
    assert "/static/vendor/three/three.core.js" in seen
    assert "/static/vendor/three/addons/utils/SkeletonUtils.js" in seen


def _normalise(url: str) -> str:
    parts: list[str] = []
    for part in url.split("/"):
        if part == "..":
            parts.pop()
        elif part not in ("", "."):
            parts.append(part)
    return "/" + "/".join(parts)


def test_no_url_to_elsewhere_in_the_page() -> None:
    for path in (STATIC / "index.html", STATIC / "preview.js", STATIC / "strip.js",
                 STATIC / "captions.js", STATIC / "preview.css"):
        assert not re.search(r"https?://", path.read_text(encoding="utf-8")), path
