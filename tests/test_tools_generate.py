"""Regenerating the built-in tools (CoACD included) reproduces the committed assets.

Exactly under the generator versions recorded with the assets, by invariants under any others
(tooltransfer_env.tools.asset_check); the quick tests below break copies of a committed tool
folder to show that each comparison and invariant can fail.
"""

from __future__ import annotations

import json
import shutil
import warnings

import numpy as np
import pytest
import trimesh

from tooltransfer_env import assets, geometry, tools
from tooltransfer_env.tools import meshes
from tooltransfer_env.tools.asset_check import (
    VERTEX_TOLERANCE,
    check_tool,
    file_differences,
    installed_versions,
    invariant_violations,
    version_differences,
)
from tooltransfer_env.tools.designs import DESIGNS
from tooltransfer_env.tools.generate import NOT_EXACT, REPRODUCED, check, main
from tooltransfer_env.tools.metadata import METADATA_FILE, VISUAL_FILE, read_metadata

TOOL = "scrub-brush"  # the smallest meshes: the quick tests stay quick


@pytest.mark.slow
def test_regenerating_reproduces_the_committed_assets():
    results = check()  # every tool, CoACD included, in a temporary folder
    assert [result.name for result in results] == list(tools.BUILTIN_TOOLS)
    for result in results:
        assert result.passed, result.report()
        if not result.exact:
            warnings.warn(result.report(), stacklevel=1)


@pytest.fixture
def copy(tmp_path):
    """A copy of the committed folder of ``TOOL`` that a test may break."""
    return shutil.copytree(assets.tools_dir() / TOOL, tmp_path / TOOL)


def _edit_metadata(folder, edit) -> None:
    path = folder / METADATA_FILE
    metadata = json.loads(path.read_text())
    edit(metadata)
    path.write_text(json.dumps(metadata, indent=2) + "\n")


def _record_versions(folder, versions) -> None:
    _edit_metadata(folder, lambda metadata: metadata["generation"].update(versions=versions))


def _move_a_visual_vertex(folder, offset) -> None:
    visual = meshes.read_obj(folder / VISUAL_FILE)
    vertices = np.array(visual.vertices)
    vertices[0] += offset
    meshes.write_obj(trimesh.Trimesh(vertices, visual.faces, process=False), folder / VISUAL_FILE)


def test_an_unchanged_copy_has_no_differences_and_breaks_no_invariant(copy):
    committed = assets.tools_dir() / TOOL
    assert file_differences(committed, copy) == []
    result = check_tool(DESIGNS[TOOL](), committed, copy)
    assert result.violations == ()
    assert result.passed


def test_under_the_recorded_versions_a_tiny_difference_fails(copy):
    _record_versions(copy, installed_versions())
    _move_a_visual_vertex(copy, [5 * VERTEX_TOLERANCE, 0.0, 0.0])
    result = check_tool(DESIGNS[TOOL](), copy)
    assert result.exact and result.violations == ()  # within every invariant's tolerance
    assert any("vertices moved by up to 5e-07 m" in d for d in result.differences)
    assert not result.passed
    assert "FAILED" in result.verdict()


def test_under_other_versions_differences_are_reported_and_invariants_decide(copy):
    recorded = {**installed_versions(), "trimesh": "0.0.1"}
    _record_versions(copy, recorded)
    _move_a_visual_vertex(copy, [5 * VERTEX_TOLERANCE, 0.0, 0.0])
    result = check_tool(DESIGNS[TOOL](), copy)
    assert not result.exact and result.passed
    assert [str(d) for d in result.version_differences] == [
        f"trimesh {installed_versions()['trimesh']} (recorded 0.0.1)"
    ]
    report = result.report()
    assert "NOT compared exactly" in report and "vertices moved by up to 5e-07 m" in report
    assert "pip install trimesh==0.0.1" in report
    _move_a_visual_vertex(copy, [0.002, 0.0, 0.0])  # now the solid itself has changed
    result = check_tool(DESIGNS[TOOL](), copy)
    assert not result.passed
    assert any("visual mesh and the design's solid differ" in v for v in result.violations)


def test_missing_version_record_is_never_exact(copy):
    _edit_metadata(copy, lambda metadata: metadata["generation"].pop("versions"))
    result = check_tool(DESIGNS[TOOL](), copy)
    assert not result.exact
    assert "generator versions unknown (recorded none)" in result.verdict()


def _solid_and_properties():
    design = DESIGNS[TOOL]()
    return meshes.solid_of(design.parts), meshes.parts_mass_properties(design.parts)


def test_a_non_convex_collision_piece_is_a_violation(copy):
    l_shape = meshes.union(
        [
            trimesh.creation.box([0.04, 0.01, 0.01]),
            trimesh.creation.box(
                [0.01, 0.04, 0.01],
                transform=trimesh.transformations.translation_matrix([0.015, 0.015, 0.0]),
            ),
        ]
    )
    meshes.write_obj(l_shape, copy / "collision_0.obj")
    violations = invariant_violations(copy, *_solid_and_properties())
    assert "collision_0.obj is not a closed convex piece" in violations


def test_a_tooltip_off_the_surface_or_facing_into_the_tool_is_a_violation(copy):
    metadata = json.loads((copy / METADATA_FILE).read_text())
    name, pose = next(iter(metadata["tooltips"].items()))
    pose = np.asarray(pose)
    off = pose.copy()
    off[:3] += 0.001 * geometry.rotate(pose[3:], [0.0, 0.0, 1.0])  # 1 mm out along +z
    flipped = np.concatenate([pose[:3], geometry.compose(pose, [0, 0, 0, 0, 1, 0, 0])[3:]])
    for wrong, expected in ((off, "from the visual surface"), (flipped, "+z does not point out")):
        _edit_metadata(copy, lambda m, wrong=wrong: m["tooltips"].update({name: wrong.tolist()}))
        violations = invariant_violations(copy, *_solid_and_properties())
        assert any(f"tooltip {name}" in v and expected in v for v in violations), violations
        result = check_tool(DESIGNS[TOOL](), copy)  # and the design no longer matches
        assert any(f"tooltip {name} is" in v and "the design says" in v for v in result.violations)


def test_check_command_exit_status_says_how_it_compared(capsys):
    with pytest.raises(SystemExit) as exit_info:
        main(["--check", TOOL])
    exact = not version_differences(read_metadata(assets.tools_dir() / TOOL))
    assert exit_info.value.code == (REPRODUCED if exact else NOT_EXACT)
    verdict = "reproduced exactly" if exact else "invariants hold; NOT compared exactly"
    assert capsys.readouterr().out.startswith(f"{TOOL}: {verdict}")
