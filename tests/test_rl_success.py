"""Success earned with the tool (v1, kept in v2), out of a random policy's reach; v2's reward
pays progress in the working share; performance unchanged."""

import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering (CI sets it too)

import gymnasium as gym
import pytest

import tooltransfer_env  # noqa: F401 - registers the ids
from tooltransfer_env.benchmarks.studies import own_plans, random_policy
from tooltransfer_env.envs import ENV_IDS, env_id
from tooltransfer_env.skills.demos import demonstrate, execute_plan, plan_targets, task_model


def test_only_v2_ids_are_registered():
    assert all(i.endswith("-v2") for i in ENV_IDS)
    assert "ToolTransfer/Hammer-Mug-v0" not in gym.registry
    assert "ToolTransfer/Hammer-Mug-v1" not in gym.registry


@pytest.mark.slow
@pytest.mark.parametrize(
    "task, tool, seed",
    [("hammer", "mug", 1), ("sweep", "hammer", 4), ("hook", "spatula", 2)],
)
def test_own_plans_still_succeed_and_score_as_before(task, tool, seed):
    """The sweep with the hammer's cheek has the lowest working share of the own plans."""
    env = gym.make(env_id(task, tool), control_mode="ee_pose")
    result = execute_plan(env, task_model(demonstrate(task, tool, seed)).plan(), seed)
    assert result.success
    assert result.performance == 1.0  # as in v0: the paper's metric did not change
    assert result.extras["working_contact_share"] >= 0.5


def test_the_reward_pays_an_own_sweep_in_its_working_share():
    """v2: the performance term is the progress times the episode's working share (the sweep
    with the hammer's cheek: the own plan with the lowest share)."""
    env = gym.make(env_id("sweep", "hammer"), control_mode="ee_pose").unwrapped
    plan = task_model(demonstrate("sweep", "hammer", 4)).plan()
    env.reset(seed=4)
    _, _, info = env.follow_targets(plan_targets(plan, env.dt, env.tcp_pose()))
    share = info["working_contact_share"]
    assert info["success"] and 0.5 <= share < 1.0
    assert info["reward_performance"] == pytest.approx(
        env.scene.task.reward.performance * info["performance"] * share
    )
    assert info["reward_success"] == env.scene.task.reward.success


def test_a_random_mug_that_bumps_the_peg_lower_is_no_success():
    """Seed 102: the mug presses the peg 8 mm (v0: a success), never 25.5 mm."""
    env = gym.make("ToolTransfer/Hammer-Mug-v2")
    episode = random_policy.run_episode(env, 102)
    assert episode.performance == 1.0  # the paper's binary "pressed any lower"
    assert not episode.success and not episode.reached


def test_the_study_prints_a_markdown_table(capsys):
    random_policy.main(["--ids", "ToolTransfer/Hammer-Mug-v2", "--episodes", "2"])
    out = capsys.readouterr().out
    assert out.startswith(
        "Command: `python -m tooltransfer_env.benchmarks.studies.random_policy "
        "--ids ToolTransfer/Hammer-Mug-v2 --episodes 2`\n\nComputed with tooltransfer_env "
    )
    assert "seeds 100-101" in out
    assert "| env id | episodes | success (end) |" in out
    assert "| ToolTransfer/Hammer-Mug-v2 | 2 |" in out


def test_the_study_rejects_an_unknown_id():
    with pytest.raises(SystemExit):
        random_policy.main(["--ids", "ToolTransfer/Hammer-Mug-v0", "--episodes", "1"])


def test_the_own_plans_study_counts_successes_and_rejects_unknown_tools(capsys):
    own_plans.main(["--tasks", "hammer", "--tools", "mug", "--seeds", "1"])
    out = capsys.readouterr().out
    assert "| hammer | mug | 1 / 1 | 1.00 |" in out
    assert "| all | | 1 / 1 | | |" in out
    with pytest.raises(SystemExit):
        own_plans.main(["--tools", "wooden-spoon"])
    assert "valid tools: " in capsys.readouterr().err
