"""The correction-structure report on matrices with known structure, and on the oracle's."""

import numpy as np
import pytest

from tooltransfer_env import geometry as geo
from tooltransfer_env.benchmarks.studies import competence as competence_benchmark
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.corrections.structure import (
    ConstraintStructure,
    _fixed_point_system,
    correction_structure,
    fixed_point_centre_bound,
    fixed_point_noise_floor,
)
from tooltransfer_env.corrections.teachers import TeacherSettings
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.skills.demos import demonstrate, task_model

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


def revolving_rows(count, largest_turn):
    """Rows whose EE revolves by up to ``largest_turn`` about a tool point off every axis."""
    original = attempted(count)
    point_on_tool = np.array([0.05, -0.12, 0.16])
    point_in_attempted = np.array([-0.03, 0.06, 0.19])
    turns = geo.quat_from_axis_angle(
        RNG.normal(size=(count, 3)), RNG.uniform(-largest_turn, largest_turn, count)
    )
    relative_position = point_in_attempted - geo.rotate(turns, point_on_tool)
    return original, geo.compose(original, geo.make_pose(relative_position, turns))


def eq3_noise(poses, position_sigma, rotation_sigma):
    """Eq. 3 as a teacher adds it: world-frame position, a world-frame turn about the EE."""
    turn = geo.quat_from_rotvec(RNG.normal(0.0, rotation_sigma, (len(poses), 3)))
    return geo.make_pose(
        poses[:, :3] + RNG.normal(0.0, position_sigma, (len(poses), 3)),
        geo.multiply(turn, poses[:, 3:]),
    )


@pytest.mark.parametrize("count", [4, 9])
def test_the_noise_floor_is_the_residual_that_sampled_noise_leaves(count):
    original, exact = revolving_rows(count, np.radians(20.0))
    constraints = ("position",) * count
    sigmas = 0.003, np.radians(1.5)
    floor = fixed_point_noise_floor(original, exact, *sigmas)
    residuals = [
        by_type(CorrectionMatrix(original, eq3_noise(exact, *sigmas), constraints=constraints))[
            "position"
        ].fixed_point_residual_mm
        for _ in range(600)
    ]
    sampled = np.sqrt(np.mean(np.square(residuals)))
    assert abs(floor - sampled) < 0.05 * sampled, (floor, sampled)
    assert floor > 2.0  # the 16 cm lever arm turns 1.5° into millimetres
    assert fixed_point_noise_floor(original, exact, 0.0, 0.0) == 0.0
    assert np.isnan(fixed_point_noise_floor(original[:2], exact[:2], *sigmas))


def test_no_estimate_of_the_centre_beats_its_bound_and_least_squares_comes_close():
    original, exact = revolving_rows(8, np.radians(30.0))
    sigmas = 0.003, np.radians(1.5)
    bound = fixed_point_centre_bound(original, exact, *sigmas)
    true_centre = np.array([-0.03, 0.06, 0.19])
    errors = [
        _fixed_point_system(original, eq3_noise(exact, *sigmas))[2][3:] - true_centre
        for _ in range(600)
    ]
    sampled = 1e3 * np.sqrt(np.mean(np.sum(np.square(errors), axis=1)))
    assert 0.9 * bound < sampled < 1.5 * bound, (bound, sampled)
    wider = fixed_point_centre_bound(*revolving_rows(8, np.radians(90.0)), *sigmas)
    assert wider < 0.6 * bound  # rows revolving farther apart pin the centre closer
    one_axis = geo.quat_from_axis_angle([0.0, 0.0, 1.0], np.linspace(-0.5, 0.5, 8))
    assert (
        fixed_point_centre_bound(
            original, geo.compose(original, geo.make_pose(np.zeros((8, 3)), one_axis)), *sigmas
        )
        == np.inf
    )  # the centre slides along the axis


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
    assert correction_structure(CorrectionMatrix(original, corrected)) == ()  # no labels


@pytest.mark.parametrize(("task", "constraint"), [("hammer", "position"), ("hook", "orientation")])
def test_the_noise_free_minimal_effort_teacher_gives_the_fig_3_structures(task, constraint):
    env = ToolTransferEnv(task=task, tool="scrub-brush", control_mode="ee_pose")
    plan = task_model(demonstrate(task, "spatula", seed=1)).plan()
    noise_free = TeacherSettings(minimal_effort=True, free_scatter=1.0)
    matrix = CorrectionOracle(env, "spatula", noise_free).collect(plan, seed=1)
    assert matrix.reachable.all()
    entry = by_type(matrix)[constraint]
    if constraint == "position":  # revolving about the tooltip
        assert entry.rotation_spread_deg > 2.0 and entry.fixed_point_residual_mm < 1e-6
    else:  # one orientation, positions spread within the slides
        assert entry.rotation_spread_deg < 1e-6
        assert entry.translation_spread_mm > 3.0
    least_motion = TeacherSettings(minimal_effort=True)  # no scatter: one rigid offset
    rigid = by_type(CorrectionOracle(env, "spatula", least_motion).collect(plan, seed=1))
    assert rigid[constraint].rotation_spread_deg < 1e-6
    assert rigid[constraint].translation_spread_mm < 0.1
    env.close()


def test_the_structure_intervals_resample_seeds_and_skip_what_was_not_measured():
    def cell(task, seed, spread, residual):
        entry = ConstraintStructure("position", 6, spread, 7.0, 1.0, residual)
        return competence_benchmark.CellResult(task, "hammer", "mug", seed, 1.0, entry, 5.0)

    # Seed 0's two cells spread 1°, seed 1's 9°: resampling seeds, a draw holds both of a
    # seed's cells or neither, so every draw's mean is 1, 5 or 9 and the interval spans 1-9.
    results = [
        cell(task, seed, 1.0 + 8.0 * seed, np.nan)
        for seed in (0, 1)
        for _ in range(2)
        for task in ("hook", "sweep", "hammer")
    ]
    rows = competence_benchmark.structure_intervals_table(results).splitlines()
    sweep = next(row for row in rows if row.startswith("| sweep |"))
    assert sweep == "| sweep | position | 2 | 5.0 [1.0, 9.0] | 7.0 [7.0, 7.0] | - |"
