"""The learner protocol, the three transforms, the simple baselines and the learner registry."""

import doctest
import json

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tooltransfer_env import geometry as geo
from tooltransfer_env import learners
from tooltransfer_env.baselines import (
    BUILTIN_LEARNERS,
    GroundTruthTransform,
    MeanCorrection,
    NoTransform,
    RigidOffset,
    TransferByCorrection,
    load_learner,
)
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import (
    IdentityTransform,
    Learner,
    PaperTransform,
    RigidOffsetTransform,
    ToolTransform,
)


def scipy_rotation(quat):
    return Rotation.from_quat(np.roll(quat, -1))


def random_matrix(seed=0, k=6):
    rng = np.random.default_rng(seed)
    original = geo.make_pose(rng.uniform(0.3, 0.6, (k, 3)), geo.random_quat(rng, k))
    corrected = geo.make_pose(
        original[:, :3] + rng.normal(0, 0.02, (k, 3)), geo.random_quat(rng, k)
    )
    return CorrectionMatrix(original, corrected)


def test_module_docstring_example_runs():
    result = doctest.testmod(learners, raise_on_error=False)
    assert result.attempted >= 8 and result.failed == 0


def test_paper_transform_is_eq4_with_the_hamilton_product():
    rng = np.random.default_rng(3)
    poses = geo.make_pose(rng.uniform(-1, 1, (5, 3)), geo.random_quat(rng, 5))
    t_hat, r_hat = np.array([0.01, -0.02, 0.05]), geo.random_quat(rng)
    out = PaperTransform(t_hat, r_hat).apply(poses)
    np.testing.assert_allclose(out[:, :3], poses[:, :3] + t_hat, atol=1e-15)
    for pose, result in zip(poses, out, strict=True):
        expected = scipy_rotation(pose[3:]) * scipy_rotation(r_hat)  # r_a ⊗ r̂
        assert (expected.inv() * scipy_rotation(result[3:])).magnitude() < 1e-9
    single = PaperTransform(t_hat, r_hat).apply(poses[2])
    assert single.shape == (7,)
    np.testing.assert_allclose(single, out[2])


def test_paper_differences_reproduce_each_correction():
    matrix = random_matrix(1)
    translations, rotations = PaperTransform.differences(matrix)
    for i in range(len(matrix)):
        mapped = PaperTransform(translations[i], rotations[i]).apply(matrix.original[i])
        np.testing.assert_allclose(mapped[:3], matrix.corrected[i, :3], atol=1e-12)
        assert geo.quat_angle(mapped[3:], matrix.corrected[i, 3:]) < 1e-7


def test_rigid_offset_transform_composes_in_the_ee_frame():
    rng = np.random.default_rng(4)
    poses = geo.make_pose(rng.uniform(-1, 1, (4, 3)), geo.random_quat(rng, 4))
    offset = geo.make_pose([0.1, -0.05, 0.2], geo.random_quat(rng))
    out = RigidOffsetTransform(offset).apply(poses)
    for pose, result in zip(poses, out, strict=True):
        rotation = scipy_rotation(pose[3:])
        np.testing.assert_allclose(result[:3], pose[:3] + rotation.apply(offset[:3]), atol=1e-12)
        expected = rotation * scipy_rotation(offset[3:])
        assert (expected.inv() * scipy_rotation(result[3:])).magnitude() < 1e-9
    matrix = random_matrix(2)
    offsets = RigidOffsetTransform.offsets(matrix)
    for i in range(len(matrix)):
        mapped = RigidOffsetTransform(offsets[i]).apply(matrix.original[i])
        np.testing.assert_allclose(mapped[:3], matrix.corrected[i, :3], atol=1e-12)


def test_transforms_validate_inputs_and_diagnostics():
    identity = IdentityTransform({"value": np.float64(2.5), "rows": np.arange(3)})
    assert identity.diagnostics == {"value": 2.5, "rows": [0, 1, 2]}
    json.dumps(identity.diagnostics)
    with pytest.raises(ValueError, match="JSON-serializable"):
        IdentityTransform({"bad": object()})
    with pytest.raises(ValueError, match="NaN"):
        identity.apply([0, 0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match=r"\(7,\) or \(T, 7\)"):
        identity.apply(np.tile(geo.IDENTITY_POSE, (2, 2, 1)))
    with pytest.raises(ValueError, match="shape"):
        PaperTransform([0, 0], geo.IDENTITY_QUAT)
    with pytest.raises(ValueError, match="zero norm"):
        PaperTransform([0, 0, 0], [0, 0, 0, 0])
    with pytest.raises(TypeError):
        ToolTransform()  # abstract: a transform must implement _apply


def test_every_builtin_is_a_learner_and_names_match_the_benchmark():
    assert set(BUILTIN_LEARNERS) >= {
        "no-tf",
        "linear",
        "rotation",
        "best-fit",
        "rigid-offset",
        "ground-truth",
    }
    for name in BUILTIN_LEARNERS:
        assert isinstance(load_learner(name), Learner), name
    assert load_learner("best-fit").model == "best-fit"
    assert load_learner("rotation").model == "rotation"


def test_load_learner_by_module_and_class():
    learner = load_learner("tooltransfer_env.baselines.rigid_offset:RigidOffset")
    assert isinstance(learner, RigidOffset)
    for spec, message in [
        ("magic", "unknown learner 'magic'; valid learners: no-tf, linear"),
        ("no_such_module_xyz:Learner", "cannot import 'no_such_module_xyz'.*best-fit"),
        ("tooltransfer_env.baselines:Missing", "has no 'Missing'.*rigid-offset"),
        ("tooltransfer_env.geometry:Rotation", "without arguments"),
        ("tooltransfer_env.corrections:CorrectionMatrix", "without arguments"),
        ("collections:OrderedDict", "no fit"),
    ]:
        with pytest.raises(ValueError, match=message):
            load_learner(spec)


def test_no_transform_is_identity_and_fit_rejects_other_types():
    matrix = random_matrix(5)
    transform = NoTransform().fit(matrix)
    np.testing.assert_array_equal(transform.apply(matrix.original), matrix.original)
    assert transform.diagnostics == {"learner": "no-tf", "model": "identity"}
    for learner in (NoTransform(), TransferByCorrection(), RigidOffset(), MeanCorrection()):
        with pytest.raises(ValueError, match="fits a CorrectionMatrix"):
            learner.fit(matrix.original)


def test_ground_truth_ignores_the_correction_values():
    rng = np.random.default_rng(6)
    offset = geo.make_pose([0.0, 0.03, 0.12], geo.random_quat(rng))
    truth = GroundTruthTransform(offset, description="test geometry")
    first = truth.fit(random_matrix(7))
    second = truth.fit(random_matrix(8))
    poses = random_matrix(9).original
    np.testing.assert_array_equal(first.apply(poses), second.apply(poses))
    np.testing.assert_allclose(first.apply(poses), geo.compose(poses, offset), atol=1e-15)
    assert first.diagnostics["learned"] is False
    assert "upper bound" in first.diagnostics["note"]
    with pytest.raises(ValueError, match="needs the matrix's task"):
        GroundTruthTransform().fit(random_matrix(7))


def test_mean_correction_averages_the_differences():
    matrix = random_matrix(10)
    transform = MeanCorrection(use_metadata=False).fit(matrix)
    translations, rotations = PaperTransform.differences(matrix)
    np.testing.assert_allclose(transform.t_hat, translations.mean(axis=0), atol=1e-15)
    assert geo.quat_angle(transform.r_hat, geo.average_quaternions(rotations)) < 1e-9
