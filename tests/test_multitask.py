"""Vectorizing across tasks: padded common observations in a real AsyncVectorEnv."""

import gymnasium as gym
import numpy as np
import pytest

import tooltransfer_env  # noqa: F401 - registers the ids
from tooltransfer_env.envs.multitask import CommonObservation, make_multitask_vec

SPECS = [
    {"id": "ToolTransfer/Hook-v2", "tool": "mug"},
    {"id": "ToolTransfer/Sweep-v2", "tool": "mug"},
    {"id": "ToolTransfer/Hammer-v2", "tool": "scrub-brush"},
]


def test_async_vector_env_over_three_tasks_steps_with_each_tasks_own_state():
    envs = make_multitask_vec(SPECS)
    try:
        observations, _ = envs.reset(seed=0)
        assert observations.shape == (3, 51 + 3)
        np.testing.assert_array_equal(observations[:, -3:], np.eye(3))  # the task one-hots
        single = gym.make("ToolTransfer/Hammer-v2", tool="scrub-brush")
        alone, _ = single.reset(seed=2)  # the vector env seeds env i with seed + i
        np.testing.assert_array_equal(observations[2, :26], alone)
        assert not observations[2, 26:51].any()  # padding
        observations, rewards, *_ = envs.step(envs.action_space.sample())
        assert observations.shape == (3, 54) and np.isfinite(rewards).all()
    finally:
        envs.close()


def test_wrong_inputs_say_what_to_fix():
    with pytest.raises(ValueError, match="obs_mode='state'"):
        CommonObservation(gym.make("ToolTransfer/Hook-v2", obs_mode="both"), 51, ["hook"])
    with pytest.raises(ValueError, match="smaller than"):
        CommonObservation(gym.make("ToolTransfer/Sweep-v2"), 28, ["sweep"])
    with pytest.raises(ValueError, match="not among"):
        CommonObservation(gym.make("ToolTransfer/Sweep-v2"), 51, ["hook"])
    with pytest.raises(ValueError, match="specs"):
        make_multitask_vec([])
