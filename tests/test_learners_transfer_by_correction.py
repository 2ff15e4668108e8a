"""Transfer by correction (paper Sec. 4) on synthetic correction matrices with known answers.

The matrices are built here from the geometry each model describes: an *orientation
constraint* (one EE-frame rotation offset, translation offsets spread along a line) and a
*tooltip constraint* (the corrected EE revolves about the tooltip, here held on its approach
axis +z; tooltips off that axis are in tests/test_learners_synthetic.py).  The original
keyframes point the gripper down with a few degrees of orientation change, as along a task.
Teacher noise is per-axis Gaussian in the world frame (paper Eq. 3): 1 mm and 0.5°.
"""

import numpy as np
import pytest

from tooltransfer_env import geometry as geo
from tooltransfer_env.baselines.ransac import iterations
from tooltransfer_env.baselines.transfer_by_correction import TransferByCorrection
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import IdentityTransform, PaperTransform

SEEDS = range(8)
APPROACH = np.array([0.0, 0.0, 1.0])
GRIPPER_DOWN = geo.quat_from_axis_angle([1.0, 0.0, 0.0], np.pi)
ROTATION_OFFSET = geo.quat_from_axis_angle([0.3, 1.0, 0.2], np.radians(25.0))
TOOLTIP = 0.18 * APPROACH  # the source tool's tooltip in the original EE frame
RADIUS = 0.15  # the replacement tool's EE-to-tooltip distance
SIGMA_POSITION, SIGMA_ROTATION = 0.001, np.radians(0.5)


def keyframes(rng, k):
    """Original EE poses over the workspace, gripper down, ~3° of orientation change."""
    tilt = geo.quat_from_rotvec(rng.normal(0.0, np.radians(2.0), (k, 3)))
    return geo.make_pose(
        rng.uniform([0.35, -0.2, 0.1], [0.65, 0.2, 0.3], (k, 3)), geo.multiply(tilt, GRIPPER_DOWN)
    )


def with_noise(rng, poses, sigma_position=SIGMA_POSITION, sigma_rotation=SIGMA_ROTATION):
    noise = geo.quat_from_rotvec(rng.normal(0.0, sigma_rotation, (len(poses), 3)))
    return geo.make_pose(
        poses[:, :3] + rng.normal(0.0, sigma_position, (len(poses), 3)),
        geo.canonical(geo.multiply(noise, poses[:, 3:])),
    )


def wrong_grab(rng, pose):
    """A teacher who grabbed the arm wrongly: up to 10 cm and 17-57° off."""
    turn = geo.quat_from_axis_angle(rng.normal(size=3), rng.uniform(0.3, 1.0))
    return geo.make_pose(pose[:3] + rng.uniform(-0.1, 0.1, 3), geo.multiply(turn, pose[3:]))


def orientation_constraint(rng, k=10, outliers=0.0):
    """Returns the matrix, the true rotation offset, the true translations and outlier rows."""
    original = keyframes(rng, k)
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    translations = np.array([0.02, -0.03, 0.04]) + rng.uniform(-0.06, 0.06, (k, 1)) * direction
    ideal = geo.make_pose(
        original[:, :3] + translations, geo.multiply(original[:, 3:], ROTATION_OFFSET)
    )
    corrected = with_noise(rng, ideal)
    bad = rng.choice(k, round(outliers * k), replace=False)
    for row in bad:
        corrected[row] = wrong_grab(rng, corrected[row])
        # a wrong grab this large is always > 2 cm (2ε) off the line
        offset = corrected[row, :3] - original[row, :3] - translations.mean(axis=0)
        assert np.linalg.norm(offset - (offset @ direction) * direction) > 0.02
    return CorrectionMatrix(original, corrected), translations, bad


def tooltip_error(original, corrected):
    """Eq. 18 of a correction about the true centre, computed independently of the code."""
    in_original = geo.relative(original, corrected)
    start, ray = in_original[:3], geo.rotate(in_original[3:], APPROACH)
    along = (TOOLTIP - start) @ ray
    if along <= 0:
        return np.inf
    return (np.linalg.norm(TOOLTIP - start - along * ray) / along) ** 2


def tooltip_constraint(rng, k=10, outliers=0.0):
    """Returns the matrix and the outlier rows; the centre is TOOLTIP, the radius RADIUS."""
    original = keyframes(rng, k)
    axes = np.cross(APPROACH, rng.normal(size=(k, 3)))  # turn about the tooltip, ⟂ approach
    turns = geo.quat_from_axis_angle(axes, np.radians(rng.uniform(-35.0, 35.0, k)))
    about_tooltip = geo.make_pose(TOOLTIP - RADIUS * geo.rotate(turns, APPROACH), turns)
    corrected = with_noise(rng, geo.compose(original, about_tooltip))
    bad = rng.choice(k, round(outliers * k), replace=False)
    for row in bad:
        candidate = wrong_grab(rng, corrected[row])
        while tooltip_error(original[row], candidate) < 0.5:  # clearly outside ε = 0.25
            candidate = wrong_grab(rng, corrected[row])
        corrected[row] = candidate
    return CorrectionMatrix(original, corrected), bad


def linear_errors(transform, translations, bad):
    """(rotation error °, translation error mm) against the consistent corrections."""
    good = np.setdiff1d(np.arange(len(translations)), bad)
    angle = np.degrees(geo.quat_angle(transform.r_hat, ROTATION_OFFSET))
    return angle, 1000 * np.linalg.norm(transform.t_hat - translations[good].mean(axis=0))


def centre_error(transform):
    return 1000 * np.linalg.norm(np.array(transform.diagnostics["parameters"]["centre"]) - TOOLTIP)


def test_ransac_iterations_follow_eq5():
    # k = log(0.01) / log(1 - 0.5^n): 16.0 -> 17 for n = 2, 34.5 -> 35 for n = 3
    assert (iterations(2), iterations(3)) == (17, 35)
    transform = TransferByCorrection("best-fit").fit(
        tooltip_constraint(np.random.default_rng(0))[0]
    )
    assert transform.diagnostics["iterations"] == {"linear": 17, "rotation": 35}


@pytest.mark.parametrize("seed", SEEDS)
def test_linear_model_recovers_an_orientation_constraint(seed):
    matrix, translations, bad = orientation_constraint(np.random.default_rng(seed))
    linear = TransferByCorrection("linear", seed=seed).fit(matrix)
    angle, distance = linear_errors(linear, translations, bad)
    assert angle < 1.0 and distance < 2.0
    assert linear.diagnostics["inliers"] == list(range(10))
    # Eq. 27: Δ_linear is the spread of the offsets along their line
    spread = np.ptp(
        (translations - translations.mean(axis=0)) @ linear.diagnostics["parameters"]["direction"]
    )
    assert linear.diagnostics["delta_linear"] == pytest.approx(spread, abs=0.005)  # + noise
    best = TransferByCorrection("best-fit", seed=seed).fit(matrix)
    assert best.diagnostics["model"] == "linear"
    assert "did not revolve" in best.diagnostics["models"]["rotation"]["failure"]
    np.testing.assert_array_equal(best.t_hat, linear.t_hat)


@pytest.mark.parametrize("seed", SEEDS)
def test_rotational_model_recovers_a_tooltip_constraint(seed):
    matrix, _ = tooltip_constraint(np.random.default_rng(seed))
    rotation = TransferByCorrection("rotation", seed=seed).fit(matrix)
    parameters = rotation.diagnostics["parameters"]
    assert centre_error(rotation) < 5.0
    assert parameters["radius"] == pytest.approx(RADIUS, abs=0.005)
    np.testing.assert_allclose(parameters["tooltip"], RADIUS * APPROACH, atol=0.01)
    # Eq. 4 with the sampled (t̂, r̂) puts the held tooltip where the source tooltip was
    inliers = rotation.diagnostics["inliers"]
    mean_orientation = geo.average_quaternions(matrix.original[inliers, 3:])
    original = geo.make_pose([0.5, 0.0, 0.2], mean_orientation)
    moved = rotation.apply(original)
    placed = geo.transform_points(moved, parameters["tooltip"])
    assert np.linalg.norm(placed - geo.transform_points(original, TOOLTIP)) < 0.005


def test_best_fit_picks_the_model_of_the_constraint():
    """Eq. 26 compares Δ_linear (m) with Δ_rotation (unitless), so it is not infallible.

    On tooltip data a subset of half the corrections can lie near a line whose range is
    below Δ_rotation; over 100 seeds of this data that happened once (seed 7).
    """
    seeds = range(20)
    on_orientation = [
        TransferByCorrection(seed=s).fit(orientation_constraint(np.random.default_rng(s))[0])
        for s in seeds
    ]
    on_tooltip = [
        TransferByCorrection(seed=s).fit(tooltip_constraint(np.random.default_rng(s))[0])
        for s in seeds
    ]
    assert all(t.diagnostics["model"] == "linear" for t in on_orientation)
    assert sum(t.diagnostics["model"] == "rotation" for t in on_tooltip) >= 18


@pytest.mark.parametrize("seed", SEEDS)
def test_thirty_percent_outliers_stay_within_twice_the_tolerances(seed):
    rng = np.random.default_rng(100 + seed)
    matrix, translations, bad = orientation_constraint(rng, outliers=0.3)
    linear = TransferByCorrection("linear", seed=seed).fit(matrix)
    angle, distance = linear_errors(linear, translations, bad)
    assert angle < 2.0 and distance < 4.0
    assert not set(bad) & set(linear.diagnostics["inliers"])
    matrix, bad = tooltip_constraint(rng, outliers=0.3)
    rotation = TransferByCorrection("rotation", seed=seed).fit(matrix)
    assert centre_error(rotation) < 10.0
    assert not set(bad) & set(rotation.diagnostics["inliers"])


def test_same_seed_gives_the_identical_transform():
    matrix, _ = tooltip_constraint(np.random.default_rng(11), outliers=0.3)
    poses = keyframes(np.random.default_rng(12), 20)
    runs = [TransferByCorrection("best-fit", seed=4).fit(matrix) for _ in range(2)]
    learner = TransferByCorrection("best-fit", seed=4)
    runs += [learner.fit(matrix), learner.fit(matrix)]
    for run in runs[1:]:
        assert run.t_hat.tobytes() == runs[0].t_hat.tobytes()
        assert run.r_hat.tobytes() == runs[0].r_hat.tobytes()
        assert run.diagnostics == runs[0].diagnostics
        assert run.apply(poses).tobytes() == runs[0].apply(poses).tobytes()


def assert_identity_fallback(transform, reason):
    assert isinstance(transform, IdentityTransform)
    assert transform.diagnostics["fallback"] == "identity"
    assert reason in transform.diagnostics["reason"]


def test_too_few_corrections_give_the_identity_with_a_reason():
    matrix, _, _ = orientation_constraint(np.random.default_rng(3), k=2)
    assert_identity_fallback(
        TransferByCorrection("rotation").fit(matrix), "fewer than the sample size n = 3"
    )
    best = TransferByCorrection("best-fit").fit(matrix)
    assert best.diagnostics["model"] == "linear"
    assert "rotation model failed" in best.diagnostics["selection"]
    single = CorrectionMatrix(matrix.original[:1], matrix.corrected[:1])
    assert_identity_fallback(TransferByCorrection("best-fit").fit(single), "n = 2")


def test_identical_corrections():
    matrix, _, _ = orientation_constraint(np.random.default_rng(4))
    unchanged = CorrectionMatrix(matrix.original, matrix.original)
    for model in ("linear", "rotation", "best-fit"):
        assert_identity_fallback(TransferByCorrection(model).fit(unchanged), "nothing to learn")
    # one correction repeated: the EE does not revolve, and the linear model is a single point
    repeated = CorrectionMatrix(
        np.repeat(matrix.original[:1], 8, axis=0), np.repeat(matrix.corrected[:1], 8, axis=0)
    )
    assert_identity_fallback(TransferByCorrection("rotation").fit(repeated), "did not revolve")
    best = TransferByCorrection("best-fit").fit(repeated)
    assert best.diagnostics["model"] == "linear"
    assert best.diagnostics["parameters"]["direction"] is None
    assert best.diagnostics["delta_linear"] == 0.0
    moved = best.apply(matrix.original[0])
    np.testing.assert_allclose(moved[:3], matrix.corrected[0, :3], atol=1e-12)
    assert geo.quat_angle(moved[3:], matrix.corrected[0, 3:]) < 1e-7


def test_corrections_sharing_one_rotation_give_the_identity_with_a_reason():
    rng = np.random.default_rng(5)
    original = keyframes(rng, 9)
    spread = rng.uniform(-0.05, 0.05, (9, 1)) * np.array([1.0, 0.0, 0.0])
    corrected = geo.make_pose(
        original[:, :3] + spread, geo.multiply(original[:, 3:], ROTATION_OFFSET)
    )
    transform = TransferByCorrection("rotation").fit(CorrectionMatrix(original, corrected))
    assert_identity_fallback(transform, "every sample was degenerate: 0 of 3 rows turned")


def test_nan_rows_are_rejected_before_any_learner_runs():
    matrix, _, _ = orientation_constraint(np.random.default_rng(6))
    corrected = matrix.corrected.copy()
    corrected[4, 2] = np.nan
    with pytest.raises(ValueError, match=r"NaN or inf in rows \[4\]"):
        CorrectionMatrix(matrix.original, corrected)


def test_constructor_rejects_bad_arguments():
    with pytest.raises(ValueError, match="valid models: best-fit, linear, rotation"):
        TransferByCorrection("quadratic")
    with pytest.raises(ValueError, match="min_rotation must be in"):
        TransferByCorrection(min_rotation=-1.0)
    with pytest.raises(ValueError, match="max_radius > 0"):
        TransferByCorrection(max_radius=0.0)


def test_differences_convention_used_by_both_models():
    # a single exact correction, repeated with small changes, is reproduced by Eq. 4
    matrix, _, _ = orientation_constraint(np.random.default_rng(8))
    linear = TransferByCorrection("linear").fit(matrix)
    translations, rotations = PaperTransform.differences(matrix)
    np.testing.assert_allclose(linear.t_hat, translations.mean(axis=0), atol=1e-12)
    assert geo.quat_angle(linear.r_hat, geo.average_quaternions(rotations)) < 1e-9
