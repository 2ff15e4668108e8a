"""The tabletop workspace in front of the arm, and reachable TCP poses sampled in it.

Reach facts (spec §6, checked with this model): with the TCP pointing straight down the wrist
centre sits 0.256 m above the TCP and may be at most 0.617 m from the shoulder (0.2755 m up),
so top-down poses reach about 0.62 m out at table height; the far edge of the box below
(x = 0.7 m) needs an approach tilted towards the robot.
"""

from __future__ import annotations

import numpy as np

from tooltransfer_env.geometry import Array, rotate
from tooltransfer_env.robot.kinematics import ForwardKinematics

TABLETOP_BOUNDS: Array = np.array([[0.3, 0.7], [-0.3, 0.3], [0.02, 0.4]])
"""TCP position box (m): x, y, z rows of [low, high]; the table top is z = 0."""


def tabletop_targets(fk: ForwardKinematics, count: int, rng: np.random.Generator) -> Array:
    """``(count, 7)`` TCP poses of random joint values inside the tabletop workspace.

    Joint values are uniform within the limits (continuous joints over one turn); a draw is
    kept when its TCP lies in :data:`TABLETOP_BOUNDS` and approaches the table (the approach
    axis points downward). Every pose is reachable by construction.
    """
    if count < 1:
        raise ValueError(f"count must be >= 1; got {count}")
    arm = fk.arm
    low = np.where(arm.limited, arm.ranges[:, 0], 0.0)
    high = np.where(arm.limited, arm.ranges[:, 1], 2 * np.pi)
    targets = []
    while len(targets) < count:
        pose = fk.pose(rng.uniform(low, high))
        inside = np.all((pose[:3] >= TABLETOP_BOUNDS[:, 0]) & (pose[:3] <= TABLETOP_BOUNDS[:, 1]))
        if inside and rotate(pose[3:], [0.0, 0.0, 1.0])[2] < 0.0:
            targets.append(pose)
    return np.array(targets)
