"""Property tests for the quaternion and pose algebra in tooltransfer_env.geometry."""

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays
from scipy.spatial.transform import Rotation

from tooltransfer_env import geometry as g

finite = st.floats(-10.0, 10.0, allow_nan=False, allow_infinity=False)
vectors = arrays(np.float64, 3, elements=finite)
raw_quats = arrays(np.float64, 4, elements=st.floats(-1, 1)).filter(
    lambda q: np.linalg.norm(q) > 1e-3
)
quats = raw_quats.map(lambda q: q / np.linalg.norm(q))
poses = st.tuples(vectors, quats).map(lambda vq: np.concatenate(vq))


def same_rotation(q1, q2, atol=1e-9):
    return np.isclose(abs(np.dot(q1, q2)), 1.0, atol=atol)


@given(quats, quats, quats)
def test_hamilton_product_is_associative(a, b, c):
    left = g.multiply(g.multiply(a, b), c)
    right = g.multiply(a, g.multiply(b, c))
    np.testing.assert_allclose(left, right, atol=1e-12)


@given(quats, vectors)
def test_rotate_matches_scipy_and_sandwich_product(q, v):
    expected = Rotation.from_quat(np.roll(q, -1)).apply(v)
    np.testing.assert_allclose(g.rotate(q, v), expected, atol=1e-9)
    sandwich = g.multiply(g.multiply(q, np.concatenate([[0.0], v])), g.conjugate(q))
    np.testing.assert_allclose(sandwich[1:], expected, atol=1e-9)
    assert sandwich[0] == pytest.approx(0.0, abs=1e-9)


@given(quats, quats)
def test_product_order_matches_scipy_composition(a, b):
    expected = Rotation.from_quat(np.roll(a, -1)) * Rotation.from_quat(np.roll(b, -1))
    assert same_rotation(g.multiply(a, b), g.from_scipy(expected))


@given(poses, poses, poses)
def test_pose_composition_is_associative(a, b, c):
    left = g.compose(g.compose(a, b), c)
    right = g.compose(a, g.compose(b, c))
    np.testing.assert_allclose(left[:3], right[:3], atol=1e-9)
    assert same_rotation(left[3:], right[3:])


@given(poses)
def test_pose_inverse(p):
    for identity in (g.compose(p, g.inverse(p)), g.compose(g.inverse(p), p)):
        np.testing.assert_allclose(identity[:3], 0.0, atol=1e-9)
        assert same_rotation(identity[3:], g.IDENTITY_QUAT)


@given(poses, vectors)
def test_transform_points_matches_matrix(p, v):
    expected = g.quat_to_matrix(p[3:]) @ v + p[:3]
    np.testing.assert_allclose(g.transform_points(p, v), expected, atol=1e-9)


@given(quats)
def test_scipy_round_trip(q):
    assert same_rotation(g.from_scipy(g.to_scipy(q)), q)
    np.testing.assert_allclose(g.to_scipy(q).as_matrix(), g.quat_to_matrix(q), atol=1e-9)
    assert same_rotation(g.quat_from_matrix(g.quat_to_matrix(q)), q)


@given(quats)
def test_rotvec_round_trip(q):
    rotvec = g.quat_to_rotvec(q)
    # At exactly π the axis sign is arbitrary, so compare magnitudes and rotations.
    assert np.linalg.norm(rotvec) == pytest.approx(g.to_scipy(q).magnitude(), abs=1e-7)
    assert same_rotation(g.quat_from_rotvec(rotvec), q)


@given(quats, st.integers(1, 8), st.booleans())
def test_average_of_identical_quaternions_is_that_quaternion(q, n, flip):
    stack = np.tile(q, (n, 1))
    if flip:  # q and -q are the same rotation; the average must not care
        stack[::2] *= -1
    assert same_rotation(g.average_quaternions(stack), q)


@given(quats, vectors.filter(lambda v: np.linalg.norm(v) > 1e-3), st.floats(0.01, 1.0))
def test_average_of_symmetric_set_is_its_centre(q, axis, angle):
    offset_plus = g.quat_from_axis_angle(axis, angle)
    offset_minus = g.quat_from_axis_angle(axis, -angle)
    stack = np.stack([g.multiply(q, offset_plus), g.multiply(q, offset_minus)])
    assert same_rotation(g.average_quaternions(stack), q, atol=1e-7)


@given(quats, quats, st.floats(0, 1))
def test_slerp_endpoints_and_angle(a, b, t):
    assert same_rotation(g.slerp(a, b, 0.0), a)
    assert same_rotation(g.slerp(a, b, 1.0), b)
    total = g.quat_angle(a, b)
    np.testing.assert_allclose(g.quat_angle(a, g.slerp(a, b, t)), t * total, atol=1e-6)


@settings(max_examples=25)
@given(st.integers(1, 5))
def test_functions_vectorize_over_leading_axes(n):
    rng = np.random.default_rng(n)
    a = g.make_pose(rng.normal(size=(n, 3)), g.random_quat(rng, n))
    b = g.make_pose(rng.normal(size=(n, 3)), g.random_quat(rng, n))
    batched = g.compose(a, b)
    assert batched.shape == (n, 7)
    for i in range(n):
        np.testing.assert_allclose(batched[i], g.compose(a[i], b[i]))
    pos, ang = g.pose_distance(a, b)
    assert pos.shape == ang.shape == (n,)


def test_distances():
    a = np.array([0, 0, 0, 1, 0, 0, 0.0])
    b = g.make_pose([0.3, 0.4, 0.0], g.quat_from_axis_angle([0, 0, 1], 0.5))
    pos, ang = g.pose_distance(a, b)
    assert pos == pytest.approx(0.5)
    assert ang == pytest.approx(0.5)


@pytest.mark.parametrize(
    ("func", "value", "message"),
    [
        (g.as_pose, [0, 0, 0, 1, 0, 0], "shape"),
        (g.as_pose, [0, 0, np.nan, 1, 0, 0, 0], "NaN or inf"),
        (g.as_pose, [0, 0, 0, np.inf, 0, 0, 0], "NaN or inf"),
        (g.as_pose, [0, 0, 0, 0, 0, 0, 0], "zero norm"),
        (g.as_quat, [[1, 0, 0]], "shape"),
        (g.as_unit_quat, [2, 0, 0, 0], "not unit"),
        (g.average_quaternions, np.zeros((0, 4)), "N >= 1"),
    ],
)
def test_bad_input_raises_value_error(func, value, message):
    with pytest.raises(ValueError, match=message):
        func(value)
