"""How often a random policy succeeds on each registered env: the floor a trained policy must beat.

``python -m tooltransfer_env.benchmarks.studies.random_policy --episodes 20`` runs, for every
registered id (or ``--ids``), ``--episodes`` episodes of ``env.action_space.sample()`` at the
id's defaults (``ee_delta`` control, the registered episode length), episode ``i`` seeded
with ``s = first seed + i`` (``env.reset(seed=s)`` and ``env.action_space.seed(s)``), and
prints a Markdown table: the share of episodes that end a success (``info["success"]`` at the
last step) and that are one at any step, the mean final ``performance`` (the paper's metric)
and the mean ``info["tool_contact_share"]`` of the episodes whose robot or tool touched a
task object, after the command, the versions and the commit that computed them.
"""

from __future__ import annotations

import argparse
from dataclasses import dataclass

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from tooltransfer_env.envs import ENV_IDS
from tooltransfer_env.provenance import command_line, current_header
from tooltransfer_env.selection import split_names
from tooltransfer_env.validation import check_choice

FIRST_SEED = 100
"""Seed of the first episode (the grid's demonstrations use seeds from 0)."""


@dataclass(frozen=True)
class Episode:
    """One random-policy episode's end."""

    success: bool
    """``info["success"]`` at the last step."""
    reached: bool
    """Whether ``info["success"]`` held at any step."""
    performance: float
    """The last step's ``performance``."""
    tool_share: float | None
    """The last step's ``tool_contact_share`` (``None``: no task object touched)."""


@dataclass(frozen=True)
class Row:
    """One id's episodes."""

    env_id: str
    episodes: tuple[Episode, ...]

    def rate(self, name: str) -> float:
        """Share of episodes whose ``name`` (``"success"`` or ``"reached"``) is true."""
        return float(np.mean([getattr(episode, name) for episode in self.episodes]))

    @property
    def performance(self) -> float:
        """Mean final performance."""
        return float(np.mean([episode.performance for episode in self.episodes]))

    @property
    def tool_share(self) -> float | None:
        """Mean tool contact share of the episodes with a contact (``None``: none had one)."""
        shares = [e.tool_share for e in self.episodes if e.tool_share is not None]
        return float(np.mean(shares)) if shares else None


def run_episode(env: gym.Env, seed: int) -> Episode:
    """One episode of uniformly sampled actions until termination or truncation."""
    _, info = env.reset(seed=seed)
    env.action_space.seed(seed)
    reached = bool(info["success"])
    while True:
        _, _, terminated, truncated, info = env.step(env.action_space.sample())
        reached = reached or bool(info["success"])
        if terminated or truncated:
            break
    return Episode(
        bool(info["success"]), reached, float(info["performance"]), info["tool_contact_share"]
    )


def run(ids: tuple[str, ...], episodes: int, first_seed: int = FIRST_SEED) -> list[Row]:
    """The random policy's episodes on each id, with a progress bar over all episodes."""
    rows = []
    with tqdm(total=len(ids) * episodes, unit="episode") as progress:
        for env_id in ids:
            env = gym.make(env_id)
            results = []
            for seed in range(first_seed, first_seed + episodes):
                results.append(run_episode(env, seed))
                progress.update()
            env.close()
            rows.append(Row(env_id, tuple(results)))
    return rows


def table(rows: list[Row]) -> str:
    """A Markdown table, one row per id."""
    lines = [
        "| env id | episodes | success (end) | success (any step) | mean performance "
        "| mean tool contact share |",
        "|---|---:|---:|---:|---:|---:|",
    ]
    for row in rows:
        share = "-" if row.tool_share is None else f"{row.tool_share:.2f}"
        lines.append(
            f"| {row.env_id} | {len(row.episodes)} | {row.rate('success'):.0%} "
            f"| {row.rate('reached'):.0%} | {row.performance:.3f} | {share} |"
        )
    return "\n".join(lines)


def _positive(text: str) -> int:
    value = int(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be an integer >= 1; got {text}")
    return value


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--ids",
        type=split_names,
        default=ENV_IDS,
        help="comma-separated registered ids (default: all)",
    )
    parser.add_argument(
        "--episodes", type=_positive, default=20, help="episodes per id (default 20)"
    )
    parser.add_argument(
        "--first-seed", type=int, default=FIRST_SEED, help=f"first seed (default {FIRST_SEED})"
    )
    args = parser.parse_args(argv)
    try:
        ids = [check_choice("env id", name, ENV_IDS) for name in args.ids]
    except ValueError as error:
        parser.error(str(error))
    rows = run(ids, args.episodes, args.first_seed)
    last = args.first_seed + args.episodes - 1
    print("\n".join(current_header(command_line(__spec__.name, argv))))
    print(
        f"Random policy (action_space.sample(), default settings), {args.episodes} episodes "
        f"per id, seeds {args.first_seed}-{last}\n"
    )
    print(table(rows))


if __name__ == "__main__":
    main()
