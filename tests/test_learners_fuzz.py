"""Fuzzing: no learner raises on any valid matrix; malformed input is a clear ValueError."""

import json

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from tooltransfer_env import geometry as geo
from tooltransfer_env.baselines import BUILTIN_LEARNERS, GroundTruthTransform
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.learners import IdentityTransform, ToolTransform

SHAPES = ("random", "repeated", "unchanged", "tiny", "parallel", "mostly-free", "far", "flipped")


def learners():
    built = {name: factory() for name, factory in BUILTIN_LEARNERS.items()}
    built["ground-truth"] = GroundTruthTransform(geo.make_pose([0.1, 0, 0.05], [1, 0.2, 0, 0]))
    return built


LEARNERS = learners()


def build(shape, k, seed):
    rng = np.random.default_rng(seed)
    original = geo.make_pose(rng.uniform(-1, 1, (k, 3)), geo.random_quat(rng, k))
    if shape == "random":
        corrected = geo.make_pose(rng.uniform(-1, 1, (k, 3)), geo.random_quat(rng, k))
    elif shape == "repeated":
        original = np.repeat(original[:1], k, axis=0)
        corrected = np.repeat(
            geo.make_pose(rng.uniform(-1, 1, 3), geo.random_quat(rng))[None], k, 0
        )
    elif shape == "unchanged":
        corrected = original.copy()
    elif shape == "tiny":
        corrected = original + np.concatenate([rng.normal(0, 1e-13, (k, 3)), np.zeros((k, 4))], 1)
    elif shape == "parallel":
        corrected = geo.make_pose(original[:, :3] + rng.normal(0, 0.05, (k, 3)), original[:, 3:])
    elif shape == "mostly-free":
        corrected = original.copy()
        corrected[0] = geo.make_pose(rng.uniform(-1, 1, 3), geo.random_quat(rng))
    elif shape == "far":
        corrected = geo.make_pose(rng.uniform(-1e3, 1e3, (k, 3)), geo.random_quat(rng, k))
    else:  # "flipped": the same rotations written with the opposite quaternion sign
        corrected = original.copy()
        corrected[:, 3:] *= -1
        corrected[:, :3] += 0.01
    return CorrectionMatrix(original, corrected)


@settings(max_examples=60, deadline=None)
@given(st.sampled_from(SHAPES), st.integers(1, 12), st.integers(0, 2**32 - 1))
def test_no_learner_raises_on_a_valid_matrix(shape, k, seed):
    matrix = build(shape, k, seed)
    for name, learner in LEARNERS.items():
        transform = learner.fit(matrix)
        assert isinstance(transform, ToolTransform), name
        json.dumps(transform.diagnostics, allow_nan=False)
        moved = transform.apply(matrix.original)
        assert moved.shape == matrix.original.shape and np.all(np.isfinite(moved)), name
        if isinstance(transform, IdentityTransform) and name != "no-tf":
            assert transform.diagnostics["reason"], name


@settings(max_examples=60, deadline=None)
@given(
    st.integers(1, 12),
    st.integers(0, 2**32 - 1),
    st.sampled_from([np.nan, np.inf, -np.inf]),
    st.integers(0, 13),
)
def test_malformed_rows_are_a_clear_value_error(k, seed, bad_value, column):
    matrix = build("random", k, seed)
    corrected = matrix.corrected.copy()
    row = seed % k
    if column < 7:
        corrected[row, column] = bad_value
        expected = "NaN or inf"
    else:
        corrected[row, 3:] *= 1.0 + 1e-3 * (column - 6)  # no longer unit length
        expected = "not unit length"
    try:
        CorrectionMatrix(matrix.original, corrected)
    except ValueError as error:
        assert expected in str(error)
    else:
        raise AssertionError("malformed matrix was accepted")
