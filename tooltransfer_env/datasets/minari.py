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

Every option is checked before any episode runs (unknown tasks and tools, seeds that are not
distinct integers >= 0, an ``--out`` that is a file, below a file or not writable), each a
one-line error.  A finished dataset holds :data:`DONE_FILE`; a rerun with the same options
skips it (so a rerun after an interrupted export does only the rest), and a dataset folder
made with other options or left unfinished is refused unless ``--overwrite`` is given.

Episodes are recorded by :class:`EpisodeRecorder` and written with
``minari.create_dataset_from_buffers`` (Minari's ``DataCollector`` would also do, but it needs
JAX only to append nested step data, which a flat ``Box`` env does not have).
"""

from __future__ import annotations

import argparse
import contextlib
import json
import os
import shutil
import sys
import warnings
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import gymnasium as gym
import numpy as np
from tqdm import tqdm

from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.corrections.teachers import DEFAULT_TEACHER, load_teacher
from tooltransfer_env.envs.registration import env_id
from tooltransfer_env.selection import add_cell_options, cell_selection
from tooltransfer_env.skills.demos import demonstrate, execute_plan, task_model
from tooltransfer_env.validation import check_output_dir

INFO_KEYS = ("score", "performance", "success")
"""The per-step info entries kept in the datasets."""
AUTHOR = "tooltransfer_env"
DONE_FILE = "tooltransfer_export.json"
"""Written into a dataset's folder once it is complete, holding the options that made it."""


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


def demos_id(task: str, tool: str) -> str:
    """The id of the dataset of ``tool``'s demonstrations of ``task``."""
    return f"tooltransfer/demos/{task}-{tool}-v0"


def corrections_id(task: str, source: str, replacement: str) -> str:
    """The id of the dataset of ``task``'s correction episodes, ``source`` to ``replacement``."""
    return f"tooltransfer/corrections/{task}-{source}-to-{replacement}-v0"


def export_options(
    seeds: Sequence[int], randomize: bool, teacher: str | None = None
) -> dict[str, Any]:
    """The options a dataset was made with, as its :data:`DONE_FILE` holds them."""
    options: dict[str, Any] = {"seeds": [int(seed) for seed in seeds], "randomize": randomize}
    return options if teacher is None else {**options, "teacher": teacher}


def dataset_state(out: Path, dataset_id: str, options: dict[str, Any]) -> str:
    """``"absent"``, ``"finished"`` (complete, made with ``options``) or ``"other"``.

    ``"other"``: the folder exists but is unfinished (an interrupted export) or was made with
    other options.
    """
    folder = out / dataset_id
    if not folder.exists():
        return "absent"
    try:
        done = json.loads((folder / DONE_FILE).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return "other"
    return "finished" if done == options else "other"


def check_existing(
    out: Path, dataset_ids: Sequence[str], options: dict[str, Any], overwrite: bool
) -> list[str]:
    """The datasets already finished with ``options`` (skipped unless ``overwrite``).

    Raises:
        ValueError: without ``overwrite``, a dataset folder that is unfinished or was made with
            other options.
    """
    states = {dataset_id: dataset_state(out, dataset_id, options) for dataset_id in dataset_ids}
    other = [dataset_id for dataset_id, state in states.items() if state == "other"]
    if other and not overwrite:
        more = f" and {len(other) - 3} more" if len(other) > 3 else ""
        raise ValueError(
            f"{out} already holds {len(other)} dataset(s) left unfinished or made with other "
            f"options ({', '.join(other[:3])}{more}); pass --overwrite to replace them, or use "
            "another --out"
        )
    return [] if overwrite else [i for i, state in states.items() if state == "finished"]


def _begin(out: Path, dataset_id: str, options: dict[str, Any], overwrite: bool) -> bool:
    """Whether to write the dataset (False: finished with ``options``); clears one replaced."""
    check_existing(out, [dataset_id], options, overwrite)
    state = dataset_state(out, dataset_id, options)
    if state == "finished" and not overwrite:
        return False
    if state != "absent":
        shutil.rmtree(out / dataset_id)
    return True


def _finish(out: Path, dataset_id: str, options: dict[str, Any]) -> None:
    """Mark the dataset complete (:data:`DONE_FILE`, written last and atomically)."""
    done = out / dataset_id / DONE_FILE
    temporary = done.with_suffix(".tmp")
    temporary.write_text(json.dumps(options, sort_keys=True) + "\n", encoding="utf-8")
    os.replace(temporary, done)


def export_demonstrations(
    out: Path,
    pairs: Sequence[tuple[str, str]],
    seeds: Sequence[int],
    randomize: bool = True,
    overwrite: bool = False,
) -> list[str]:
    """One dataset per (task, tool): the tool's demonstration of the task executed per seed.

    A dataset finished with the same options is skipped (not in the returned ids) unless
    ``overwrite``; one unfinished or made with other options needs ``overwrite``.
    """
    written = []
    options = export_options(seeds, randomize)
    with datasets_path(out):
        for task, tool in tqdm(pairs, desc="demonstrations", unit="dataset", file=sys.stderr):
            dataset_id = demos_id(task, tool)
            if not _begin(out, dataset_id, options, overwrite):
                continue
            recorder = EpisodeRecorder(_ee_pose_env(task, tool))
            for seed in seeds:
                plan = task_model(demonstrate(task, tool, seed, randomize=randomize)).plan()
                execute_plan(recorder, plan, seed=seed)
            description = (
                f"The {tool}'s keyframe demonstration of {task}, planned with its DMP and "
                f"executed in ee_pose control; seeds {list(seeds)}."
            )
            written.append(_write(dataset_id, recorder, recorder.episodes, description))
            _finish(out, dataset_id, options)
            recorder.close()
    return written


def export_corrections(
    out: Path,
    triples: Sequence[tuple[str, str, str]],
    seeds: Sequence[int],
    teacher: str = DEFAULT_TEACHER,
    randomize: bool = True,
    overwrite: bool = False,
) -> list[str]:
    """One dataset per (task, source, replacement): correction episodes, one per seed.

    Finished datasets are skipped as in :func:`export_demonstrations`.
    """
    written = []
    options = export_options(seeds, randomize, teacher)
    with datasets_path(out):
        for task, source, replacement in tqdm(
            triples, desc="correction episodes", unit="dataset", file=sys.stderr
        ):
            dataset_id = corrections_id(task, source, replacement)
            if not _begin(out, dataset_id, options, overwrite):
                continue
            recorder = EpisodeRecorder(_ee_pose_env(task, replacement))
            oracle = CorrectionOracle(recorder, source, teacher)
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
            _finish(out, dataset_id, options)
            oracle.close()
    return written


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    """Command-line options (``tooltransfer-export --help``)."""
    parser = argparse.ArgumentParser(
        prog="tooltransfer-export", description=__doc__.splitlines()[0]
    )
    parser.add_argument("what", choices=("demos", "corrections"), help="which episodes to export")
    add_cell_options(
        parser,
        ("tasks", "tools", "sources", "replacements", "seeds"),
        helps={
            "tasks": "tasks (default all)",
            "tools": "demos: the demonstrating tools (default: the five built-in tools)",
            "sources": "corrections: source tools",
            "replacements": "corrections: replacement tools",
            "seeds": "episode seeds: distinct integers >= 0, comma-separated (default 0)",
        },
    )
    parser.add_argument(
        "--teacher",
        default=DEFAULT_TEACHER,
        help=f"corrections: the teacher, as in tooltransfer-bench (default {DEFAULT_TEACHER})",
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
    parser.add_argument(
        "--overwrite",
        action="store_true",
        help="replace datasets already in --out (default: skip those finished with the same "
        "options, refuse others)",
    )
    return parser.parse_args(argv)


def plan_export(args: argparse.Namespace) -> tuple[list[int], list[tuple[str, ...]], list[str]]:
    """Check every option before any work: the seeds, the work items, the ids finished already.

    Raises:
        ValueError: an unknown task, tool or teacher (the message lists the valid ones), bad
            seeds, a bad ``--out`` or, without ``--overwrite``, a dataset there that is
            unfinished or was made with other options.
    """
    selection = cell_selection(args)
    seeds = list(selection.seeds)
    if args.what == "demos":
        items: list[tuple[str, ...]] = [
            (task, tool) for task in selection.tasks for tool in selection.tools
        ]
        ids = [demos_id(*item) for item in items]
        options = export_options(seeds, args.randomize)
    else:
        items = [
            (task, source, replacement)
            for task in selection.tasks
            for source in selection.sources
            for replacement in selection.replacements
        ]
        load_teacher(args.teacher)
        ids = [corrections_id(*item) for item in items]
        options = export_options(seeds, args.randomize, args.teacher)
    check_output_dir(args.out, "--out")
    return seeds, items, check_existing(args.out, ids, options, args.overwrite)


def main(argv: list[str] | None = None) -> None:
    """Console entry point; bad options exit (code 2) with a one-line error before any work."""
    args = parse_args(argv)
    try:
        seeds, items, finished = plan_export(args)
    except ValueError as error:
        print(f"tooltransfer-export: error: {error}", file=sys.stderr)
        raise SystemExit(2) from None
    for dataset_id in finished:
        print(f"skipping {dataset_id}: finished with the same options (--overwrite redoes it)")
    try:
        if args.what == "demos":
            written = export_demonstrations(args.out, items, seeds, args.randomize, args.overwrite)
        else:
            written = export_corrections(
                args.out, items, seeds, args.teacher, args.randomize, args.overwrite
            )
    except ValueError as error:
        sys.exit(f"tooltransfer-export: error: {error}")
    print(f"wrote {len(written)} datasets under {args.out}:")
    for dataset_id in written:
        print(f"  {dataset_id}")
    if written or finished:
        print(
            f'load with: MINARI_DATASETS_PATH={args.out} python -c "import minari; '
            f"minari.load_dataset('{(written or finished)[0]}')\""
        )


if __name__ == "__main__":
    main()
