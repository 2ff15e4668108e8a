"""Regenerating the built-in tools (CoACD included) reproduces the committed assets."""

from __future__ import annotations

import numpy as np
import pytest

from tooltransfer_env import assets, tools
from tooltransfer_env.tools.generate import generate
from tooltransfer_env.tools.meshes import read_obj
from tooltransfer_env.tools.metadata import read_metadata

VERTEX_TOLERANCE = 1e-7  # m; the OBJ files carry 9 decimals


def _assert_same(old, new, where: str) -> None:
    """Equal metadata: numbers within tolerance, everything else exactly (versions skipped)."""
    if isinstance(old, dict):
        keys = sorted(set(old) - {"versions"})
        assert keys == sorted(set(new) - {"versions"}), where
        for key in keys:
            _assert_same(old[key], new[key], f"{where}.{key}")
    elif isinstance(old, list):
        assert len(old) == len(new), where
        for index, (a, b) in enumerate(zip(old, new, strict=True)):
            _assert_same(a, b, f"{where}[{index}]")
    elif isinstance(old, float):
        assert new == pytest.approx(old, rel=1e-9, abs=1e-12), where
    else:
        assert new == old, where


@pytest.mark.slow
def test_regenerating_reproduces_the_committed_assets(tmp_path):
    reports = generate(tmp_path)
    assert [report.name for report in reports] == list(tools.BUILTIN_TOOLS)
    for name in tools.BUILTIN_TOOLS:
        committed, fresh = assets.tools_dir() / name, tmp_path / name
        assert sorted(p.name for p in fresh.iterdir()) == sorted(
            p.name for p in committed.iterdir()
        )
        for path in sorted(committed.glob("*.obj")):
            old, new = read_obj(path), read_obj(fresh / path.name)
            assert old.vertices.shape == new.vertices.shape and old.faces.shape == new.faces.shape
            np.testing.assert_allclose(new.vertices, old.vertices, atol=VERTEX_TOLERANCE)
            np.testing.assert_array_equal(new.faces, old.faces)
        _assert_same(read_metadata(committed), read_metadata(fresh), name)
