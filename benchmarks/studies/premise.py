"""The benchmark's premise, measured: own tools repeat their task, borrowed plans fail.

``python -m tooltransfer_env.benchmarks.studies.premise --seeds 0,1,2,3,4`` prints two markdown
tables:

* **own tool** - each tool's own demonstration, planned with its DMP and executed with that
  tool, for every task (paper Sec. 5.1: demonstrations were re-recorded until the DMP repeated
  the task); every entry should be ≥ 0.9;
* **untransformed** - each source tool's plan executed unchanged with each replacement tool,
  the 18 within-task cells (paper Figs. 7-8: 0.124 / 0.129 on average, 2 of 18 cells ≥ 95 %);
  the premise of transfer is that these mostly fail (mean ≤ 0.3).

The tests run the same functions on one seed per cell.
"""

from __future__ import annotations

import argparse
import itertools
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from tooltransfer_env import tools
from tooltransfer_env.benchmarks.grid import worker_cache
from tooltransfer_env.benchmarks.studies.competence import within_task_cells
from tooltransfer_env.selection import FIVE_SEEDS, add_cell_options, cell_selection
from tooltransfer_env.skills.demos import execute_plan
from tooltransfer_env.tasks import TASKS

ALL_TOOLS = tools.SOURCE_TOOLS + tools.REPLACEMENT_TOOLS
"""The built-in tools, sources first."""


def performance(task: str, planned_with: str, executed_with: str, seed: int) -> float:
    """Performance of ``planned_with``'s DMP plan for ``task``, executed with ``executed_with``.

    Plans and envs come from the grid workers' caches, so a table reuses them across its cells.
    """
    with threadpool_limits(limits=1):
        plan = worker_cache.plan(task, planned_with, seed, True)
        env = worker_cache.env(task, executed_with, True)
        return execute_plan(env, plan, seed).performance


def own_tool_cells() -> list[tuple[str, str, str]]:
    """(task, tool, tool) for every task and built-in tool."""
    return [(task, tool, tool) for task in TASKS for tool in ALL_TOOLS]


def _table(header: list[str], rows: list[list[str]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(row) + " |" for row in rows]
    return "\n".join(lines)


def own_tool_table(scores: dict[tuple[str, str, str], list[float]]) -> str:
    """Mean performance over seeds: tasks × tools."""
    rows = [
        [task, *(f"{np.mean(scores[task, tool, tool]):.2f}" for tool in ALL_TOOLS)]
        for task in TASKS
    ]
    return _table(["task", *ALL_TOOLS], rows)


def untransformed_table(scores: dict[tuple[str, str, str], list[float]]) -> str:
    """Mean performance over seeds per cell, then per replacement tool and the share ≥ 95 %."""
    replacements = tools.REPLACEMENT_TOOLS
    rows = [
        [task, source, *(f"{np.mean(scores[task, source, r]):.2f}" for r in replacements)]
        for task, source in itertools.product(TASKS, tools.SOURCE_TOOLS)
    ]
    cells = {replacement: [] for replacement in tools.REPLACEMENT_TOOLS}
    for (_, _, replacement), values in scores.items():
        cells[replacement].append(np.mean(values))
    rows.append(["mean", "", *(f"{np.mean(cells[r]):.3f}" for r in tools.REPLACEMENT_TOOLS)])
    rows.append(
        ["share ≥ 95 %", "", *(f"{np.mean(np.array(cells[r]) >= 0.95):.0%}" for r in cells)]
    )
    return _table(["task", "source", *tools.REPLACEMENT_TOOLS], rows)


def measure(
    cells: list[tuple[str, str, str]], seeds: list[int], workers: int
) -> dict[tuple[str, str, str], list[float]]:
    """Performance of every cell for every seed, in ``workers`` processes (progress bar)."""
    jobs = [(*cell, seed) for cell in cells for seed in seeds]
    with ProcessPoolExecutor(workers) as pool:
        runs = pool.map(performance, *zip(*jobs, strict=True))
        values = list(tqdm(runs, total=len(jobs), unit="run"))
    scores: dict[tuple[str, str, str], list[float]] = {cell: [] for cell in cells}
    for (task, first, second, _), value in zip(jobs, values, strict=True):
        scores[task, first, second].append(value)
    return scores


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_cell_options(parser, ("seeds",), {"seeds": FIVE_SEEDS})
    parser.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    args = parser.parse_args(argv)
    try:
        seeds = list(cell_selection(args).seeds)
    except ValueError as error:
        parser.error(str(error))
    shown = ",".join(map(str, seeds))
    print(f"Own tool: its DMP plan executed with it, mean over seeds {shown}\n")
    print(own_tool_table(measure(own_tool_cells(), seeds, args.workers)))
    print(f"\nUntransformed: the source plan executed with the replacement, seeds {shown}\n")
    print(untransformed_table(measure(within_task_cells(), seeds, args.workers)))


if __name__ == "__main__":
    main()
