"""``tooltransfer-export``: demonstrations and correction episodes as Minari datasets.

Minari is the field's format for offline data of Gymnasium environments: a dataset holds
episodes (observations, actions, rewards, ends, infos) and the env spec, so
``minari.load_dataset(id).recover_environment()`` builds the environment that made them.

* ``demos`` - each source-tool or own-tool demonstration executed as an env episode: the DMP
  plan of the keyframe demonstration followed in ``ee_pose`` control, one dataset per
  (task, tool), ``tooltransfer/demos/<task>-<tool>-v0``, one episode per seed;
* ``corrections`` - correction episodes: a source tool's plan executed with a replacement tool
  while a teacher corrects it at the keyframes (the correction oracle), one dataset per
  (task, source, replacement), ``tooltransfer/corrections/<task>-<source>-to-<replacement>-v0``;
  each episode's correction matrix is saved beside the dataset as
  ``corrections/seed<N>.npz``.

Actions are the TCP targets ``[x, y, z, qw, qx, qy, qz]`` sent each step; infos hold the task's
``score``, ``performance`` and ``success`` after each step. Datasets are written under
``--out`` (``MINARI_DATASETS_PATH`` for the write; load them with the same variable set).

Episodes are recorded by :class:`EpisodeRecorder` and written with
``minari.create_dataset_from_buffers`` (Minari's ``DataCollector`` would also do, but it needs
JAX only to append nested step data, which a flat ``Box`` env does not have).
"""

from __future__ import annotations

import argparse
import contextlib
import os
import sys
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from tooltransfer_env import tools
from tooltransfer_env.demos import demonstrate, execute_plan, task_model
from tooltransfer_env.envs.registration import env_id
from tooltransfer_env.oracle import CorrectionOracle

INFO_KEYS = ("score", "performance", "success")
"""The per-step info entries kept in the datasets."""
AUTHOR = "tooltransfer_env"


def _minari() -> Any:
    try:
        import minari
    except ImportError as error:
        raise ValueError(
            "exporting datasets needs Minari: pip install 'tooltransfer_env[minari]'"
        ) from error
    return minari


@dataclass
class _Episode:
    seed: int | None
    observations: list[np.ndarray]
    infos: dict[str, list[float]]
    actions: list[np.ndarray] = field(default_factory=list)
    rewards: list[float] = field(default_factory=list)
    terminations: list[bool] = field(default_factory=list)
    truncations: list[bool] = field(default_factory=list)


class EpisodeRecorder(gym.Wrapper):
    """Keeps every episode an env runs: observations, actions, rewards, ends and task metrics.

    A ``reset`` starts a new episode; :meth:`buffers` returns them in Minari's form, the last
    step of an episode that was neither terminated nor truncated marked truncated (the plan
    ended there).
    """

    def __init__(self, env: gym.Env) -> None:
        super().__init__(env)
        self.episodes: list[_Episode] = []

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        """Reset the env and start recording a new episode."""
        observation, info = self.env.reset(seed=seed, options=options)
        infos = {key: [float(info[key])] for key in INFO_KEYS}
        self.episodes.append(_Episode(seed, [np.array(observation)], infos))
        return observation, info

    def step(self, action):
        """Step the env and record the transition."""
        observation, reward, terminated, truncated, info = self.env.step(action)
        episode = self.episodes[-1]
        episode.observations.append(np.array(observation))
        episode.actions.append(np.array(action, dtype=np.float64))
        episode.rewards.append(float(reward))
        episode.terminations.append(bool(terminated))
        episode.truncations.append(bool(truncated))
        for key in INFO_KEYS:
            episode.infos[key].append(float(info[key]))
        return observation, reward, terminated, truncated, info

    def buffers(self, episodes: Sequence[_Episode] | None = None) -> list[Any]:
        """The given (default: all non-empty) episodes as Minari ``EpisodeBuffer`` objects."""
        from minari.data_collector import EpisodeBuffer

        chosen = [e for e in (self.episodes if episodes is None else episodes) if e.actions]
        result = []
        for number, episode in enumerate(chosen):
            truncations = list(episode.truncations)
            truncations[-1] = truncations[-1] or not episode.terminations[-1]
            result.append(
                EpisodeBuffer(
                    id=number,
                    seed=episode.seed,
                    observations=np.stack(episode.observations),
                    actions=np.stack(episode.actions),
                    rewards=episode.rewards,
                    terminations=episode.terminations,
                    truncations=truncations,
                    infos={key: np.array(values) for key, values in episode.infos.items()},
                )
            )
        return result


@contextlib.contextmanager
def datasets_path(out: Path) -> Iterator[None]:
    """Point Minari at ``out`` (``MINARI_DATASETS_PATH``) for the duration of a write."""
    previous = os.environ.get("MINARI_DATASETS_PATH")
    out.mkdir(parents=True, exist_ok=True)
    os.environ["MINARI_DATASETS_PATH"] = str(out.resolve())
    try:
        yield
    finally:
        if previous is None:
            os.environ.pop("MINARI_DATASETS_PATH", None)
        else:
            os.environ["MINARI_DATASETS_PATH"] = previous


def _ee_pose_env(task: str, tool: str) -> gym.Env:
    return gym.make(env_id(task), tool=tool, control_mode="ee_pose")


def _write(
    dataset_id: str, recorder: EpisodeRecorder, episodes: Sequence[_Episode], description: str
) -> str:
    minari = _minari()
    with warnings.catch_warnings():  # no permalink or e-mail to give: the package is the source
        warnings.filterwarnings("ignore", message="`(code_permalink|author_email)` is set to None")
        minari.create_dataset_from_buffers(
            dataset_id,
            recorder.buffers(episodes),
            env=recorder.env.spec,
            eval_env=recorder.env.spec,
            algorithm_name="tooltransfer_env keyframe demonstration, DMP plan (ee_pose)",
            author=AUTHOR,
            description=description,
        )
    return dataset_id


def export_demonstrations(
    out: Path, pairs: Sequence[tuple[str, str]], seeds: Sequence[int], randomize: bool = True
) -> list[str]:
    """One dataset per (task, tool): the tool's demonstration of the task executed per seed."""
    written = []
    with datasets_path(out):
        for task, tool in tqdm(pairs, desc="demonstrations", unit="dataset", file=sys.stderr):
            recorder = EpisodeRecorder(_ee_pose_env(task, tool))
            for seed in seeds:
                plan = task_model(demonstrate(task, tool, seed, randomize=randomize)).plan()
                execute_plan(recorder, plan, seed=seed)
            dataset_id = f"tooltransfer/demos/{task}-{tool}-v0"
            description = (
                f"The {tool}'s keyframe demonstration of {task}, planned with its DMP and "
                f"executed in ee_pose control; seeds {list(seeds)}."
            )
            written.append(_write(dataset_id, recorder, recorder.episodes, description))
            recorder.close()
    return written


def export_corrections(
    out: Path,
    triples: Sequence[tuple[str, str, str]],
    seeds: Sequence[int],
    teacher: str = "paper",
    randomize: bool = True,
) -> list[str]:
    """One dataset per (task, source, replacement): correction episodes, one per seed."""
    written = []
    with datasets_path(out):
        for task, source, replacement in tqdm(
            triples, desc="correction episodes", unit="dataset", file=sys.stderr
        ):
            recorder = EpisodeRecorder(_ee_pose_env(task, replacement))
            oracle = CorrectionOracle(recorder, source, teacher)
            dataset_id = f"tooltransfer/corrections/{task}-{source}-to-{replacement}-v0"
            kept, matrices = [], {}
            for seed in seeds:
                plan = task_model(demonstrate(task, source, seed, randomize=randomize)).plan()
                matrices[seed] = oracle.collect(plan, seed=seed)
                kept.append(recorder.episodes[-1])  # an undone pass was replayed: keep the last
            description = (
                f"{task} planned with the {source} and executed with the {replacement} while "
                f"the {teacher!r} teacher corrected it at each keyframe; the matrices are in "
                "corrections/seed<N>.npz beside this dataset."
            )
            written.append(_write(dataset_id, recorder, kept, description))
            folder = out / dataset_id / "corrections"
            folder.mkdir(parents=True, exist_ok=True)
            for seed, matrix in matrices.items():
                matrix.save(folder / f"seed{seed}.npz")
            oracle.close()
    return written


def _pairs(text: str) -> list[str]:
    return [part.strip() for part in text.split(",") if part.strip()]


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Command-line options (``tooltransfer-export --help``)."""
    parser = argparse.ArgumentParser(
        prog="tooltransfer-export", description=__doc__.splitlines()[0]
    )
    parser.add_argument("what", choices=("demos", "corrections"), help="which episodes to export")
    parser.add_argument(
        "--tasks", type=_pairs, default=list(tools.TASKS), help="tasks (default all)"
    )
    parser.add_argument(
        "--tools",
        type=_pairs,
        default=list(tools.BUILTIN_TOOLS),
        help="demos: the demonstrating tools (default: the five built-in tools)",
    )
    parser.add_argument(
        "--sources", type=_pairs, default=list(tools.SOURCE_TOOLS), help="corrections: source tools"
    )
    parser.add_argument(
        "--replacements",
        type=_pairs,
        default=list(tools.REPLACEMENT_TOOLS),
        help="corrections: replacement tools",
    )
    parser.add_argument("--seeds", type=_pairs, default=["0"], help="episode seeds (default 0)")
    parser.add_argument(
        "--teacher", default="paper", help="corrections: the teacher (default paper)"
    )
    parser.add_argument(
        "--no-randomize", dest="randomize", action="store_false", help="the paper's fixed reset"
    )
    parser.add_argument(
        "--out",
        type=Path,
        default=Path("results/minari"),
        help="datasets folder (default results/minari)",
    )
    return parser.parse_args(argv)


def main(argv: list[str] | None = None) -> None:
    """Console entry point; bad options exit with a one-line error."""
    args = parse_args(argv)
    try:
        seeds = [int(seed) for seed in args.seeds]
        if args.what == "demos":
            pairs = [(task, tool) for task in args.tasks for tool in args.tools]
            written = export_demonstrations(args.out, pairs, seeds, args.randomize)
        else:
            triples = [
                (task, source, replacement)
                for task in args.tasks
                for source in args.sources
                for replacement in args.replacements
            ]
            written = export_corrections(args.out, triples, seeds, args.teacher, args.randomize)
    except ValueError as error:
        sys.exit(f"tooltransfer-export: error: {error}")
    print(f"wrote {len(written)} datasets under {args.out}:")
    for dataset_id in written:
        print(f"  {dataset_id}")
    print(
        f'load with: MINARI_DATASETS_PATH={args.out} python -c "import minari; '
        f"minari.load_dataset('{written[0]}')\""
        if written
        else ""
    )


if __name__ == "__main__":
    main()
