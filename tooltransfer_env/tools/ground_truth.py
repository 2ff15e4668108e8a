"""Ground-truth transforms between tools, and the paper's tooltip-similarity criterion.

With ``T = grasp ∘ tooltip`` the pose of a task's tooltip in the TCP frame, commanding the
end-effector (TCP) pose ``P`` puts the tooltip at ``P ∘ T``.  The transform ``X`` that lets
a replacement tool reproduce a source tool's tooltip pose is therefore pure geometry:
``P ∘ X ∘ T_r = P ∘ T_s`` for every ``P``, so ``X = T_s ∘ T_r⁻¹``.

Across tasks (paper Sec. 5.4.2 and Fig. 10c), a transform learned on task 1 can serve task 2
when the relation between the two tooltips a tool uses is the same on both tools.  The
relation is the rotation of task 2's tooltip in task 1's tooltip frame; it does not depend on
the grasp.  The two relations agree exactly when the rotation parts of the two tasks' true
transforms agree — the angle between the relations *is* the angle between those rotations.
"""

from __future__ import annotations

import numpy as np

from tooltransfer_env import geometry
from tooltransfer_env.tools.registry import resolve
from tooltransfer_env.tools.tool import Tool

DEFAULT_SIMILAR_TOLERANCE_DEG = 30.0
"""Default angle (deg) within which two tooltip relations count as the same.

The paper judged "the same relative orientation" by eye and states no angle.  For the
built-in tools the angles between relations are either below 5° (same layout, small shape
differences such as a tapered bristle face) or above 55° (different layouts), so any
tolerance from 5° to 55° selects the same subset; 30° sits in the middle of that gap, and a
30° rotation error is about what the tasks tolerate (a hook still catches the box, a face
still meets the peg top).
"""


def true_transform(task: str, source: Tool | str, replacement: Tool | str) -> np.ndarray:
    """The EE-frame transform ``X`` with ``P ∘ X`` (replacement) ≡ ``P`` (source) for ``task``.

    Commanding ``P ∘ X`` with the replacement tool puts its ``task`` tooltip exactly where
    the source tool's ``task`` tooltip is under ``P``, for every EE pose ``P``.
    """
    source, replacement = resolve(source), resolve(replacement)
    return geometry.compose(
        source.tooltip_in_tcp(task), geometry.inverse(replacement.tooltip_in_tcp(task))
    )


def tooltip_relation(tool: Tool | str, task1: str, task2: str) -> np.ndarray:
    """Rotation (unit quaternion) of ``task2``'s tooltip in the frame of ``task1``'s tooltip."""
    tool = resolve(tool)
    first, second = tool.tooltip(task1), tool.tooltip(task2)
    return geometry.canonical(geometry.multiply(geometry.conjugate(first[3:]), second[3:]))


def tooltip_relation_angle(
    source: Tool | str, replacement: Tool | str, task1: str, task2: str
) -> float:
    """Angle (deg) between the two tools' tooltip relations for ``(task1, task2)``."""
    angle = geometry.quat_angle(
        tooltip_relation(source, task1, task2), tooltip_relation(replacement, task1, task2)
    )
    return float(np.degrees(angle))


def tooltip_similar(
    source: Tool | str,
    replacement: Tool | str,
    task1: str,
    task2: str,
    tolerance_deg: float = DEFAULT_SIMILAR_TOLERANCE_DEG,
) -> bool:
    """Paper Fig. 10c: whether the two tools relate their ``task1`` and ``task2`` tooltips alike.

    True when the tooltip relations agree within ``tolerance_deg`` (default
    :data:`DEFAULT_SIMILAR_TOLERANCE_DEG`).
    """
    if not 0.0 <= tolerance_deg <= 180.0:
        raise ValueError(f"tolerance_deg must be in [0, 180]; got {tolerance_deg}")
    return tooltip_relation_angle(source, replacement, task1, task2) <= tolerance_deg
