"""The correction oracle: competent perfect teacher, determinism, pictures, bad input."""

import gymnasium as gym
import numpy as np
import pytest
from parallel import parallel_map

from tooltransfer_env import geometry as geo
from tooltransfer_env import tools
from tooltransfer_env.benchmarks.studies.competence import within_task_cells
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.corrections.competence import competence
from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.corrections.plot import correction_field, plot_corrections
from tooltransfer_env.corrections.teachers import (
    DEFAULT_TEACHER,
    UNDO,
    GeometricTeacher,
    MinimalEffortTeacher,
    TeacherSettings,
)
from tooltransfer_env.corrections.transit_safety import TransitSafety
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.skills.demos import demonstrate, execute_plan, task_model
from tooltransfer_env.skills.dmp import TaskModel
from tooltransfer_env.skills.plan import Plan


def source_plan(task: str, source: str, seed: int = 0) -> Plan:
    return task_model(demonstrate(task, source, seed)).plan()


def oracle_for(
    task: str, replacement: str, source: str, teacher: str | TeacherSettings
) -> CorrectionOracle:
    env = ToolTransferEnv(task=task, tool=replacement, control_mode="ee_pose")
    return CorrectionOracle(env, source, teacher)


def perfect_teacher_performance(task: str, source: str, replacement: str) -> float:
    """The performance of the plan through every pose the perfect teacher gave (seed 0)."""
    oracle = oracle_for(task, replacement, source, "perfect")
    matrix = oracle.collect(source_plan(task, source), seed=0)
    corrected_plan = TaskModel(matrix.corrected, matrix.keyframe_times, matrix.constraints).plan()
    return execute_plan(oracle.env, corrected_plan, seed=0).performance


@pytest.mark.slow
def test_perfect_teacher_is_competent_in_every_within_task_cell():
    cells = within_task_cells()
    performance = parallel_map(perfect_teacher_performance, *zip(*cells, strict=True))
    failed = {cell: p for cell, p in zip(cells, performance, strict=True) if p < 0.85}
    assert not failed, failed


@pytest.mark.slow
@pytest.mark.parametrize("task", tools.TASKS)
def test_corrections_with_slack_within_the_constraint_stay_competent(task):
    slack = TeacherSettings(
        correct_transit=True, slack_rotation=np.radians(20.0), slack_translation=0.015
    )
    oracle = oracle_for(task, "mug", "hammer", slack)
    matrix = oracle.collect(source_plan(task, "hammer"), seed=2)
    corrected_plan = TaskModel(matrix.corrected, matrix.keyframe_times, matrix.constraints).plan()
    assert execute_plan(oracle.env, corrected_plan, seed=2).performance >= 0.85


def test_matrix_records_attempted_plan_poses_and_confirmed_corrections():
    oracle = oracle_for("sweep", "mug", "paintbrush", TeacherSettings())  # exact, transit kept
    plan = source_plan("sweep", "paintbrush")
    matrix = oracle.collect(plan, seed=0)
    assert len(matrix) == len(plan.keyframe_times)
    np.testing.assert_allclose(matrix.original, plan.keyframe_poses(), atol=1e-12)
    assert matrix.constraints == plan.constraints
    mask = matrix.corrected_mask
    assert mask.any() and not mask.all()
    np.testing.assert_array_equal(mask, [c != "free" for c in plan.constraints])
    ideal = geo.compose(matrix.original[mask], tools.true_transform("sweep", "paintbrush", "mug"))
    position, angle = geo.pose_distance(matrix.corrected[mask], ideal)
    assert position.max() < 1e-9 and angle.max() < 1e-6  # the perfect teacher's pose
    np.testing.assert_array_equal(matrix.corrected[~mask], matrix.original[~mask])
    assert max(matrix.teacher["tracking_error_m"]) < 5e-3  # the arm really went there
    assert matrix.replacement_tool == "mug" and matrix.source_tool == "paintbrush"


def test_same_seed_gives_identical_matrix_and_save_load_is_bit_exact(tmp_path):
    plan = source_plan("hammer", "hammer")
    first = oracle_for("hammer", "scrub-brush", "hammer", "sloppy").collect(plan, seed=3)
    # Through gymnasium's wrappers the oracle steps each wrapper; on the bare env it drives
    # the physics without per-step observations.  The two must be the same episode.
    wrapped = gym.make("ToolTransfer/Hammer-v2", tool="scrub-brush", control_mode="ee_pose")
    second = CorrectionOracle(wrapped, "hammer", "sloppy").collect(plan, seed=3)
    assert first == second
    other = oracle_for("hammer", "scrub-brush", "hammer", "sloppy").collect(plan, seed=4)
    assert not np.array_equal(first.corrected, other.corrected)
    path = first.save(tmp_path / "corrections.npz")
    assert CorrectionMatrix.load(path) == first


class UndoOnce(GeometricTeacher):
    """The perfect teacher, who takes back keyframe 2's confirmation once, at keyframe 3."""

    def __init__(self) -> None:
        super().__init__("perfect")
        self.asked: list[int] = []

    def correct(self, keyframe):
        self.asked.append(keyframe.index)
        if keyframe.index == 3 and self.asked.count(3) == 1:
            return UNDO
        return super().correct(keyframe)


def test_undo_asks_again_and_gives_the_same_matrix():
    plan = source_plan("hammer", "spatula")
    plain = oracle_for("hammer", "mug", "spatula", "perfect").collect(plan, seed=1)
    teacher = UndoOnce()
    undone = oracle_for("hammer", "mug", "spatula", teacher).collect(plan, seed=1)
    count = len(plan.keyframe_times)
    assert teacher.asked == [0, 1, 2, 3, 2, *range(3, count)]
    np.testing.assert_array_equal(undone.corrected, plain.corrected)
    np.testing.assert_array_equal(undone.original, plain.original)


def test_a_teacher_answering_garbage_gets_a_clear_error():
    class Garbage(GeometricTeacher):
        def correct(self, keyframe):
            return keyframe.attempted

    with pytest.raises(ValueError, match="a teacher returns a Correction or UNDO"):
        oracle_for("hammer", "mug", "spatula", Garbage()).collect(source_plan("hammer", "spatula"))


def test_correction_field_plot(tmp_path):
    matrix = oracle_for("hook", "mug", "spatula", "paper").collect(
        source_plan("hook", "spatula"), 0
    )
    origins, vectors = correction_field(matrix)
    assert origins.shape == vectors.shape == (len(matrix), 2)
    free = np.array([c == "free" for c in matrix.constraints])
    assert np.abs(origins[free]).max() < np.abs(origins[~free]).max()
    path = plot_corrections(matrix, tmp_path / "field.png")
    import matplotlib.image

    assert matplotlib.image.imread(path).shape[0] > 100


def test_bad_input_gives_clear_errors():
    oracle = oracle_for("sweep", "mug", "paintbrush", "perfect")
    plan = source_plan("sweep", "paintbrush")
    with pytest.raises(ValueError, match="NaN"):
        oracle.collect(Plan(plan.times, np.full_like(plan.poses, np.nan), plan.keyframe_times))
    with pytest.raises(ValueError, match="at least one keyframe"):
        oracle.collect(Plan(plan.times, plan.poses, np.zeros(0)))
    with pytest.raises(ValueError, match="Plan"):
        oracle.collect(plan.poses)
    env = ToolTransferEnv(task="sweep", tool="mug", control_mode="ee_pose")
    with pytest.raises(ValueError, match="valid tools"):
        CorrectionOracle(env, "spoon")
    with pytest.raises(ValueError, match="valid teachers"):
        CorrectionOracle(env, "paintbrush", "lazy")
    with pytest.raises(ValueError, match="ee_pose"):
        CorrectionOracle(ToolTransferEnv(task="sweep", tool="mug"), "paintbrush")


def test_the_default_teacher_is_minimal_effort_and_same_seed_gives_the_same_matrix():
    plan = source_plan("hammer", "paintbrush", seed=2)
    env = ToolTransferEnv(task="hammer", tool="mug", control_mode="ee_pose")
    oracle = CorrectionOracle(env, "paintbrush")
    assert isinstance(oracle.teacher, MinimalEffortTeacher)
    first = oracle.collect(plan, seed=2)
    assert first.teacher["kind"] == "minimal-effort"
    assert first == oracle_for("hammer", "mug", "paintbrush", DEFAULT_TEACHER).collect(plan, 2)
    assert not np.array_equal(first.corrected, oracle.collect(plan, seed=3).corrected)
    # Tooltip-position rows: the mug's tooltip is on the paintbrush's, up to Eq. 3 noise.
    position = np.array([c == "position" for c in first.constraints])
    true_offset = tools.true_transform("hammer", "paintbrush", "mug")
    mug_tip = env.unwrapped.scene.tool.tooltip_in_tcp("hammer")
    target = geo.compose(first.original[position], geo.compose(true_offset, mug_tip))
    placed = geo.compose(first.corrected[position], mug_tip)
    assert geo.position_distance(placed, target).max() < 0.03


@pytest.mark.slow
def test_the_default_teacher_is_competent_in_the_18_within_task_cells():
    """Seed 1 here; ``python -m tooltransfer_env.benchmarks.studies.competence`` runs seeds 0-4."""
    tasks, sources, replacements = zip(*within_task_cells(), strict=True)
    results = parallel_map(competence, tasks, sources, replacements, [1] * len(tasks))
    passed = [result for result in results if result.performance >= 0.85]
    assert len(passed) == 18, [r for r in results if r.performance < 0.85]


def test_an_unsafe_transit_keyframe_is_moved_the_least_to_a_safe_pose():
    demo = demonstrate("hammer", "spatula", seed=0)
    poses = demo.keyframe_poses.copy()
    mug_tip = tools.get("mug").tooltip_in_tcp("hammer")
    poses[1, 2] -= geo.compose(poses[1], mug_tip)[2] + 0.01  # the mug 1 cm into the table
    plan = TaskModel(poses, demo.keyframe_times, demo.constraints).plan()
    exact = TeacherSettings(minimal_effort=True)
    oracle = oracle_for("hammer", "mug", "spatula", exact)
    matrix = oracle.collect(plan, seed=0)
    assert matrix.constraints[1] == "free" and matrix.corrected_mask[1]
    info = matrix.teacher["keyframe_info"][1]
    assert info["transit_problem"].startswith("in contact with") and info["transit_safe"]
    env = oracle.env.unwrapped
    env.reset(seed=0)
    assert TransitSafety(env).problem(matrix.corrected[1], env.data) is None
    assert geo.position_distance(matrix.corrected[1], matrix.original[1]) < 0.15
    assert not matrix.corrected_mask[[0, -1]].any()  # safe transit poses are left alone
