"""Synthetic correction matrices shaped like the paper's Fig. 3, for tests and benchmarks.

Both structures are built from a built-in tool's real task tooltips, read from the tool
registry when called (``tools.get(name).tooltip_in_tcp(task)``), so they follow the tools'
designs.  The tool held during the corrections (``tool``) replaces ``source_tool``; X is the
true EE-frame transform between them (:func:`tooltransfer_env.tools.ground_truth.true_transform`).

* ``"orientation"`` (Fig. 3a): the teacher puts the new tooltip where the old one was and
  slides it along its working surface (tooltip y axis) by up to :data:`SLIDE` - the
  orientation is shared, the positions spread along a line.
* ``"tooltip"`` (Fig. 3b): the teacher puts the new tooltip where the old one was and turns
  the tool about it by up to :data:`REVOLVE` about a random axis - the EE revolves about the
  tooltip, whose position in the original EE frame is the centre of rotation.

On top of either: K = 7-12 keyframes (the paper's demonstration lengths) at random workspace
positions with one random orientation per matrix plus 2° per-axis jitter; 0-50 % of them
confirmed unchanged (``corrected_mask`` False, label ``"free"``); the ``paper`` teacher's
per-axis noise (Eq. 3); each corrected row an outlier with probability 0.1 (the teacher's
wrong grab).  Every draw comes from the generator passed in.
"""

from __future__ import annotations

from collections.abc import Iterator, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from tooltransfer_env import geometry as geo
from tooltransfer_env import tools
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.corrections.teachers import TeacherSettings, teacher_settings
from tooltransfer_env.geometry import Array
from tooltransfer_env.tasks import TASKS
from tooltransfer_env.tools.ground_truth import true_transform
from tooltransfer_env.validation import check_choice

STRUCTURES = ("orientation", "tooltip")
"""Fig. 3a (orientation constraint) and Fig. 3b (tooltip constraint)."""
KEYFRAMES = (7, 12)
"""Fewest and most keyframes of a matrix (the paper's demonstrations had 7-12)."""
MAX_UNCORRECTED = 0.5
"""Largest fraction of keyframes confirmed without a correction."""
OUTLIER_PROBABILITY = 0.1
"""Chance that a corrected row is a wrong grab."""
SLIDE = 0.03
"""Largest slide (m) of the tooltip along its working surface (Fig. 3a)."""
REVOLVE = np.radians(30.0)
"""Largest turn (rad) of the tool about its tooltip (Fig. 3b)."""
JITTER = np.radians(2.0)
"""Per-axis std (rad) of the keyframes' orientation about the matrix's one orientation."""
TEACHER = "paper"
"""The teacher profile whose noise and outlier sizes are used."""
_WORKSPACE = (np.array([0.35, -0.2, 0.1]), np.array([0.65, 0.2, 0.3]))


@dataclass(frozen=True)
class SyntheticMatrix:
    """A correction matrix with the answers it was built from."""

    corrections: CorrectionMatrix
    structure: str
    task: str
    source_tool: str
    tool: str
    outliers: NDArray[np.intp]
    """Rows drawn as wrong grabs."""
    true_t_hat: Array
    """Eq. 4's t̂ of the noise-free consistent corrections (mean of their p_t, m)."""
    true_r_hat: Array
    """Eq. 4's r̂ of the true transform (the shared rotation of Fig. 3a)."""
    true_centre: Array
    """The source tooltip in the original EE frame: Fig. 3b's centre of rotation (m)."""
    settings: TeacherSettings
    """The teacher settings whose noise and wrong grabs the matrix carries."""

    @property
    def uncorrected(self) -> NDArray[np.intp]:
        """Rows confirmed without a correction."""
        return np.flatnonzero(~self.corrections.corrected_mask)

    @property
    def consistent(self) -> NDArray[np.intp]:
        """Corrected rows that are not outliers: what a model should keep."""
        rows = np.flatnonzero(self.corrections.corrected_mask)
        return np.setdiff1d(rows, self.outliers)


def synthetic_matrix(
    rng: np.random.Generator,
    structure: str,
    task: str,
    source_tool: str,
    tool: str,
    keyframes: int | None = None,
    teacher: str | TeacherSettings = TEACHER,
    outlier_probability: float = OUTLIER_PROBABILITY,
    jitter: float = JITTER,
) -> SyntheticMatrix:
    """One matrix of ``structure`` for ``tool`` replacing ``source_tool`` on ``task``.

    ``keyframes`` defaults to a random K in :data:`KEYFRAMES`; ``teacher`` (a profile name or
    settings) gives the noise and outlier sizes.  With ``jitter`` > 0 the Fig. 3a positions
    leave their line by up to jitter × the tool offset (Eq. 4 adds t̂ in the world frame).
    """
    check_choice("structure", structure, STRUCTURES)
    check_choice("task", task, TASKS)
    settings = teacher_settings(teacher)
    count = int(rng.integers(KEYFRAMES[0], KEYFRAMES[1] + 1)) if keyframes is None else keyframes
    held = tools.get(tool).tooltip_in_tcp(task)
    offset = true_transform(task, source_tool, tool)
    base = geo.random_quat(rng)
    turns = geo.quat_from_rotvec(rng.normal(0.0, jitter, (count, 3)))
    original = geo.make_pose(rng.uniform(*_WORKSPACE, (count, 3)), geo.multiply(turns, base))
    if structure == "orientation":
        slides = rng.uniform(-SLIDE, SLIDE, count)
        moves = geo.make_pose(
            slides[:, None] * [0.0, 1.0, 0.0], np.tile(geo.IDENTITY_QUAT, (count, 1))
        )
    else:
        axes = rng.normal(size=(count, 3))
        turns = geo.quat_from_axis_angle(axes, rng.uniform(-REVOLVE, REVOLVE, count))
        moves = geo.make_pose(np.zeros((count, 3)), turns)
    # Move the tool about its tooltip frame: EE ∘ X ∘ T_r ∘ move ∘ T_r⁻¹.
    about_tooltip = geo.compose(geo.compose(held, moves), geo.inverse(held))
    ideal = geo.compose(geo.compose(original, offset), about_tooltip)
    mask = np.ones(count, dtype=bool)
    mask[
        rng.choice(count, int(rng.integers(0, int(MAX_UNCORRECTED * count) + 1)), replace=False)
    ] = False
    outliers = np.flatnonzero(mask & (rng.random(count) < outlier_probability))
    corrected = _noisy(rng, ideal, settings.position_sigma, settings.rotation_sigma)
    for row in outliers:
        corrected[row] = _wrong_grab(rng, corrected[row], settings)
    corrected[~mask] = original[~mask]
    label = "orientation" if structure == "orientation" else "position"
    consistent = np.setdiff1d(np.flatnonzero(mask), outliers)
    ideal_translations = ideal[consistent, :3] - original[consistent, :3]
    true_t_hat = ideal_translations.mean(axis=0) if consistent.size else np.zeros(3)
    return SyntheticMatrix(
        CorrectionMatrix(
            original,
            corrected,
            task=task,
            source_tool=source_tool,
            replacement_tool=tool,
            corrected_mask=mask,
            constraints=tuple(label if kept else "free" for kept in mask),
            teacher={"synthetic": structure, "profile": TEACHER},
        ),
        structure,
        task,
        source_tool,
        tool,
        outliers,
        true_t_hat,
        offset[3:].copy(),
        tools.get(source_tool).tooltip_in_tcp(task)[:3].copy(),
        settings,
    )


def suite(
    seed: int,
    per_cell: int,
    tool_names: Sequence[str] | None = None,
    teacher: str | TeacherSettings = TEACHER,
    outlier_probability: float = OUTLIER_PROBABILITY,
    jitter: float = JITTER,
) -> Iterator[SyntheticMatrix]:
    """``per_cell`` matrices of each structure for every (tool, task), seeded by ``seed``.

    Each tool (default: the built-in ones, whatever else is registered) is held in turn; its
    source tools cycle through the other built-in tools.
    """
    rng = np.random.default_rng(seed)
    names = tuple(tools.BUILTIN_TOOLS if tool_names is None else tool_names)
    others = {name: [other for other in tools.BUILTIN_TOOLS if other != name] for name in names}
    for structure in STRUCTURES:
        for tool in names:
            for task in TASKS:
                for index in range(per_cell):
                    source = others[tool][index % len(others[tool])]
                    yield synthetic_matrix(
                        rng,
                        structure,
                        task,
                        source,
                        tool,
                        None,
                        teacher,
                        outlier_probability,
                        jitter,
                    )


def _noisy(rng: np.random.Generator, poses: Array, position: float, rotation: float) -> Array:
    """Eq. 3's per-axis noise: world-frame position and a pre-multiplied rotation vector."""
    turn = geo.quat_from_rotvec(rng.normal(0.0, rotation, (len(poses), 3)))
    return geo.make_pose(
        poses[:, :3] + rng.normal(0.0, position, (len(poses), 3)),
        geo.canonical(geo.multiply(turn, poses[:, 3:])),
    )


def _wrong_grab(rng: np.random.Generator, pose: Array, settings: TeacherSettings) -> Array:
    """The teacher's outlier: up to ``outlier_position`` per axis and ``outlier_rotation``."""
    position = pose[:3] + rng.uniform(-1, 1, 3) * settings.outlier_position
    turn = geo.quat_from_axis_angle(
        rng.normal(size=3), rng.uniform(-1, 1) * settings.outlier_rotation
    )
    return geo.make_pose(position, geo.canonical(geo.multiply(turn, pose[3:])))
