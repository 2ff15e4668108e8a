"""Learners that see the tools: the context form, the tool-aware baseline, and no leakage."""

import dataclasses

import numpy as np
import pytest
from cell_records import failed, scored, write_cells

from tooltransfer_env import geometry as geo
from tooltransfer_env import tools
from tooltransfer_env.baselines import BUILTIN_LEARNERS, ToolAwareTransfer, load_learner
from tooltransfer_env.baselines.tool_aware import free_in_front, tilts
from tooltransfer_env.benchmarks.studies import tool_aware_cells
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.learners import (
    Contacts,
    CorrectedTask,
    RigidOffsetTransform,
    TaskDemonstration,
    ToolObservation,
    TransferContext,
    takes_context,
)
from tooltransfer_env.learners.observe import sample_surface, transfer_context
from tooltransfer_env.skills.demos import demonstrate, task_model

# --- the context form is told apart by fit's signature --------------------------------------


class _Old:
    def fit(self, corrections):
        return corrections


class _New:
    def fit(self, corrections, context):
        return context


class _Keyword:
    def fit(self, corrections, *, context=None):
        return context


def test_takes_context_reads_the_signature():
    assert not takes_context(_Old())
    assert takes_context(_New())
    assert takes_context(_Keyword())
    assert not takes_context(object())  # no fit at all
    assert takes_context(ToolAwareTransfer())
    context_learners = {"tool-aware", "part-matching", "surface-search", "shape-only"}
    assert all(takes_context(load_learner(name)) for name in context_learners)
    assert not any(
        takes_context(load_learner(name))
        for name in BUILTIN_LEARNERS
        if name not in context_learners
    )


def test_context_type_has_no_ground_truth_field():
    """No field could carry a tool's name, tooltip frames or a true transform."""
    allowed = {
        TransferContext: {
            "source",
            "replacement",
            "same_task",
            "demonstration",
            "contacts",
            "corrected_tasks",
        },
        CorrectedTask: {"demonstration", "source_contacts", "replacement_contacts"},
        ToolObservation: {"vertices", "faces", "points", "normals", "mass"},
        TaskDemonstration: {"times", "poses", "keyframe_times", "constraints"},
        Contacts: {"points", "normals", "times"},
    }
    for kind, names in allowed.items():
        assert {f.name for f in dataclasses.fields(kind)} == names


# --- the tool-aware baseline on synthetic tools ------------------------------------------------


def _box(center, size):
    """Vertices and faces of an axis-aligned box (outward normals)."""
    corners = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    vertices = np.asarray(center) + (corners - 0.5) * np.asarray(size)
    faces = np.array(
        [
            [0, 1, 3], [0, 3, 2], [4, 6, 7], [4, 7, 5],  # -x, +x
            [0, 4, 5], [0, 5, 1], [2, 3, 7], [2, 7, 6],  # -y, +y
            [0, 2, 6], [0, 6, 4], [1, 5, 7], [1, 7, 3],  # -z, +z
        ]
    )  # fmt: skip
    return vertices, faces


def _observation(vertices, faces, seed=0):
    points, normals = sample_surface(vertices, faces, 1500, np.random.default_rng(seed))
    return ToolObservation(vertices, faces, points, normals, 0.2)


def _corrections(offset, rng, count=8, noise=0.004):
    """Corrections whose rows all agree on the EE-frame offset, with noise and one outlier."""
    positions = rng.uniform([0.3, -0.3, 0.1], [0.6, 0.3, 0.4], (count, 3))
    quats = rng.normal(size=(count, 4))
    quats = geo.canonical(quats / np.linalg.norm(quats, axis=1, keepdims=True))
    original = np.concatenate([positions, quats], axis=1)
    corrected = geo.compose(original, offset)
    corrected[:, :3] += rng.normal(0.0, noise, (count, 3))
    corrected[-1, :3] += 0.2  # a wrong grab
    return CorrectionMatrix(original, corrected)


def _context(source, replacement, contacts):
    plan_poses = np.tile(geo.IDENTITY_POSE, (3, 1))
    demonstration = TaskDemonstration([0.0, 1.0, 2.0], plan_poses, [0.0, 2.0], ("free", "position"))
    return TransferContext(source, replacement, False, demonstration, contacts)


def test_tool_aware_moves_the_working_point_onto_the_source_contacts():
    """A stick whose far end works; the replacement is the same stick held 4 cm further back.

    The corrections teach that offset 1 cm short along the stick; the contacts on the source's
    end face (off every axis of the gripper frame: the stick points along (1, 1, 0.5)) fix it.
    Along the face the working point is ambiguous, so only the error along its normal is.
    """
    rng = np.random.default_rng(3)
    vertices, faces = _box([0.0, 0.0, 0.1], [0.03, 0.03, 0.2])
    turn = geo.quat_from_matrix(_rotation_to([0.0, 0.0, 1.0], [1.0, 1.0, 0.5]))
    source_vertices = geo.rotate(turn, vertices)
    held_back = geo.make_pose(geo.rotate(turn, [0.0, 0.0, -0.04]), geo.IDENTITY_QUAT)
    replacement_vertices = geo.transform_points(held_back, source_vertices)
    source = _observation(source_vertices, faces)
    replacement = _observation(replacement_vertices, faces, seed=1)
    end = geo.rotate(turn, [0.0, 0.0, 0.2])
    normal = geo.rotate(turn, [0.0, 0.0, 1.0])
    patch = end + geo.rotate(turn, rng.uniform(-0.01, 0.01, (40, 3)) * [1, 1, 0])
    contacts = Contacts(patch, np.tile(normal, (40, 1)) + rng.normal(0, 0.05, (40, 3)), np.ones(40))
    true_offset = geo.inverse(held_back)  # P ∘ X puts the replacement's end where the source's was
    biased = geo.compose(true_offset, geo.make_pose(-0.01 * normal, geo.IDENTITY_QUAT))
    corrections = _corrections(biased, rng)
    transform = ToolAwareTransfer().fit(corrections, _context(source, replacement, contacts))
    assert transform.diagnostics["model"] == "working-region"
    moved_end = geo.transform_points(transform.offset, geo.transform_points(held_back, end))
    assert np.linalg.norm(moved_end - end) < 0.004
    seed_end = geo.transform_points(biased, geo.transform_points(held_back, end))
    assert np.linalg.norm(seed_end - end) > 0.009  # the corrections alone were 1 cm off


def _rotation_to(a, b):
    a, b = np.asarray(a, float) / np.linalg.norm(a), np.asarray(b, float) / np.linalg.norm(b)
    axis, cos = np.cross(a, b), float(a @ b)
    skew = np.array([[0, -axis[2], axis[1]], [axis[2], 0, -axis[0]], [-axis[1], axis[0], 0]])
    return np.eye(3) + skew + skew @ skew / (1.0 + cos)


@pytest.mark.parametrize(
    ("contacts", "reason"),
    [
        (Contacts(np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0)), "touched nothing"),
        (
            Contacts(np.zeros((2, 3)), np.array([[0, 0, 1.0], [0, 0, -1.0]]), np.ones(2)),
            "cancel out",
        ),
    ],
)
def test_tool_aware_falls_back_to_the_correction_offset_without_usable_contacts(contacts, reason):
    rng = np.random.default_rng(0)
    vertices, faces = _box([0.0, 0.0, 0.1], [0.03, 0.03, 0.2])
    tool = _observation(vertices, faces)
    offset = geo.make_pose(
        [0.02, -0.01, 0.05], geo.quat_from_matrix(_rotation_to([0, 0, 1], [0, 1, 1]))
    )
    transform = ToolAwareTransfer().fit(_corrections(offset, rng), _context(tool, tool, contacts))
    assert isinstance(transform, RigidOffsetTransform)
    assert transform.diagnostics["model"] == "seed" and reason in transform.diagnostics["reason"]
    position, angle = geo.pose_distance(transform.offset, offset)
    assert position < 0.005 and angle < np.radians(3)


def test_free_in_front_rejects_a_face_covered_by_the_tool_itself():
    """Two parallel plates 2 cm apart: the inner faces are covered, the outer faces free."""
    low, low_faces = _box([0.0, 0.0, 0.0], [0.1, 0.1, 0.004])
    high, high_faces = _box([0.0, 0.0, 0.02], [0.1, 0.1, 0.004])
    vertices = np.concatenate([low, high])
    faces = np.concatenate([low_faces, high_faces + len(low)])
    cloud = _observation(vertices, faces)
    free = free_in_front(cloud.points, cloud.normals)
    central = np.all(np.abs(cloud.points[:, :2]) < 0.03, axis=1)
    up, down = cloud.normals[:, 2] > 0.9, cloud.normals[:, 2] < -0.9
    inner = central & ((up & (cloud.points[:, 2] < 0.01)) | (down & (cloud.points[:, 2] > 0.01)))
    outer = central & ((up & (cloud.points[:, 2] > 0.01)) | (down & (cloud.points[:, 2] < 0.01)))
    assert inner.sum() > 20 and outer.sum() > 20
    assert not free[inner].any() and free[outer].all()


def test_tilts_turn_directions_onto_the_target_even_when_opposite():
    target = np.array([0.0, 0.6, 0.8])
    directions = np.array([[1.0, 0.0, 0.0], [0.0, 0.6, 0.8], [0.0, -0.6, -0.8], [0.0, 0.0, 1.0]])
    turned = geo.rotate(tilts(directions, target), directions)
    np.testing.assert_allclose(turned, np.tile(target, (4, 1)), atol=1e-9)


# --- no leakage: tools stripped of their tooltips give the same context and outputs ------------


def _stripped(name: str) -> tools.Tool:
    """A copy of the tool with one meaningless tooltip for every task, under another name."""
    tool = tools.get(name)
    copy = dataclasses.replace(
        tool,
        name=f"{name}-untipped",
        tooltips={"none": geo.IDENTITY_POSE},
        task_tooltips=dict.fromkeys(tools.TASKS, "none"),
    )
    return tools.register(copy)


def _same(a, b) -> bool:
    if dataclasses.is_dataclass(a):
        return all(_same(getattr(a, f.name), getattr(b, f.name)) for f in dataclasses.fields(a))
    if isinstance(a, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b, strict=True))
    if isinstance(a, np.ndarray):
        return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()
    return a == b


@pytest.mark.slow
def test_no_tooltip_metadata_reaches_a_learner():
    """Context and every learner's transformed plan are byte-identical without tooltip data.

    ``ground-truth`` is left out: it is the upper bound that reads the true transform.
    """
    source, replacement, task = "hammer", "mug", "sweep"
    plan = task_model(demonstrate(task, source, seed=1)).plan()
    rng = np.random.default_rng(1)
    offset = geo.make_pose(
        [0.05, -0.02, 0.1], geo.quat_from_matrix(_rotation_to([0, 0, 1], [1, 0, 1]))
    )
    corrections = _corrections(offset, rng, count=10)
    hook_plan = task_model(demonstrate("hook", source, seed=1)).plan()
    env = ToolTransferEnv(task="hook", tool=replacement, control_mode="ee_pose")
    hook_matrix = CorrectionOracle(env, source).collect(hook_plan, seed=1)
    corrected = [(hook_matrix, hook_plan)]
    with_tips = transfer_context(
        tools.get(source), tools.get(replacement), task, plan, corrected, 1, True
    )
    without = transfer_context(
        _stripped(source), _stripped(replacement), task, plan, corrected, 1, True
    )
    assert len(with_tips.contacts.points) > 20  # the demonstration did touch the pom-poms
    (hook,) = with_tips.corrected_tasks
    assert len(hook.source_contacts.points) > 0  # the hammer's demonstration pulled the box
    assert len(hook.replacement_contacts.points) > 0  # so did the mug, corrected
    assert _same(with_tips, without)
    for name in BUILTIN_LEARNERS:
        if name == "ground-truth":
            continue
        outputs = []
        for context in (with_tips, without):
            learner = load_learner(name)
            fitted = (
                learner.fit(corrections, context)
                if takes_context(learner)
                else learner.fit(corrections)
            )
            outputs.append(fitted.apply(plan.poses).tobytes())
        assert outputs[0] == outputs[1], name


def test_shape_only_ignores_the_corrections_within_a_task_too():
    """Two matrices that disagree give one transform: the context's, seeded by the identity."""
    vertices, faces = _box([0.0, 0.0, 0.1], [0.03, 0.03, 0.2])
    tool = _observation(vertices, faces)
    contacts = Contacts([[0.0, 0.0, 0.2]] * 3, [[0.0, 0.0, 1.0]] * 3, [1.0, 1.1, 1.2])
    context = dataclasses.replace(_context(tool, tool, contacts), same_task=True)
    shape_only = load_learner("shape-only")
    near = geo.make_pose([0.03, 0.0, 0.02], geo.IDENTITY_QUAT)
    far = geo.make_pose([-0.2, 0.1, 0.0], geo.IDENTITY_QUAT)
    fits = [shape_only.fit(_corrections(o, np.random.default_rng(5)), context) for o in (near, far)]
    assert fits[0].diagnostics["model"] == "working-region"
    np.testing.assert_array_equal(fits[0].offset, fits[1].offset)
    assert np.linalg.norm(fits[0].offset[:3]) < 0.01  # the same tool, held alike: ~identity


def test_tool_aware_keeps_the_correction_offset_within_a_task():
    rng = np.random.default_rng(2)
    vertices, faces = _box([0.0, 0.0, 0.1], [0.03, 0.03, 0.2])
    tool = _observation(vertices, faces)
    offset = geo.make_pose([0.03, 0.0, 0.02], geo.IDENTITY_QUAT)
    contacts = Contacts([[0.0, 0.0, 0.2]], [[0.0, 0.0, 1.0]], [1.0])
    context = dataclasses.replace(_context(tool, tool, contacts), same_task=True)
    transform = ToolAwareTransfer().fit(_corrections(offset, rng), context)
    assert transform.diagnostics["model"] == "seed"
    assert "target task itself" in transform.diagnostics["reason"]


def test_the_cell_table_pairs_the_learners_and_measures_the_chosen_point(tmp_path, capsys):
    """benchmarks/tool_aware_cells: per-cell pairs, the ±0.05 counts, the chosen point's
    distance to the demo task's true tooltip (TCP frame), and records it must skip."""
    tooltip = tools.get("mug").tooltip_in_tcp("hammer")[:3]

    def record(learner, seed, performance, similar, point=None, demo="hammer"):
        return scored(
            f"{demo}/spatula/hook/mug/{learner}/{seed}",
            performance,
            {} if point is None else {"chosen_point": list(point)},
            {"tooltip_similar": similar},
            transform_error_mm=10.0 * (seed + 1),
        )

    lines = [
        record("tool-aware", 0, 1.0, True, tooltip + np.array([0.0, 0.03, 0.04])),  # 50 mm
        record("rigid-offset", 0, 0.5, True),
        record("tool-aware", 1, 0.2, False, tooltip),
        record("rigid-offset", 1, 0.23, False),  # within ±0.05: neither better nor worse
        record("tool-aware", 2, 1.0, False, tooltip),  # no rigid-offset record: skipped
        failed("hammer/spatula/hook/mug/rigid-offset/3"),
        record("tool-aware", 4, 1.0, False, tooltip, demo="hook"),  # within-task: skipped
    ]
    write_cells(tmp_path, lines)
    cells = tool_aware_cells.paired_cells(tmp_path)
    assert len(cells) == 2
    text = tool_aware_cells.table(cells)
    assert "| tooltip-similar | 1 | 1.000 | 0.500 | 1 / 0 | 50 mm | 10 / 10 mm |" in text
    assert "| not similar | 1 | 0.200 | 0.230 | 0 / 0 | 0 mm | 20 / 20 mm |" in text
    assert "| spatula → mug, hook→hammer | 2 |" in text
    with pytest.raises(SystemExit):
        tool_aware_cells.main([str(tmp_path), "--learner", "part-matchin"])
    assert (
        "no across-task cell ran both part-matchin and rigid-offset; the learners in "
        f"{tmp_path}: rigid-offset, tool-aware" in capsys.readouterr().err
    )
