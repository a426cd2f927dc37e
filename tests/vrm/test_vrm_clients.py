"""Real clients on the VRM bakes: the Khronos glTF validator reports no error on every
.vrm written (and on the .glb scenes), and no warning but the one it gives every VRM 0.x
file (its extension name `VRM` has no vendor prefix)."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from tests.vrm.test_vrm_avatar import bake
from tests.vrm.vrm_fixtures import vrm0, vrm10

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "e2e"))
from e2e_support import HERE, node_client, run_json  # noqa: E402

# the warnings a VRM file may have: the validator does not know VRM's extensions, and
# VRM 0.x's extension name "VRM" is not of the VENDOR_name form glTF asks for
ALLOWED = {("INVALID_EXTENSION_NAME_FORMAT", "VRM")}

pytestmark = pytest.mark.slow


@pytest.mark.parametrize(("make", "out"), [(vrm10, "a10.vrm"), (vrm10, "a10.glb"),
                                           (vrm0, "a0.vrm"), (vrm0, "a0.glb")])
def test_the_validator_finds_no_error(tmp_path: Path, make: object, out: str) -> None:
    node = node_client()
    model = make(tmp_path / "avatar.vrm")  # type: ignore[operator]
    for path in (model, bake(tmp_path, model.name, out)[2]):
        report = run_json([node, str(HERE / "validate.mjs"), str(path)])
        issues = report["issues"]
        assert issues["numErrors"] == 0, issues["messages"]
        warnings = {(m["code"], _value(path, m["pointer"])) for m in issues["messages"]
                    if m["severity"] == 1}
        assert warnings <= ALLOWED, issues["messages"]
    assert report["info"]["animationCount"] == 1
    assert report["info"]["materialCount"] >= 4


def _value(path: Path, pointer: str) -> str:
    """What a JSON pointer of the file's JSON points at (a string), for the report."""
    from tests.vrm.gltf_fk import load

    value: object = load(path)[0]
    for part in pointer.strip("/").split("/"):
        value = value[int(part)] if isinstance(value, list) else value[part]  # type: ignore[index]
    return str(value)
