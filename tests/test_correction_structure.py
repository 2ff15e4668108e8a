"""The correction-structure report on matrices with known structure, and on the oracle's."""

import numpy as np
import pytest

from tooltransfer_env import geometry as geo
from tooltransfer_env.correction_structure import correction_structure, structure_columns
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.demos import demonstrate, task_model
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.oracle import CorrectionOracle
from tooltransfer_env.teachers import TeacherSettings

RNG = np.random.default_rng(4)
COUNT = 8


def attempted(count=COUNT):
    positions = RNG.uniform([0.3, -0.2, 0.05], [0.6, 0.2, 0.3], (count, 3))
    return geo.make_pose(positions, geo.random_quat(RNG, count))


def by_type(matrix):
    return {entry.constraint: entry for entry in correction_structure(matrix)}


def test_shared_rotation_and_translations_on_a_line_is_fig_3a():
    original = attempted()
    turn = geo.quat_from_axis_angle([1.0, 0.3, -0.2], 0.7)
    line = np.array([0.2, -0.9, 0.4]) / np.linalg.norm([0.2, -0.9, 0.4])
    slide = np.linspace(-0.03, 0.03, COUNT)
    corrected = geo.make_pose(
        original[:, :3] + [0.01, 0.02, -0.03] + slide[:, None] * line,
        geo.multiply(original[:, 3:], turn),
    )
    matrix = CorrectionMatrix(original, corrected, constraints=("orientation",) * COUNT)
    entry = by_type(matrix)["orientation"]
    assert entry.rows == COUNT and entry.rotation_spread_deg < 1e-6
    np.testing.assert_allclose(entry.translation_spread_mm, 1e3 * slide.std(), rtol=1e-9)
    assert entry.orthogonal_spread_mm < 1e-6


def test_poses_revolving_about_a_tool_point_is_fig_3b():
    original = attempted()
    point_on_tool = np.array([0.04, -0.03, 0.18])  # off every axis of the EE frame
    point_in_attempted = np.array([-0.02, 0.05, 0.21])
    turns = geo.random_quat(RNG, COUNT)
    # The confirmed frame puts point_on_tool where point_in_attempted is in the attempted frame.
    relative_position = point_in_attempted - geo.rotate(turns, point_on_tool)
    corrected = geo.compose(original, geo.make_pose(relative_position, turns))
    constraints = ("position",) * COUNT
    entry = by_type(CorrectionMatrix(original, corrected, constraints=constraints))["position"]
    assert entry.fixed_point_residual_mm < 1e-6 and entry.rotation_spread_deg > 20.0
    noisy = corrected.copy()
    noisy[:, :3] += RNG.normal(0.0, 0.003, (COUNT, 3))
    entry = by_type(CorrectionMatrix(original, noisy, constraints=constraints))["position"]
    assert 1.0 < entry.fixed_point_residual_mm < 6.0  # the noise, less the fitted freedom


def test_only_corrected_rows_count_and_too_few_rows_give_nan():
    original = attempted(6)
    corrected = original.copy()
    corrected[:4, :3] += RNG.normal(0.0, 0.02, (4, 3))
    corrected[4, :3] += 0.5  # an outlier, but not corrected: excluded
    matrix = CorrectionMatrix(
        original,
        corrected,
        corrected_mask=[True, True, True, False, False, True],
        constraints=("position", "position", "orientation", "orientation", "position", "free"),
    )
    entries = by_type(matrix)
    assert entries["position"].rows == 2 and np.isnan(entries["position"].fixed_point_residual_mm)
    assert entries["position"].translation_spread_mm < 50.0  # the 0.5 m row is left out
    assert entries["orientation"].rows == 1 and np.isnan(entries["orientation"].rotation_spread_deg)
    assert entries["free"].rows == 1
    columns = structure_columns(matrix)
    assert columns["structure_orientation_rotation_spread_deg"] is None  # JSON-ready
    assert columns["structure_position_rows"] == 2
    assert correction_structure(CorrectionMatrix(original, corrected)) == ()  # no labels


@pytest.mark.parametrize(("task", "constraint"), [("hammer", "position"), ("hook", "orientation")])
def test_the_noise_free_minimal_effort_teacher_gives_the_fig_3_structures(task, constraint):
    env = ToolTransferEnv(task=task, tool="scrub-brush", control_mode="ee_pose")
    plan = task_model(demonstrate(task, "spatula", seed=1)).plan()
    exact = TeacherSettings(minimal_effort=True)
    matrix = CorrectionOracle(env, "spatula", exact).collect(plan, seed=1)
    assert matrix.reachable.all()
    entry = by_type(matrix)[constraint]
    if constraint == "position":  # revolving about the tooltip
        assert entry.rotation_spread_deg > 2.0 and entry.fixed_point_residual_mm < 1e-6
    else:  # one orientation, positions along the box face
        assert entry.rotation_spread_deg < 1e-6 and entry.orthogonal_spread_mm < 0.1
        assert entry.translation_spread_mm > 3.0
    env.close()
