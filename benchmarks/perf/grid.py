"""Performance section of the benchmark grid: cost per execution against its raw physics.

Runs the paper grid (seed 0, every default learner, ``--workers 2``, local pool) into a
temporary directory and measures its wall time and the CPU time of the driver and its workers
(``getrusage``; the machine may be shared, so CPU time is the cost that does not depend on
what else runs).  Its limit is the physics: every cell's execution simulates ``steps`` control
steps of ``frame_skip`` physics steps each, whose raw cost is measured per scene by replaying
the controls of one execution in that scene with bare ``mj_step`` calls (the same physics,
no controller, no Python between steps; CPU time, best of five).  The machine's speed drifts by
tens of percent over minutes, so the price is taken before, between and after the runs, and
each run is set against the mean of the two prices either side of it.  Reported: executions per
CPU-second (per core), CPU seconds per execution, the raw physics seconds of one execution,
their ratio (target ≤ 1.5), and the projected CPU hours of a 100,000-execution run.

The grid's cost includes everything a cell needs: demonstrating and planning, collecting the
correction matrix (oracle episodes, simulated too but not counted as the cell's physics),
fitting the learners, and the execution itself.

:func:`physics_split` is the measure the machine's drift cannot hide: the same grid's units
run one after another in this process, every ``mj_step`` call timed, so the physics the grid
really simulates (distinct executions and correction episodes) and everything else come out of
one run; the physics alone, spread over two cores, is the floor of the grid's wall time.
"""

from __future__ import annotations

import contextlib
import io
import resource
import tempfile
import time
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

import mujoco
import numpy as np

from tooltransfer_env.benchmarks.grid import cli as grid
from tooltransfer_env.benchmarks.grid import pipeline, worker_cache
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.benchmarks.grid.storage import read_cells
from tooltransfer_env.benchmarks.perf import SEED, Row
from tooltransfer_env.cache import cache_at
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.skills.demos import demonstrate, plan_targets, task_model

WORKERS = 2
PLANNED_BY = "hammer"
"""Source tool of the execution whose controls are replayed to time a scene's raw physics."""
LARGE_RUN = 100_000
"""Executions of the run whose cost is projected."""
_STATE = mujoco.mjtState.mjSTATE_INTEGRATION


def _cpu_seconds() -> float:
    """User + system CPU seconds of this process and its waited-for children."""
    total = 0.0
    for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN):
        usage = resource.getrusage(who)
        total += usage.ru_utime + usage.ru_stime
    return total


def physics_step_seconds(task: str, tool: str, repeats: int = 5) -> float:
    """Seconds of one raw ``mj_step`` in the scene of ``task`` with ``tool`` (best of repeats).

    The controls of executing ``PLANNED_BY``'s plan with ``tool`` (seed 0) are recorded, then
    replayed from the same initial state with bare ``mj_step`` calls.
    """
    env = ToolTransferEnv(task=task, tool=tool, control_mode="ee_pose")
    plan = task_model(demonstrate(task, PLANNED_BY, SEED)).plan()
    env.reset(seed=SEED)
    initial = np.empty(mujoco.mj_stateSize(env.model, _STATE))
    mujoco.mj_getState(env.model, env.data, initial, _STATE)
    targets = plan_targets(plan, env.dt, env.tcp_pose())
    controls = np.empty((len(targets), env.model.nu))
    for i, target in enumerate(targets):
        env.step(target)
        controls[i] = env.data.ctrl
    best = np.inf
    data = mujoco.MjData(env.model)
    for _ in range(repeats):
        mujoco.mj_setState(env.model, data, initial, _STATE)
        mujoco.mj_forward(env.model, data)
        start = time.process_time()  # CPU time, as the grid's cost is measured
        for control in controls:
            data.ctrl[:] = control
            mujoco.mj_step(env.model, data, env.frame_skip)
        best = min(best, time.process_time() - start)
    return best / (len(controls) * env.frame_skip)


Scene = tuple[str, str]
"""(task, tool) of a scene whose physics is priced."""


def step_prices(scenes: Iterable[Scene]) -> dict[Scene, float]:
    """Seconds of one raw ``mj_step`` in each scene, priced now."""
    return {scene: physics_step_seconds(*scene) for scene in sorted(set(scenes))}


def raw_physics_seconds(records: Iterable[CellRecord], prices: dict[Scene, float]) -> float:
    """Raw ``mj_step`` seconds of the executions in ``records`` (their ``steps``) at ``prices``."""
    frame_skip = ToolTransferEnv().frame_skip
    return sum(
        r.outcome.steps * frame_skip * prices[r.cell.demo_task, r.cell.replacement_tool]
        for r in records
        if r.outcome is not None
    )


def run_grid(out: Path, options: Sequence[str] = ()) -> tuple[float, float, list[CellRecord]]:
    """Run ``tooltransfer-bench`` into ``out``: (wall s, CPU s of driver + workers, records)."""
    args = grid.parse_args(["--out", str(out), "--workers", str(WORKERS), *options])
    wall, cpu = time.perf_counter(), _cpu_seconds()
    with contextlib.redirect_stdout(io.StringIO()):
        grid.run(args)
    wall, cpu = time.perf_counter() - wall, _cpu_seconds() - cpu
    return wall, cpu, read_cells(out)


def _executions(records: Iterable[CellRecord]) -> int:
    return sum(r.ok for r in records)


def throughput_rows(
    wall: float, cpu: float, records: list[CellRecord], label: str, physics: float
) -> list[Row]:
    """Executions/s, cost per execution and its ratio to raw physics, and a 10⁵ projection.

    ``physics``: raw ``mj_step`` seconds of one execution.
    """
    executions = _executions(records)
    per_cpu_second = executions / cpu
    projected_hours = LARGE_RUN / per_cpu_second / 3600
    section = f"grid {label}"
    return [
        Row(section, "executions", executions, "cells"),
        Row(section, f"wall time ({WORKERS} workers)", wall, "s"),
        Row(section, "CPU time (driver + workers)", cpu, "s"),
        Row(section, "executions/s (wall)", executions / wall, "1/s"),
        Row(section, "executions/s per core (CPU)", per_cpu_second, "1/s"),
        Row(section, "CPU s per execution", cpu / executions, "s"),
        Row(section, "raw mj_step s of one execution", physics, "s"),
        Row(section, "cost / raw physics", cpu / executions / physics, "x"),
        Row(section, f"projected {LARGE_RUN:,} executions", projected_hours, "core-h"),
    ]


def paper_grid() -> list[Row]:
    """The paper grid (324 executions, seed 0) on the local pool with 2 workers, twice.

    First with an empty user cache (a new machine: every DMP plan is fitted and integrated),
    then again with the plans the first run left there (every later run of the grid).  The
    physics is priced before, between and after the two runs.
    """
    args = grid.parse_args([])
    replacements = grid.configuration(args)["replacements"]
    scenes = [(task, tool) for task in args.tasks for tool in replacements]
    prices = [step_prices(scenes)]
    runs = []
    with tempfile.TemporaryDirectory() as cache, cache_at(Path(cache)):
        for label in ("paper (seed 0), empty cache", "paper (seed 0), plans cached"):
            with tempfile.TemporaryDirectory() as out:
                runs.append((label, *run_grid(Path(out))))
            prices.append(step_prices(scenes))
    rows = []
    for (label, wall, cpu, records), before, after in zip(
        runs, prices[:-1], prices[1:], strict=True
    ):
        bracket = {scene: (before[scene] + after[scene]) / 2 for scene in before}
        physics = raw_physics_seconds(records, bracket) / _executions(records)
        drift = raw_physics_seconds(records, after) / raw_physics_seconds(records, before) - 1
        rows += throughput_rows(wall, cpu, records, label, physics)
        rows.append(Row(f"grid {label}", "raw mj_step price drift over the run", 100 * drift, "%"))
    return rows


@contextlib.contextmanager
def _timed_mj_step() -> Iterator[list[float]]:
    """Count the CPU seconds spent in ``mujoco.mj_step`` (a one-item list) in the block."""
    step, spent = mujoco.mj_step, [0.0]

    def timed(*arguments: object) -> None:
        start = time.process_time()
        step(*arguments)
        spent[0] += time.process_time() - start

    mujoco.mj_step = timed
    try:
        yield spent
    finally:
        mujoco.mj_step = step


def physics_split() -> list[Row]:
    """The paper grid's units in this process, plans cached: CPU s in ``mj_step`` and the rest."""
    args = grid.parse_args([])
    units = grid.units_of(args, grid.configuration(args))
    with tempfile.TemporaryDirectory() as scratch:
        jobs = [
            pipeline.UnitJob(unit, args.teacher, args.randomize, Path(scratch) / "unused.npz")
            for unit in units
        ]
        worker_cache.clear()  # nothing executed before counts
        for unit in units:  # plans made (or read) and scenes compiled before the timing
            for task in (unit.correction_task, *unit.demo_tasks):
                worker_cache.plan(task, unit.source_tool, unit.seed, args.randomize)
                worker_cache.env(task, unit.replacement_tool, args.randomize)
        with _timed_mj_step() as physics:
            start = time.process_time()
            for job in jobs:
                for _ in pipeline.run_unit(job):
                    pass
            total = time.process_time() - start
    section = "grid paper (seed 0), one process"
    return [
        Row(section, "CPU s in mj_step", physics[0], "s"),
        Row(section, "CPU s of everything else", total - physics[0], "s"),
        Row(
            section,
            f"physics alone on {WORKERS} cores: the wall floor",
            physics[0] / WORKERS,
            "s",
        ),
    ]


if __name__ == "__main__":  # this section alone: python -m tooltransfer_env.benchmarks.perf.grid
    from tooltransfer_env.benchmarks.perf import format_table

    print(format_table(paper_grid() + physics_split()))
