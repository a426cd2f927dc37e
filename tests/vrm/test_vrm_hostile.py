"""Hostile VRM JSON: values of the wrong type anywhere in the VRM extension (seeded
mutants of the test avatars) give a diagnostic and exit 1, or a bake that works; never
a traceback (exit 3) and never a partial file."""

from __future__ import annotations

import random
from pathlib import Path
from typing import Any

import pytest
from click.testing import CliRunner

from mpmlc.cli import main
from tests.vrm.vrm_fixtures import edited, vrm0, vrm10

ODD: list[Any] = [None, [], {}, "x", -1, 10**9, 1.5, True, [None], {"node": "x"}]
DOCUMENT = """<?xml version="1.0" encoding="UTF-8"?>
<MPML3D version="1.0"><Head><Scene name="s">
  <Entity type="human" name="ava" resourcePath="m.vrm"/></Scene></Head>
  <Body startImmediately="t"><Task name="t"><Action>ava.gesture("beat")</Action>
  <Action>ava.speak("Hi.")</Action></Task></Body></MPML3D>
"""


def _paths(value: Any, at: tuple[Any, ...] = ()) -> list[tuple[Any, ...]]:
    """Every place in a JSON value (dict keys, list indices)."""
    out = [at]
    if isinstance(value, dict):
        for k, v in value.items():
            out += _paths(v, (*at, k))
    elif isinstance(value, list):
        for i, v in enumerate(value[:4]):
            out += _paths(v, (*at, i))
    return out


def _mutant(seed: int) -> Any:
    rng = random.Random(seed)

    def change(doc: dict[str, Any]) -> None:
        ext = doc["extensions"]
        places = [p for p in _paths(ext) if p]
        for _ in range(rng.randint(1, 3)):
            path = rng.choice(places)
            holder = ext
            for key in path[:-1]:
                holder = holder[key]
            try:
                holder[path[-1]] = rng.choice(ODD)
            except (TypeError, IndexError, KeyError):
                continue
            places = [p for p in _paths(ext) if p]
    return change


@pytest.mark.parametrize("seed", range(16))
def test_a_mutant_is_a_diagnostic_or_a_bake(tmp_path: Path, seed: int) -> None:
    source = (vrm10 if seed % 2 else vrm0)(tmp_path / "source.vrm")
    edited(source, tmp_path / "m.vrm", _mutant(seed))
    (tmp_path / "show.mpml").write_text(DOCUMENT, encoding="utf-8")
    out = tmp_path / "out.glb"
    for args in (["validate"], ["bake", "-o", str(out)]):
        result = CliRunner().invoke(main, [args[0], str(tmp_path / "show.mpml"), *args[1:]])
        assert result.exit_code in (0, 1), (seed, result.output)
        if result.exit_code == 1:
            assert "error[" in result.output, result.output
            assert not out.exists()
            break
