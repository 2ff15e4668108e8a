"""RigidOffset (beyond the paper): recovers X from C_b = C_a ∘ X with noise and outliers."""

import numpy as np
import pytest

from tooltransfer_env import geometry as geo
from tooltransfer_env.baselines import MeanCorrection, RigidOffset
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import IdentityTransform, RigidOffsetTransform

OFFSET = geo.make_pose([0.06, -0.01, -0.07], geo.quat_from_axis_angle([0.2, 1.0, -0.4], 0.7))


def keyframes(rng, k):
    """EE poses over the workspace whose orientations differ by up to ~60°."""
    turn = geo.quat_from_rotvec(rng.normal(0.0, np.radians(20.0), (k, 3)))
    down = geo.quat_from_axis_angle([1.0, 0.0, 0.0], np.pi)
    return geo.make_pose(
        rng.uniform([0.35, -0.2, 0.1], [0.65, 0.2, 0.3], (k, 3)), geo.multiply(turn, down)
    )


def teacher(rng, original, sigma_position, sigma_rotation, outliers=0.0):
    """C_a ∘ X plus world-frame per-axis noise (Eq. 3); some rows grabbed wrongly."""
    ideal = geo.compose(original, OFFSET)
    noise = geo.quat_from_rotvec(rng.normal(0.0, sigma_rotation, (len(ideal), 3)))
    corrected = geo.make_pose(
        ideal[:, :3] + rng.normal(0.0, sigma_position, (len(ideal), 3)),
        geo.multiply(noise, ideal[:, 3:]),
    )
    bad = rng.choice(len(ideal), round(outliers * len(ideal)), replace=False)
    for row in bad:
        turn = geo.quat_from_axis_angle(rng.normal(size=3), rng.uniform(0.3, 1.0))
        corrected[row] = geo.make_pose(
            corrected[row, :3] + rng.uniform(-0.1, 0.1, 3), geo.multiply(turn, corrected[row, 3:])
        )
    return corrected, bad


def offset_error(transform):
    position, angle = geo.pose_distance(transform.offset, OFFSET)
    return 1000 * float(position), float(np.degrees(angle))


@pytest.mark.parametrize(
    ("sigma_position", "sigma_rotation", "max_mm", "max_deg"),
    [(0.001, np.radians(0.5), 2.0, 1.0), (0.003, np.radians(1.5), 5.0, 2.0)],
)
@pytest.mark.parametrize("seed", range(6))
def test_recovers_a_known_offset_from_noisy_corrections_with_outliers(
    seed, sigma_position, sigma_rotation, max_mm, max_deg
):
    rng = np.random.default_rng(seed)
    original = keyframes(rng, 10)
    corrected, bad = teacher(rng, original, sigma_position, sigma_rotation, outliers=0.3)
    transform = RigidOffset().fit(CorrectionMatrix(original, corrected))
    assert isinstance(transform, RigidOffsetTransform)
    millimetres, degrees = offset_error(transform)
    assert millimetres < max_mm and degrees < max_deg
    assert not set(bad) & set(transform.diagnostics["inliers"])


def test_uses_constrained_reachable_keyframes_when_the_metadata_says_so():
    rng = np.random.default_rng(20)
    original = keyframes(rng, 10)
    corrected, _ = teacher(rng, original, 0.001, np.radians(0.5))
    constraints = ("free",) * 6 + ("position", "orientation", "position", "orientation")
    corrected[:6] = original[:6]  # free-transit keyframes are confirmed unchanged
    reachable = np.ones(10, dtype=bool)
    reachable[9] = False
    corrected[9, :3] += 0.05  # unreachable: the teacher confirmed the nearest reachable pose
    matrix = CorrectionMatrix(original, corrected, constraints=constraints, reachable=reachable)
    transform = RigidOffset().fit(matrix)
    assert transform.diagnostics["rows"] == [6, 7, 8]
    assert transform.diagnostics["selection"] == "constrained keyframes, reachable"
    assert offset_error(transform)[0] < 3.0
    # without the labels the six unchanged keyframes outvote the three corrections
    blind = RigidOffset(use_metadata=False).fit(matrix)
    assert geo.position_distance(blind.offset, geo.IDENTITY_POSE) < 1e-12
    by_mask = CorrectionMatrix(original, corrected, corrected_mask=np.arange(10) >= 6)
    assert RigidOffset().fit(by_mask).diagnostics["selection"] == "corrected keyframes"
    assert MeanCorrection().fit(matrix).diagnostics["rows"] == [6, 7, 8]


def test_degenerate_inputs():
    rng = np.random.default_rng(21)
    original = keyframes(rng, 6)
    corrected, _ = teacher(rng, original, 0.0, 0.0)
    single = RigidOffset().fit(CorrectionMatrix(original[:1], corrected[:1]))
    assert offset_error(single)[0] < 1e-9  # one exact correction determines X
    unchanged = RigidOffset().fit(CorrectionMatrix(original, original))
    assert isinstance(unchanged, IdentityTransform)
    assert "nothing to learn" in unchanged.diagnostics["reason"]
    scattered = geo.make_pose(rng.uniform(0, 1, (6, 3)), geo.random_quat(rng, 6))
    disagree = RigidOffset().fit(CorrectionMatrix(original, scattered))
    assert disagree.diagnostics["fallback"] == "identity"
    assert "corrections disagree" in disagree.diagnostics["reason"]
    all_free = CorrectionMatrix(original, corrected, constraints=("free",) * 6)
    assert "no rows selected" in RigidOffset().fit(all_free).diagnostics["reason"]
    with pytest.raises(ValueError, match="position_tolerance"):
        RigidOffset(position_tolerance=0.0)
