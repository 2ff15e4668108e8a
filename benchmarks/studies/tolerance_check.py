"""Does each task tolerate what its teaching tolerance says?  Measured with every tool.

``python -m tooltransfer_env.benchmarks.studies.tolerance_check --seeds 0,1,2,3,4 --combined``
prints, per task and built-in tool, how often the tool's own plan still achieves the task when
the tool is held displaced about its tooltip by each corner of the task's tolerance
(:class:`~tooltransfer_env.tasks.base.TeachingTolerance`), for the whole plan:

* tooltip-position tolerance: the tool turned about the tooltip's x, y and z axes by each
  axis's ``rotation`` half-range, both ways, one axis at a time;
* orientation tolerance: the tooltip slid along x, y and z by each ``slide`` half-range;
* ``--combined``: also the region's outer corners, every axis at its limit at once (the
  teacher's turns are rotation vectors, so a corner's turn is the vector of its limits).

The minimal-effort teacher confirms poses anywhere inside these for the tool it is given, a
replacement tool, so a tolerance is honest when every replacement tool succeeds at its corners
on every seed.  ``--tools`` chooses the tools (source tools show where a task's tolerance
depends on the tool); ``--scales 0.5,1,1.5`` tries the corners scaled, to show where the task
stops tolerating.
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from tooltransfer_env import geometry as geo
from tooltransfer_env import tasks, tools
from tooltransfer_env.benchmarks.grid import worker_cache
from tooltransfer_env.geometry import Array
from tooltransfer_env.provenance import commit, versions
from tooltransfer_env.selection import add_own_plan_options, own_plan_selection
from tooltransfer_env.skills.demos import execute_plan
from tooltransfer_env.skills.plan import Plan
from tooltransfer_env.tasks.base import SUCCESS_THRESHOLD, TeachingTolerance

AXES = "xyz"


@dataclass(frozen=True)
class Corner:
    """One extreme of a tolerance: a turn (rotation vector, rad) or a slide (m) of the tooltip.

    Both are 3-vectors in the tooltip frame; a corner of one axis has one non-zero component.
    """

    kind: str
    """``"turn"`` or ``"slide"``."""
    vector: tuple[float, float, float]
    """The rotation vector (rad) of a turn, or the displacement (m) of a slide."""

    @property
    def label(self) -> str:
        """``turn x +30°``, ``slide y -30 mm``, ``turn x +30° y -5° z +5°``."""
        parts = [
            f"{axis} {np.degrees(value):+.0f}°"
            if self.kind == "turn"
            else f"{axis} {value * 1e3:+.0f} mm"
            for axis, value in zip(AXES, self.vector, strict=True)
            if value != 0.0
        ]
        return f"{self.kind} {' '.join(parts)}"

    def pose(self) -> Array:
        """The displacement as a pose in the tooltip frame."""
        if self.kind == "slide":
            return geo.make_pose(np.asarray(self.vector), geo.IDENTITY_QUAT)
        return geo.make_pose(np.zeros(3), geo.quat_from_rotvec(np.asarray(self.vector)))


def corners(
    tolerance: TeachingTolerance, scale: float = 1.0, combined: bool = False
) -> list[Corner]:
    """The corners of ``tolerance``, each ``scale`` times as far (none for a zero tolerance).

    ``combined`` adds the outer corners: every signed combination of the non-zero axes.
    """
    found = []
    for kind, limits in (("turn", tolerance.rotation), ("slide", tolerance.slide)):
        limits = np.asarray(limits) * scale
        free = [axis for axis in range(3) if limits[axis] > 0.0]
        for axis, sign in itertools.product(free, (1.0, -1.0)):
            vector = np.zeros(3)
            vector[axis] = sign * limits[axis]
            found.append(Corner(kind, tuple(vector)))
        if combined and len(free) > 1:
            for signs in itertools.product((1.0, -1.0), repeat=len(free)):
                vector = np.zeros(3)
                vector[free] = np.array(signs) * limits[free]
                found.append(Corner(kind, tuple(vector)))
    return found


def displaced_plan(plan: Plan, tooltip_in_tcp: Array, corner: Corner) -> Plan:
    """``plan`` with the tool displaced by ``corner`` about its tooltip at every pose."""
    change = geo.compose(geo.compose(tooltip_in_tcp, corner.pose()), geo.inverse(tooltip_in_tcp))
    return plan.transformed(lambda poses: geo.compose(poses, change))


def performance(task: str, tool: str, corner: Corner, seed: int) -> float:
    """Performance of ``tool``'s own plan for ``task``, displaced by ``corner``, in ``seed``."""
    with threadpool_limits(limits=1):
        plan = worker_cache.plan(task, tool, seed, True)
        env = worker_cache.env(task, tool, True)
        tooltip = env.scene.tool.tooltip_in_tcp(task)
        return execute_plan(env, displaced_plan(plan, tooltip, corner), seed).performance


@dataclass(frozen=True)
class CornerResult:
    """One task, tool and corner over the seeds."""

    task: str
    tool: str
    corner: Corner
    performances: tuple[float, ...]

    @property
    def successes(self) -> int:
        """Seeds on which the displaced plan achieved the task (performance ≥ 0.85)."""
        return sum(value >= SUCCESS_THRESHOLD for value in self.performances)


def check(
    task_names: Sequence[str],
    seeds: list[int],
    scales: list[float],
    workers: int = 1,
    tool_names: tuple[str, ...] = tools.BUILTIN_TOOLS,
    combined: bool = False,
) -> list[CornerResult]:
    """Every (task, tool, corner) over ``seeds``, in ``workers`` processes (progress bar)."""
    cells = [
        (task, tool, corner)
        for task in task_names
        for scale in scales
        for corner in corners(tasks.make(task).teaching, scale, combined)
        for tool in tool_names
    ]
    jobs = [(*cell, seed) for cell in cells for seed in seeds]
    with ProcessPoolExecutor(workers) as pool:
        runs = pool.map(performance, *zip(*jobs, strict=True))
        values = list(tqdm(runs, total=len(jobs), unit="run"))
    per_cell = len(seeds)
    return [
        CornerResult(*cell, tuple(values[index * per_cell : (index + 1) * per_cell]))
        for index, cell in enumerate(cells)
    ]


def table(results: list[CornerResult]) -> str:
    """Markdown: per task, the seeds that succeeded at each corner (rows) with each tool."""
    lines = []
    for task in dict.fromkeys(result.task for result in results):
        mine = [result for result in results if result.task == task]
        tools_shown = list(dict.fromkeys(result.tool for result in mine))
        lines += [f"| {task}: corner | " + " | ".join(tools_shown) + " |"]
        lines.append("|---|" + "---:|" * len(tools_shown))
        for label in dict.fromkeys(result.corner.label for result in mine):
            by_tool = {r.tool: r for r in mine if r.corner.label == label}
            cells = [
                f"{by_tool[tool].successes}/{len(by_tool[tool].performances)}"
                for tool in tools_shown
            ]
            lines.append(f"| {label} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines).rstrip()


def _numbers(text: str) -> list[float]:
    return [float(value) for value in text.split(",")]


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_own_plan_options(parser)
    parser.add_argument("--scales", default="1", help="comma-separated multiples of each corner")
    parser.add_argument(
        "--combined", action="store_true", help="also the outer corners (every axis at once)"
    )
    parser.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    args = parser.parse_args(argv)
    scales = _numbers(args.scales)
    if any(scale < 0 for scale in scales):
        parser.error(f"--scales must be >= 0; got {args.scales}")
    try:
        selection = own_plan_selection(args)
    except ValueError as error:
        parser.error(str(error))
    seeds = list(selection.seeds)
    results = check(selection.tasks, seeds, scales, args.workers, selection.tools, args.combined)
    print(
        f"Seeds on which each tool's own plan succeeds, displaced by each corner (seeds "
        f"{','.join(args.seeds)}, scales {args.scales}). Computed with {versions().describe()}; "
        f"commit `{commit()}`.\n"
    )
    print(table(results))


if __name__ == "__main__":
    main()
