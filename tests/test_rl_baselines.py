"""The RL-baseline study: seeded evaluations, runs that survive a kill, the page and figure."""

import json
import os

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering (CI sets it too)

from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import tooltransfer_env  # noqa: F401 - registers the ids
from tooltransfer_env.benchmarks.studies import rl_baselines
from tooltransfer_env.benchmarks.studies.rl_baselines import (
    RunConfig,
    evaluate,
    read_evaluations,
    train_run,
)

HAMMER = "ToolTransfer/Hammer-Mug-v2"


class RandomLearner:
    """Uniform random actions from a seeded generator, stepped in a real env: the training
    loop's contract (steps, checkpoints, evaluation) without an RL library."""

    def __init__(self, env_id: str, seed: int, checkpoint: Path | None) -> None:
        self.env = gym.make(env_id)
        self.env.reset(seed=seed)
        self.steps = 0 if checkpoint is None else json.loads(checkpoint.read_text())["steps"]
        self.rng = np.random.default_rng(seed + self.steps)

    def learn(self, steps, progress):
        for _ in range(steps):
            _, _, terminated, truncated, _ = self.env.step(self.act(None))
            if terminated or truncated:
                self.env.reset()
            self.steps += 1
            progress(1)

    def act(self, observation):
        return self.rng.uniform(-1.0, 1.0, 6)

    def save(self, path):
        path.write_text(json.dumps({"steps": self.steps}))


def _config(steps: int) -> RunConfig:
    return RunConfig(HAMMER, 0, steps, 200, 1000, 1, 1, "random", "test", {}, "test", 1)


class _Progress:
    def update(self, n):
        pass

    def set_postfix(self, **values):
        pass


def test_a_still_policy_scores_nothing_and_the_same_seeds_give_the_same_figures():
    env = gym.make(HAMMER)
    still = lambda observation: np.zeros(6)  # noqa: E731
    first = evaluate(env, still, [1000, 1001])
    assert (first.success, first.performance, first.working_share) == (0.0, 0.0, 0.0)
    pushes = lambda observation: np.array([0.3, 0.0, -0.4, 0.0, 0.0, 0.0])  # noqa: E731
    assert evaluate(env, pushes, [1000, 1001]) == evaluate(env, pushes, [1000, 1001])


def test_a_killed_run_continues_from_its_checkpoint_without_a_torn_or_repeated_line(tmp_path):
    evaluations = train_run(_config(400), tmp_path, RandomLearner, _Progress())
    assert [e.steps for e in evaluations] == [0, 200, 400]
    log = tmp_path / "Hammer-Mug-v2-seed0.jsonl"
    lines = log.read_text().splitlines()
    # Killed after the checkpoint at 400, mid-way through writing its line:
    log.write_text("\n".join(lines[:2]) + "\n" + lines[2][:25])
    continued = train_run(_config(600), tmp_path, RandomLearner, _Progress())
    assert [e.steps for e in continued] == [0, 200, 400, 600]
    assert [e.steps for e in read_evaluations(log)] == [0, 200, 400, 600]
    assert continued[:2] == evaluations[:2]
    seconds = [e.train_seconds for e in continued]
    assert seconds == sorted(seconds)


def test_the_report_puts_the_random_policy_beside_each_run_and_draws_the_curves(tmp_path):
    train_run(_config(200), tmp_path, RandomLearner, _Progress())
    page, figure = tmp_path / "page.md", tmp_path / "curves.png"
    rl_baselines.main(
        ["--out", str(tmp_path), "--figures-only", "--page", str(page), "--figure", str(figure)]
    )
    text = page.read_text()
    assert text.startswith("Command: `test`")
    assert "| ToolTransfer/Hammer-Mug-v2 | random | - | 0% | 0.000 | - | - | - | - | - |" in text
    assert "| ToolTransfer/Hammer-Mug-v2 | random seed 0 | 200 |" in text
    assert "| 0% | 0 of 2 |" in text  # no evaluation reached half its episodes a success
    assert figure.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_command_line_names_the_valid_ids_when_given_an_unknown_one(capsys):
    with pytest.raises(SystemExit):
        rl_baselines.main(["--ids", "ToolTransfer/Hook-Mug-v0", "--out", "unused"])
    assert "ToolTransfer/Hook-Mug-v2" in capsys.readouterr().err


def test_the_report_of_an_empty_folder_says_what_it_expected(tmp_path):
    with pytest.raises(SystemExit, match="no evaluated runs"):
        rl_baselines.main(["--out", str(tmp_path), "--figures-only"])


def test_ppo_trains_a_rollout_and_saves_a_checkpoint_and_two_evaluations(tmp_path):
    pytest.importorskip("stable_baselines3")
    page, figure = tmp_path / "page.md", tmp_path / "curves.png"
    rl_baselines.main(
        [
            "--ids", HAMMER, "--seeds", "0", "--steps", "2048", "--eval-every", "2048",
            "--eval-episodes", "1", "--envs", "1", "--out", str(tmp_path),
            "--page", str(page), "--figure", str(figure),
        ]
    )  # fmt: skip
    assert [e.steps for e in read_evaluations(tmp_path / "Hammer-Mug-v2-seed0.jsonl")] == [
        0,
        2048,
    ]
    assert (tmp_path / "Hammer-Mug-v2-seed0.zip").exists()
    assert "| ToolTransfer/Hammer-Mug-v2 | PPO seed 0 | 2,048 |" in page.read_text()
