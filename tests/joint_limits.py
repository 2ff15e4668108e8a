"""Whether arm joint values respect the arm's joint limits."""

import numpy as np


def within_limits(arm, q, tolerance=1e-9) -> bool:
    """Whether joint values ``q`` respect the limits of the limited joints of ``arm``."""
    lower, upper = arm.ranges[:, 0] - tolerance, arm.ranges[:, 1] + tolerance
    inside = (q >= lower) & (q <= upper)
    return bool(np.all(inside | ~arm.limited))
