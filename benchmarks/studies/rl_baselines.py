"""PPO on the dense reward of each task: learning curves against the random policy.

``python -m tooltransfer_env.benchmarks.studies.rl_baselines --out results/rl-baselines``
trains Stable-Baselines3's PPO (``MlpPolicy``, SB3's default hyperparameters) on the dense
reward of each ``--ids`` (default: one replacement tool per task, the mug) for each
``--seeds``, up to ``--steps`` env steps. Every ``--eval-every`` steps (and before the first
update) the deterministic policy plays ``--eval-episodes`` episodes, episode ``i`` reset with
seed ``EVAL_FIRST_SEED + i``; the evaluation's share of episodes that end a success
(``info["success"]`` at the last step), mean final ``performance`` and mean final
``working_contact_share`` (how much of the work the tool's working face did, which success
needs) are one JSON line of ``OUT/<Task>-<Tool>-v2-seed<k>.jsonl``. The random policy plays
the same seeded episodes through :mod:`~tooltransfer_env.benchmarks.studies.random_policy`,
and every call ends by turning the saved evaluations into a Markdown page and a figure
(``OUT/rl-baselines.md`` and ``.png`` unless ``--page`` and ``--figure`` are given; success,
performance and working share against env steps, one column per task, a line per seed, the
random policy dashed); ``--figures-only`` does only that.

**Why PPO.** The action is a 6-D continuous ``ee_delta`` step, which PPO and SAC both handle;
the budget is up to 500k env steps per run on one CPU core, and an env step costs 0.5-1.4 ms.
SAC takes a gradient step of its 256×256 networks per env step: SB3's SAC trains Hammer-Mug at
about 50 env steps/s on one torch thread, 500k steps in almost 3 hours. PPO updates once per
rollout (2048 steps per training env; 10 epochs of 64-step minibatches) and trains at
500-1000 env steps/s, 500k steps in 8-17 minutes.

**Seeds.** ``PPO(seed=k)`` seeds the policy's weights and sampling (torch, numpy, Python) and
the training envs (env ``j`` reset with ``k + j`` first); the evaluation seeds are fixed.

**Interrupted runs.** Each evaluation saves the model (``OUT/<run>.zip``, replaced atomically)
and then appends its JSON line; a new call with the same ``--out`` continues each run from its
checkpoint, drops a torn last line and evaluates the checkpoint again if its line is missing
(the training time of that interval is then not counted). A continued run is not bit-identical
to an uninterrupted one (its rollouts restart from fresh episodes).

Training needs the ``rl`` extra (``pip install -e ".[rl]"``; on a machine without a GPU
install a CPU build of torch first). Training uses one torch thread and ``--envs`` training
envs in one process (SB3's ``DummyVecEnv``).
"""

from __future__ import annotations

import argparse
import json
import os
import time
from collections import defaultdict
from collections.abc import Callable, Iterable, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Protocol

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from tooltransfer_env.benchmarks.studies import random_policy
from tooltransfer_env.envs import ENV_IDS, env_id
from tooltransfer_env.provenance import command_line, commit, header, versions
from tooltransfer_env.selection import split_names
from tooltransfer_env.tasks.base import WORKING_SHARE_THRESHOLD
from tooltransfer_env.validation import check_choice

DEFAULT_IDS = (env_id("hammer", "mug"), env_id("sweep", "mug"), env_id("hook", "mug"))
"""One replacement tool per task, the mug: of the two replacement tools the one least like the
source tools (a hollow cylinder held by its loop handle, working with its rim or its base)."""
DEFAULT_STEPS = 500_000
"""Env steps per run."""
EVAL_FIRST_SEED = 1000
"""Reset seed of the first evaluation episode (the random-policy study's default is 100)."""
DEFAULT_EVAL_EPISODES = 10
DEFAULT_EVAL_EVERY = 25_000
DEFAULT_ENVS = 2
PAGE_NAME = "rl-baselines.md"
FIGURE_NAME = "rl-baselines.png"
"""The page and figure written in ``--out`` unless ``--page`` and ``--figure`` say where."""

Policy = Callable[[np.ndarray], np.ndarray]
"""An observation to an action."""


class Learner(Protocol):
    """What the training loop needs of an RL learner."""

    @property
    def steps(self) -> int:
        """Env steps trained so far."""

    def learn(self, steps: int, progress: Callable[[int], None]) -> None:
        """Train at least ``steps`` more env steps, calling ``progress(n)`` per ``n`` steps."""

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The policy's action for ``observation`` (deterministic, for evaluation)."""

    def save(self, path: Path) -> None:
        """Write a checkpoint that :data:`LearnerFactory` can continue from."""


LearnerFactory = Callable[[str, int, "Path | None"], Learner]
"""``(env id, seed, checkpoint or None)`` to a learner, new or continued from the checkpoint."""


@dataclass(frozen=True)
class Evaluation:
    """One evaluation of a run's policy: one JSON line of the run's file."""

    env_id: str
    seed: int
    """The run's training seed."""
    steps: int
    """Env steps trained before this evaluation."""
    success: float
    """Share of the evaluation episodes whose last step is ``info["success"]``."""
    performance: float
    """Mean final ``performance`` over the evaluation episodes."""
    episodes: int
    train_seconds: float
    """Wall time spent training up to here (evaluations excluded)."""
    eval_seconds: float
    """Wall time spent evaluating up to here."""
    working_share: float
    """Mean final ``info["working_contact_share"]``."""


@dataclass(frozen=True)
class RunConfig:
    """What made a run: written to ``OUT/<run>.json`` when a call starts or continues it."""

    env_id: str
    seed: int
    steps: int
    eval_every: int
    eval_first_seed: int
    eval_episodes: int
    envs: int
    algorithm: str
    command: str
    versions: dict[str, str]
    commit: str
    cpus: int


def run_name(identifier: str, seed: int) -> str:
    """A run's file stem, e.g. ``Hook-Mug-v2-seed0``."""
    return f"{identifier.split('/')[-1]}-seed{seed}"


@dataclass(frozen=True)
class Scores:
    """A policy's episodes on the evaluation seeds, at each episode's last step."""

    success: float
    """Share of the episodes that end with ``info["success"]``."""
    performance: float
    """Mean ``info["performance"]``."""
    working_share: float
    """Mean ``info["working_contact_share"]``: how much of the work the tool's working face did."""


def evaluate(env: gym.Env, policy: Policy, seeds: Sequence[int]) -> Scores:
    """``policy``'s scores on one episode per seed (``env.reset(seed=seed)``)."""
    ends = []
    for seed in seeds:
        observation, _ = env.reset(seed=seed)
        terminated = truncated = False
        while not (terminated or truncated):
            observation, _, terminated, truncated, info = env.step(policy(observation))
        ends.append((info["success"], info["performance"], info["working_contact_share"]))
    success, performance, share = np.mean(np.array(ends, dtype=float), axis=0)
    return Scores(float(success), float(performance), float(share))


def read_evaluations(path: Path) -> list[Evaluation]:
    """A run's evaluations, up to the first line that does not parse (a torn last write)."""
    evaluations = []
    if path.exists():
        for line in path.read_text().splitlines():
            try:
                evaluations.append(Evaluation(**json.loads(line)))
            except (json.JSONDecodeError, TypeError):
                break
    return evaluations


def _write_lines(path: Path, evaluations: Iterable[Evaluation]) -> None:
    """Replace ``path`` atomically with ``evaluations``, one JSON line each."""
    partial = path.with_suffix(".partial")
    partial.write_text("".join(json.dumps(asdict(e)) + "\n" for e in evaluations))
    os.replace(partial, path)


def _append(path: Path, evaluation: Evaluation) -> None:
    with path.open("a") as file:
        file.write(json.dumps(asdict(evaluation)) + "\n")
        file.flush()
        os.fsync(file.fileno())


def train_run(
    config: RunConfig,
    out: Path,
    make_learner: LearnerFactory,
    progress: tqdm,
) -> list[Evaluation]:
    """Train one run to ``config.steps``, evaluating as it goes; continue a saved run if any.

    Returns:
        The run's evaluations, the ones of earlier calls included.
    """
    name = run_name(config.env_id, config.seed)
    log, checkpoint = out / f"{name}.jsonl", out / f"{name}.zip"
    (out / f"{name}.json").write_text(json.dumps(asdict(config), indent=1) + "\n")
    learner = make_learner(config.env_id, config.seed, checkpoint if checkpoint.exists() else None)
    kept = [e for e in read_evaluations(log) if e.steps <= learner.steps]
    _write_lines(log, kept)
    progress.update(min(learner.steps, config.steps))
    env = gym.make(config.env_id)
    seeds = range(config.eval_first_seed, config.eval_first_seed + config.eval_episodes)
    evaluations = kept
    train_seconds = kept[-1].train_seconds if kept else 0.0
    eval_seconds = kept[-1].eval_seconds if kept else 0.0
    while True:
        if not evaluations or evaluations[-1].steps < learner.steps:
            start = time.perf_counter()
            scores = evaluate(env, learner.act, seeds)
            eval_seconds += time.perf_counter() - start
            evaluation = Evaluation(
                config.env_id,
                config.seed,
                learner.steps,
                scores.success,
                scores.performance,
                config.eval_episodes,
                round(train_seconds, 2),
                round(eval_seconds, 2),
                scores.working_share,
            )
            learner.save(checkpoint)
            _append(log, evaluation)
            evaluations.append(evaluation)
            progress.set_postfix(
                success=f"{scores.success:.2f}", performance=f"{scores.performance:.2f}"
            )
        if learner.steps >= config.steps:
            break
        target = min(config.steps, (learner.steps // config.eval_every + 1) * config.eval_every)
        start = time.perf_counter()
        learner.learn(target - learner.steps, progress.update)
        train_seconds += time.perf_counter() - start
    env.close()
    return evaluations


class PPOLearner:
    """Stable-Baselines3's PPO on ``envs`` copies of an env in one process (``DummyVecEnv``)."""

    def __init__(self, env_id_: str, seed: int, checkpoint: Path | None, envs: int) -> None:
        import torch
        from stable_baselines3 import PPO
        from stable_baselines3.common.env_util import make_vec_env

        torch.set_num_threads(1)
        vec_env = make_vec_env(env_id_, n_envs=envs, seed=seed)
        if checkpoint is None:
            self.model = PPO("MlpPolicy", vec_env, seed=seed, device="cpu", verbose=0)
        else:
            self.model = PPO.load(checkpoint, env=vec_env, device="cpu")
            self.model.set_random_seed(seed + self.model.num_timesteps)

    @property
    def steps(self) -> int:
        """Env steps trained so far (SB3's ``num_timesteps``)."""
        return int(self.model.num_timesteps)

    def learn(self, steps: int, progress: Callable[[int], None]) -> None:
        """Train at least ``steps`` more env steps (whole rollouts)."""
        from stable_baselines3.common.callbacks import BaseCallback

        class Progress(BaseCallback):
            def _on_step(self) -> bool:
                progress(self.training_env.num_envs)
                return True

        self.model.learn(steps, callback=Progress(), reset_num_timesteps=False)

    def act(self, observation: np.ndarray) -> np.ndarray:
        """The policy's mean action."""
        action, _ = self.model.predict(observation, deterministic=True)
        return action

    def save(self, path: Path) -> None:
        """Write the model to ``path`` through a temporary file, replaced atomically."""
        partial = path.with_name(path.stem + ".partial.zip")
        self.model.save(partial)
        os.replace(partial, path)


def read_runs(out: Path) -> tuple[list[RunConfig], dict[str, dict[int, list[Evaluation]]]]:
    """The runs saved in ``out``: their configurations and evaluations by env id and seed."""
    configs = [RunConfig(**json.loads(p.read_text())) for p in sorted(out.glob("*.json"))]
    runs: dict[str, dict[int, list[Evaluation]]] = defaultdict(dict)
    for config in configs:
        evaluations = read_evaluations(out / f"{run_name(config.env_id, config.seed)}.jsonl")
        if evaluations:
            runs[config.env_id][config.seed] = evaluations
    return configs, dict(runs)


def _ordered(ids: Iterable[str]) -> list[str]:
    return sorted(ids, key=ENV_IDS.index)


def page(
    configs: Sequence[RunConfig],
    runs: dict[str, dict[int, list[Evaluation]]],
    random_rows: dict[str, random_policy.Row],
    report_command: str,
) -> str:
    """The Markdown results page: provenance, one row per run and the random policy's."""
    groups: dict[tuple[str, str, str], list[RunConfig]] = defaultdict(list)
    for config in configs:
        key = (config.command, json.dumps(config.versions, sort_keys=True), config.commit)
        groups[key].append(config)
    lines = []
    for (command, recorded, made_by), members in groups.items():
        lines += header(command, json.loads(recorded), made_by)
        if len(groups) > 1:
            names = ", ".join(run_name(c.env_id, c.seed) for c in members)
            lines += [f"Runs: {names}.", ""]
    first = configs[0]
    lines += [
        f"Report: `{report_command}`",
        "",
        f"{first.algorithm}, {first.envs} training envs in one process (DummyVecEnv), one torch "
        f"thread, on a machine with {first.cpus} cores. Each evaluation: the deterministic "
        f"policy on {first.eval_episodes} episodes, reset seeds {first.eval_first_seed}-"
        f"{first.eval_first_seed + first.eval_episodes - 1}; the random policy "
        '(`action_space.sample()`) on the same seeds. Success: `info["success"]` at the '
        "episode's last step; performance: the mean final `performance`; working share: the "
        'mean final `info["working_contact_share"]`, the share of the contact impulse on the '
        "task objects that the tool's working face delivered (success needs 0.5); best: the "
        "highest evaluation's success and, if above 0, its steps; ≥ 50 %: the evaluations "
        "in which at least half the episodes were a success.",
        "",
        "| env id | policy | steps | success | performance | working share "
        "| best success (at steps) | evaluations ≥ 50 % | training wall time | steps/s |",
        "|---|---|---:|---:|---:|---:|---:|---:|---:|---:|",
    ]
    algorithms = {(c.env_id, c.seed): c.algorithm for c in configs}
    for identifier in _ordered(runs):
        row = random_rows[identifier]
        lines.append(
            f"| {identifier} | random | - | {row.rate('success'):.0%} "
            f"| {row.performance:.3f} | - | - | - | - | - |"
        )
        for seed, evaluations in sorted(runs[identifier].items()):
            last = evaluations[-1]
            best = max(evaluations, key=lambda e: (e.success, e.performance))
            rate = last.steps / last.train_seconds if last.train_seconds else 0.0
            at = f" ({best.steps:,})" if best.success else ""
            held = sum(e.success >= 0.5 for e in evaluations)
            lines.append(
                f"| {identifier} | {algorithms[identifier, seed]} seed {seed} | {last.steps:,} "
                f"| {last.success:.0%} "
                f"| {last.performance:.3f} | {last.working_share:.2f} "
                f"| {best.success:.0%}{at} | {held} of {len(evaluations)} "
                f"| {last.train_seconds / 60:.1f} min | {rate:.0f} |"
            )
    return "\n".join(lines) + "\n"


def figure(
    runs: dict[str, dict[int, list[Evaluation]]],
    random_rows: dict[str, random_policy.Row],
    path: Path,
) -> None:
    """Success, performance and working share against env steps, a column per env id.

    A line per seed; the random policy's success and performance dashed, the working share
    that success needs dotted.
    """
    import matplotlib

    matplotlib.use("Agg")  # files only; never a window
    import matplotlib.pyplot as plt
    from matplotlib.ticker import FuncFormatter

    ids = _ordered(runs)
    fig, axes = plt.subplots(3, len(ids), figsize=(4 * len(ids), 8), sharex="col", squeeze=False)
    for column, identifier in enumerate(ids):
        row = random_rows[identifier]
        for line, (name, random_value) in enumerate(
            (
                ("success", row.rate("success")),
                ("performance", row.performance),
                ("working_share", None),
            )
        ):
            axis = axes[line][column]
            for seed, evaluations in sorted(runs[identifier].items()):
                steps = [e.steps for e in evaluations]
                axis.plot(steps, [getattr(e, name) for e in evaluations], label=f"seed {seed}")
            if random_value is None:
                axis.axhline(
                    WORKING_SHARE_THRESHOLD, linestyle=":", color="gray", label="success needs"
                )
            else:
                axis.axhline(random_value, linestyle="--", color="gray", label="random policy")
            axis.set_ylim(-0.03, 1.03)
            axis.xaxis.set_major_formatter(FuncFormatter(lambda x, _: f"{x / 1000:g}k"))
            axis.grid(alpha=0.3)
            axis.set_ylabel(name.replace("_", " "))
            if line == 0:
                axis.set_title(identifier.split("/")[-1])
            elif line == 2:
                axis.set_xlabel("env steps")
    axes[0][0].legend(loc="best", fontsize="small")
    axes[2][0].legend(loc="best", fontsize="small")
    fig.tight_layout()
    fig.savefig(path, dpi=80)
    plt.close(fig)


def report(out: Path, page_path: Path, figure_path: Path, report_command: str) -> None:
    """Write the page and the figure of the runs saved in ``out``.

    Raises:
        SystemExit: ``out`` holds no evaluated run.
    """
    configs, runs = read_runs(out)
    if not runs:
        raise SystemExit(f"no evaluated runs in {out} (expected <run>.json and <run>.jsonl)")
    configs = [c for c in configs if c.seed in runs.get(c.env_id, {})]
    first = configs[0]
    rows = random_policy.run(tuple(_ordered(runs)), first.eval_episodes, first.eval_first_seed)
    random_rows = {row.env_id: row for row in rows}
    page_path.parent.mkdir(parents=True, exist_ok=True)
    page_path.write_text(page(configs, runs, random_rows, report_command))
    figure(runs, random_rows, figure_path)


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1; got {text}")
    return value


def _ids(text: str) -> tuple[str, ...]:
    """``--ids``: registered env ids, comma-separated (the error lists the valid ones)."""
    try:
        return tuple(check_choice("env id", name, ENV_IDS) for name in split_names(text))
    except ValueError as error:
        raise argparse.ArgumentTypeError(str(error)) from None


def _seeds(text: str) -> tuple[int, ...]:
    try:
        seeds = tuple(int(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"must be comma-separated integers, e.g. 0,1; got {text!r}"
        ) from None
    if any(seed < 0 for seed in seeds) or len(set(seeds)) != len(seeds):
        raise argparse.ArgumentTypeError(f"must be distinct integers >= 0; got {text!r}")
    return seeds


def ppo_factory(envs: int) -> LearnerFactory:
    """Learners of SB3's PPO with ``envs`` training envs.

    Raises:
        SystemExit: Stable-Baselines3 is not installed.
    """
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        raise SystemExit(
            "training needs Stable-Baselines3: pip install -e '.[rl]' (on a machine without a "
            "GPU, install a CPU build of torch first); --figures-only needs neither"
        ) from None

    def make(identifier: str, seed: int, checkpoint: Path | None) -> Learner:
        return PPOLearner(identifier, seed, checkpoint, envs)

    return make


def parser() -> argparse.ArgumentParser:
    """The command line."""
    result = argparse.ArgumentParser(
        description=__doc__.splitlines()[0],
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    result.add_argument(
        "--ids",
        type=_ids,
        default=DEFAULT_IDS,
        help="comma-separated registered ids, trained in this order",
    )
    result.add_argument("--seeds", type=_seeds, default=(0, 1), help="comma-separated seeds")
    result.add_argument("--steps", type=_positive, default=DEFAULT_STEPS, help="env steps per run")
    result.add_argument(
        "--eval-every", type=_positive, default=DEFAULT_EVAL_EVERY, help="env steps between evals"
    )
    result.add_argument(
        "--eval-episodes", type=_positive, default=DEFAULT_EVAL_EPISODES, help="episodes per eval"
    )
    result.add_argument("--envs", type=_positive, default=DEFAULT_ENVS, help="training envs")
    result.add_argument("--out", type=Path, required=True, help="folder of the runs' files")
    result.add_argument(
        "--figures-only",
        action="store_true",
        help="train nothing: write the page and figure of the runs in --out",
    )
    result.add_argument(
        "--page", type=Path, help=f"Markdown page written (default: OUT/{PAGE_NAME})"
    )
    result.add_argument(
        "--figure", type=Path, help=f"PNG figure written (default: OUT/{FIGURE_NAME})"
    )
    return result


def main(argv: list[str] | None = None, make_learner: LearnerFactory | None = None) -> None:
    """Command-line entry point; ``make_learner`` replaces PPO (default: :func:`ppo_factory`)."""
    args = parser().parse_args(argv)
    args.page = args.page or args.out / PAGE_NAME  # not in the checkout: it would mark it dirty
    args.figure = args.figure or args.out / FIGURE_NAME
    command = command_line(__spec__.name, argv)
    if not args.figures_only:
        learner_factory = make_learner or ppo_factory(args.envs)
        args.out.mkdir(parents=True, exist_ok=True)
        runs = [(i, s) for i in args.ids for s in args.seeds]
        recorded, made_by = versions().as_dict(), commit()  # the code this process loaded
        with tqdm(total=len(runs) * args.steps, unit="step", smoothing=0.05) as progress:
            for identifier, seed in runs:
                progress.set_description(run_name(identifier, seed))
                config = RunConfig(
                    identifier,
                    seed,
                    args.steps,
                    args.eval_every,
                    EVAL_FIRST_SEED,
                    args.eval_episodes,
                    args.envs,
                    "PPO" if make_learner is None else "custom",
                    command,
                    recorded,
                    made_by,
                    os.cpu_count() or 1,
                )
                train_run(config, args.out, learner_factory, progress)
    report_arguments = ["--out", args.out, "--figures-only", "--page", args.page]
    report_arguments += ["--figure", args.figure]
    report_command = command_line(__spec__.name, [str(a) for a in report_arguments])
    report(args.out, args.page, args.figure, report_command)
    print(f"wrote {args.page} and {args.figure}")


if __name__ == "__main__":
    main()
