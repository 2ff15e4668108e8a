"""ToolTransferEnv: registration, Gymnasium API checks, determinism, pickling, errors, rendering."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering (CI sets it too)

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import tooltransfer_env
from tooltransfer_env import geometry as geo
from tooltransfer_env import tasks, tools
from tooltransfer_env.envs import CONTROL_MODES, ENV_IDS, ToolTransferEnv, env_id
from tooltransfer_env.envs.tool_transfer import DELTA_POSITION, DELTA_ROTATION
from tooltransfer_env.tasks.base import REWARD_TERMS, SUCCESS_THRESHOLD, WORKING_SHARE_THRESHOLD

PAIR_IDS = [
    f"ToolTransfer/{t}-{tool}-v2"
    for t in ("Hook", "Sweep", "Hammer")
    for tool in ("Paintbrush", "Hammer", "Spatula", "Mug", "Scrub-Brush")
]


def test_every_task_and_task_tool_id_is_registered_on_import():
    assert tooltransfer_env.__version__
    expected = {
        "ToolTransfer/Hook-v2",
        "ToolTransfer/Sweep-v2",
        "ToolTransfer/Hammer-v2",
        *PAIR_IDS,
    }
    assert set(ENV_IDS) == expected
    assert expected <= set(gym.registry)
    assert env_id("sweep", "scrub-brush") == "ToolTransfer/Sweep-Scrub-Brush-v2"
    env = gym.make("ToolTransfer/Sweep-Mug-v2")
    assert env.unwrapped.scene.tool.name == "mug" and env.unwrapped.task.name == "sweep"
    assert env.spec.max_episode_steps == tasks.SweepTask.default_episode_steps
    assert gym.make("ToolTransfer/Hook-v2", tool="spatula").unwrapped.scene.tool.name == "spatula"


@pytest.mark.filterwarnings("ignore:.*Box observation space m.* value is .*infinity")
@pytest.mark.parametrize("env_name", sorted(ENV_IDS))
def test_check_env_passes(env_name):
    # Rendering is checked separately below: check_env's render check opens "human" viewers.
    check_env(gym.make(env_name).unwrapped, skip_render_check=True)


@pytest.mark.parametrize("mode", CONTROL_MODES)
@pytest.mark.parametrize("task", tasks.names())
def test_same_seed_gives_identical_rollouts_over_200_steps(task, mode):
    def rollout():
        env = ToolTransferEnv(task, "spatula", control_mode=mode)
        env.action_space.seed(5)
        observations, rewards, infos = [env.reset(seed=11)[0]], [], []
        for _ in range(200):
            observation, reward, _, _, info = env.step(env.action_space.sample())
            observations.append(observation)
            rewards.append(reward)
            infos.append(info)
        return observations, rewards, infos

    first, second = rollout(), rollout()
    np.testing.assert_array_equal(np.stack(first[0]), np.stack(second[0]))
    assert first[1] == second[1]
    for a, b in zip(first[2], second[2], strict=True):
        assert a.keys() == b.keys()
        for key in a:
            np.testing.assert_array_equal(a[key], b[key])
    assert np.ptp(np.stack(first[0])[:, :7], axis=0).max() > 1e-3  # the arm really moved


@pytest.mark.parametrize("task", tasks.names())
def test_different_seeds_give_different_initial_states_unless_fixed(task):
    env = ToolTransferEnv(task, "mug")
    first, second = env.reset(seed=1)[0], env.reset(seed=2)[0]
    assert not np.array_equal(first[21:], second[21:])  # task objects moved
    np.testing.assert_array_equal(first[:21], second[:21])  # the arm always starts at home
    fixed = ToolTransferEnv(task, "mug", randomize=False)
    np.testing.assert_array_equal(fixed.reset(seed=1)[0], fixed.reset(seed=2)[0])
    assert fixed.layout == fixed.task.nominal_layout()


def test_reset_reuses_the_compiled_model():
    env = ToolTransferEnv("sweep", "hammer")
    model = env.model
    env.reset(seed=0)
    env.reset(seed=1)
    assert env.model is model and ToolTransferEnv("sweep", "hammer").model is model


def test_pickle_round_trip_continues_identically():
    env = ToolTransferEnv("hook", "scrub-brush", control_mode="ee_delta")
    env.reset(seed=4)
    env.action_space.seed(0)
    actions = [env.action_space.sample() for _ in range(60)]
    for action in actions[:30]:
        env.step(action)
    clone = pickle.loads(pickle.dumps(env))
    np.testing.assert_array_equal(clone.data.qpos, env.data.qpos)
    for action in actions[30:]:
        a, b = env.step(action), clone.step(action)
        np.testing.assert_array_equal(a[0], b[0])
        assert a[1] == b[1]
    np.testing.assert_array_equal(env.reset()[0], clone.reset()[0])  # same RNG stream


@pytest.mark.parametrize("mode", CONTROL_MODES)
def test_reward_terms_sum_to_the_reward_and_info_has_the_scores(mode):
    env = ToolTransferEnv("sweep", "paintbrush", control_mode=mode)
    _, info = env.reset(seed=0)
    assert {"score", "performance", "success"} <= info.keys()
    for _ in range(5):
        _, reward, terminated, truncated, info = env.step(env.action_space.sample())
        terms = [info[f"reward_{name}"] for name in REWARD_TERMS]
        assert reward == pytest.approx(sum(terms))
        assert info["success"] == (
            info["performance"] >= SUCCESS_THRESHOLD
            and info["working_contact_share"] >= WORKING_SHARE_THRESHOLD
        )
        assert not terminated and not truncated


def test_direct_construction_truncates_at_max_episode_steps():
    env = ToolTransferEnv("hammer", "mug", control_mode="joint", max_episode_steps=3)
    env.reset(seed=0)
    home = env.scene.arm.home_ctrl
    assert [env.step(home)[3] for _ in range(3)] == [False, False, True]


@pytest.mark.parametrize("mode", CONTROL_MODES)
def test_nan_or_inf_actions_raise(mode):
    env = ToolTransferEnv("hammer", "hammer", control_mode=mode)
    env.reset(seed=0)
    for bad in (np.nan, np.inf, -np.inf):
        action = env.action_space.sample()
        action[0] = bad
        with pytest.raises(ValueError, match="NaN or inf"):
            env.step(action)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(3))


@pytest.mark.parametrize("mode", CONTROL_MODES)
def test_out_of_range_actions_are_clipped(mode):
    def after(action):  # the observation and the joint targets the action led to
        env = ToolTransferEnv("hammer", "hammer", control_mode=mode)
        env.reset(seed=0)
        return np.concatenate([env.step(action)[0], env.data.ctrl])

    space = ToolTransferEnv("hammer", "hammer", control_mode=mode).action_space
    inside = np.random.default_rng(0).uniform(space.low, space.high)
    outside = inside.copy()
    outside[0], outside[2] = space.high[0] + 5.0, space.low[2] - 5.0
    clipped = inside.copy()
    clipped[0], clipped[2] = space.high[0], space.low[2]
    np.testing.assert_array_equal(after(outside), after(clipped))
    assert not np.array_equal(after(outside), after(inside))


def test_ee_delta_moves_the_tcp_target_in_the_world_frame():
    env = ToolTransferEnv("hook", "mug", control_mode="ee_delta")
    env.reset(seed=0)
    start = env.tcp_pose()
    for _ in range(40):  # 40 steps of +x at half scale, then the arm settles on the target
        env.step(np.array([0.5, 0.0, 0.0, 0.0, 0.0, 0.5]))
    for _ in range(50):
        env.step(np.zeros(6))
    moved = env.tcp_pose()
    assert moved[0] - start[0] == pytest.approx(40 * 0.5 * DELTA_POSITION, abs=2e-3)
    np.testing.assert_allclose(moved[1:3], start[1:3], atol=2e-3)
    turn = geo.multiply(geo.quat_from_axis_angle([0, 0, 1], 40 * 0.5 * DELTA_ROTATION), start[3:])
    assert np.degrees(geo.quat_angle(moved[3:], turn)) < 0.5


def test_zero_quaternion_in_ee_pose_raises():
    env = ToolTransferEnv("hook", "mug", control_mode="ee_pose")
    env.reset(seed=0)
    with pytest.raises(ValueError, match="zero quaternion"):
        env.step(np.array([0.4, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0]))


def test_unknown_names_list_the_valid_ones():
    with pytest.raises(ValueError, match="valid tasks: hammer, hook, sweep"):
        ToolTransferEnv("pour")
    with pytest.raises(ValueError, match=f"valid tools: {', '.join(sorted(tools.names()))}"):
        ToolTransferEnv("hook", "spoon")
    with pytest.raises(ValueError, match="valid control modes: ee_delta, ee_pose, joint"):
        ToolTransferEnv("hook", control_mode="torque")
    with pytest.raises(ValueError, match="valid observation modes: both, pixels, state"):
        ToolTransferEnv("hook", obs_mode="lidar")
    with pytest.raises(ValueError, match="valid render modes: depth_array, human, rgb_array"):
        ToolTransferEnv("hook", render_mode="ascii")
    with pytest.raises(ValueError, match="valid cameras: workspace"):
        ToolTransferEnv("hook", camera="wrist")
    with pytest.raises(ValueError, match="frame_skip"):
        ToolTransferEnv("hook", frame_skip=0)
    with pytest.raises(ValueError, match="width"):
        ToolTransferEnv("hook", width=100_000)


def test_perf_section_is_listed_in_the_benchmark():
    from tooltransfer_env.benchmarks import perf

    assert "tooltransfer_env.benchmarks.perf.envs:env_step_cost" in perf.SECTIONS
    assert callable(perf.resolve("tooltransfer_env.benchmarks.perf.envs:env_step_cost"))


def test_headless_rgb_and_depth_images_have_the_requested_size():
    rgb = ToolTransferEnv("sweep", "mug", render_mode="rgb_array", width=96, height=64)
    rgb.reset(seed=0)
    image = rgb.render()
    assert image.shape == (64, 96, 3) and image.dtype == np.uint8 and image.std() > 5
    depth = ToolTransferEnv("sweep", "mug", render_mode="depth_array", width=80, height=48)
    depth.reset(seed=0)
    metres = depth.render()
    assert metres.shape == (48, 80) and metres.dtype == np.float32
    assert 0.3 < float(np.median(metres)) < 5.0  # the camera is about 1.7 m from the table
    rgb.close()
    depth.close()


@pytest.mark.parametrize("obs_mode", ["pixels", "both"])
def test_pixel_observations_match_their_space(obs_mode):
    env = ToolTransferEnv("hammer", "paintbrush", obs_mode=obs_mode, width=32, height=24)
    observation, _ = env.reset(seed=0)
    assert env.observation_space.contains(observation)
    observation = env.step(env.action_space.sample())[0]
    pixels = observation if obs_mode == "pixels" else observation["pixels"]
    assert pixels.shape == (24, 32, 3)
    env.close()
