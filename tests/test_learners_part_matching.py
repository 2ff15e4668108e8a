"""The part-matching learner: it keeps the source's relation between its working parts."""

import numpy as np
import pytest

from tooltransfer_env import geometry as geo
from tooltransfer_env.baselines import PartMatchingTransfer, ToolAwareTransfer
from tooltransfer_env.benchmarks.grid.pipeline import pooled
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import (
    Contacts,
    CorrectedTask,
    TaskDemonstration,
    ToolObservation,
    TransferContext,
)
from tooltransfer_env.learners.observe import sample_surface

NONE = Contacts(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
DEMONSTRATION = TaskDemonstration(
    [0.0, 1.0, 2.0], np.tile(geo.IDENTITY_POSE, (3, 1)), [0.0, 2.0], ("free", "position")
)


def _box(low, high, points=6000, seed=0):
    """A box tool from corner ``low`` to ``high`` (m), its surface sampled densely."""
    low, high = np.asarray(low, float), np.asarray(high, float)
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    vertices = low + corners * (high - low)
    faces = np.array(
        [
            [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5],  # -x, +x
            [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],  # -y, +y
            [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],  # -z, +z
        ]
    )  # fmt: skip
    cloud, normals = sample_surface(vertices, faces, points, np.random.default_rng(seed))
    return ToolObservation(vertices, faces, cloud, normals, 0.2)


def _touch(point, normal, count=5):
    return Contacts(np.tile(point, (count, 1)), np.tile(normal, (count, 1)), np.arange(count))


def _corrections(offset, seed=0, count=8):
    """Rows that agree on the EE-frame ``offset``, with 3 mm noise."""
    rng = np.random.default_rng(seed)
    positions = rng.uniform([0.3, -0.3, 0.1], [0.6, 0.3, 0.4], (count, 3))
    quats = rng.normal(size=(count, 4))
    original = np.concatenate([positions, geo.canonical(quats)], axis=1)
    original[:, 3:] /= np.linalg.norm(original[:, 3:], axis=1, keepdims=True)
    corrected = geo.compose(original, offset)
    corrected[:, :3] += rng.normal(0.0, 0.003, (count, 3))
    return CorrectionMatrix(original, corrected)


# A thin source plate works the correction task with its +x face and the target task with its
# -x face, 6 mm behind: opposite parts (α = 180°), as a paintbrush's two bristle faces.
SOURCE = _box([-0.003, -0.03, -0.03], [0.003, 0.03, 0.03])
CORRECTION_PART = _touch([0.003, 0.0, 0.0], [1.0, 0.0, 0.0])
TARGET_PART = _touch([-0.003, 0.0, 0.0], [-1.0, 0.0, 0.0])
# The replacement is a 20 cm bar held so that the corrections (no offset) put its +x end face
# where the plate's was; its face opposite that one is its far end.
BAR = _box([-0.197, -0.01, -0.01], [0.003, 0.01, 0.01])


def _context(source_contacts=CORRECTION_PART, target=TARGET_PART, same_task=False, tasks=1):
    corrected = CorrectedTask(DEMONSTRATION, source_contacts, NONE)
    return TransferContext(SOURCE, BAR, same_task, DEMONSTRATION, target, (corrected,) * tasks)


def test_part_matching_turns_the_opposite_face_to_the_work_where_tool_aware_turns_a_side():
    """α = 180°: the bar's far end face, not the side face nearest the correction offset."""
    corrections = _corrections(geo.IDENTITY_POSE)
    matched = PartMatchingTransfer().fit(corrections, _context())
    assert matched.diagnostics["model"] == "part-relation"
    assert matched.diagnostics["relations_deg"]["0"] == pytest.approx(180.0)
    np.testing.assert_allclose(matched.diagnostics["chosen_normal"], [-1.0, 0.0, 0.0], atol=1e-9)
    # The far end face moves onto the target part: 19.4 cm forward along x.
    far_end = geo.transform_points(matched.offset, np.array([[-0.197, 0.0, 0.0]]))[0]
    np.testing.assert_allclose(far_end[0], -0.003, atol=0.003)
    aware = ToolAwareTransfer().fit(corrections, _context())
    assert abs(aware.diagnostics["chosen_normal"][0]) < 0.5  # a side face, 90° from the work


def test_part_matching_keeps_the_correction_offset_within_a_task():
    offset = geo.make_pose([0.02, 0.0, 0.01], geo.IDENTITY_QUAT)
    transform = PartMatchingTransfer().fit(_corrections(offset), _context(same_task=True))
    assert transform.diagnostics["model"] == "seed"
    np.testing.assert_allclose(transform.offset[:3], offset[:3], atol=0.005)


@pytest.mark.parametrize(
    ("context", "reason"),
    [
        (None, "no context given"),
        (_context(target=NONE), "target task's demonstration touched nothing"),
        (_context(source_contacts=NONE), "no correction task's demonstration touched anything"),
        (_context(tasks=2), "observed 2 corrected tasks for 1 correction matrices"),
        (
            _context(target=Contacts([[0, 0, 0], [0, 0, 0]], [[1, 0, 0], [-1, 0, 0]], [0, 1])),
            "target task's demonstration touched nothing",  # normals that cancel give no part
        ),
    ],
)
def test_part_matching_falls_back_to_the_correction_offset_saying_why(context, reason):
    offset = geo.make_pose([0.02, 0.0, 0.01], geo.IDENTITY_QUAT)
    transform = PartMatchingTransfer().fit(_corrections(offset), context)
    assert transform.diagnostics["model"] == "seed"
    assert reason in transform.diagnostics["reason"]
    np.testing.assert_allclose(transform.offset[:3], offset[:3], atol=0.005)


def test_part_matching_rejects_an_empty_list_of_matrices():
    with pytest.raises(ValueError, match="at least one correction matrix"):
        PartMatchingTransfer().fit_tasks([], _context())


def test_part_matching_works_from_the_correction_task_whose_part_is_most_like_the_target():
    """Two tasks' corrections: the one whose source part faces as the target's is the seed."""
    unlike = CorrectedTask(DEMONSTRATION, CORRECTION_PART, NONE)  # 180° from the target part
    alike = CorrectedTask(DEMONSTRATION, _touch([-0.003, 0.0, 0.01], [-1.0, 0.0, 0.0]), NONE)
    context = TransferContext(SOURCE, BAR, False, DEMONSTRATION, TARGET_PART, (unlike, alike))
    far = geo.make_pose([0.05, 0.0, 0.0], geo.IDENTITY_QUAT)
    transform = PartMatchingTransfer().fit_tasks(
        [_corrections(far, seed=1), _corrections(geo.IDENTITY_POSE, seed=2)], context
    )
    assert transform.diagnostics["seed_task"] == 1
    assert transform.diagnostics["relations_deg"]["1"] == pytest.approx(0.0, abs=1e-6)


def test_pooled_matrices_keep_every_row_and_drop_the_keyframe_clock():
    first = CorrectionMatrix(
        np.tile(geo.IDENTITY_POSE, (2, 1)),
        np.tile(geo.IDENTITY_POSE, (2, 1)),
        keyframe_times=[0.0, 1.0],
        corrected_mask=[True, False],
    )
    second = CorrectionMatrix(
        np.tile(geo.IDENTITY_POSE, (3, 1)),
        np.tile(geo.IDENTITY_POSE, (3, 1)),
        keyframe_times=[0.0, 0.5, 2.0],
        corrected_mask=[False, True, True],
    )
    both = pooled([first, second])
    assert len(both) == 5
    assert both.keyframe_times is None
    assert both.corrected_mask.tolist() == [True, False, False, True, True]
    assert pooled([first]) is first
