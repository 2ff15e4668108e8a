"""Does each task tolerate what its teaching tolerance says?  Measured with every tool.

``python -m tooltransfer_env.benchmarks.tolerance_check --seeds 0,1,2,3,4,5,6,7,8,9`` prints,
per task and built-in tool, how often the tool's own plan still achieves the task when the
tool is held displaced about its tooltip by each corner of the task's tolerance
(:class:`~tooltransfer_env.tasks.base.TeachingTolerance`), for the whole plan:

* tooltip-position tolerance: the working normal tilted by ``normal_cone`` about the
  tooltip's x and y axes, and the tool spun by ``spin_tolerance`` about its z axis (the
  normal), each both ways;
* orientation tolerance: the tooltip slid by ``slide_range`` along each slide axis, both ways;
* ``--combined``: also each tilt together with each spin (the region's outer corners).

The minimal-effort teacher confirms poses anywhere inside these for the tool it is given, a
replacement tool, so a tolerance is honest when every replacement tool succeeds at its corners
on every seed.  The source tools are shown too: where they fail, the task's tolerance depends
on the tool (``--tools`` chooses).  ``--scales 0.5,1,1.5`` also tries the
corners scaled, to show where the task stops tolerating.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass

import numpy as np
from threadpoolctl import threadpool_limits
from tqdm import tqdm

from tooltransfer_env import geometry as geo
from tooltransfer_env import tasks, tools
from tooltransfer_env.benchmarks import worker_cache
from tooltransfer_env.demos import execute_plan
from tooltransfer_env.geometry import Array
from tooltransfer_env.plan import Plan
from tooltransfer_env.tasks.base import SUCCESS_THRESHOLD, TeachingTolerance
from tooltransfer_env.validation import choice_list


@dataclass(frozen=True)
class Corner:
    """One extreme of a tolerance: a turn (rad) or a slide (m) along a tooltip-frame axis.

    With ``then``, a tilt followed by a spin, the way the teacher composes its turn.
    """

    kind: str
    """``"tilt"``, ``"spin"`` or ``"slide"``."""
    axis: tuple[float, float, float]
    """Unit axis in the tooltip frame."""
    amount: float
    """Signed angle (rad) of a turn, or signed distance (m) of a slide."""
    then: Corner | None = None
    """A spin applied after this tilt (a combined corner)."""

    @property
    def label(self) -> str:
        """``tilt x +10°``, ``spin z -10°``, ``slide y +15 mm``, ``tilt y -5° + spin z +5°``."""
        names = {(1.0, 0.0, 0.0): "x", (0.0, 1.0, 0.0): "y", (0.0, 0.0, 1.0): "z"}
        axis = names.get(tuple(float(a) for a in self.axis), str(self.axis))
        if self.kind == "slide":
            text = f"{self.kind} {axis} {self.amount * 1e3:+.0f} mm"
        else:
            text = f"{self.kind} {axis} {np.degrees(self.amount):+.1f}°"
        return text if self.then is None else f"{text} + {self.then.label}"

    def pose(self) -> Array:
        """The displacement as a pose in the tooltip frame."""
        if self.kind == "slide":
            pose = geo.make_pose(self.amount * np.asarray(self.axis), [1.0, 0.0, 0.0, 0.0])
        else:
            pose = geo.make_pose(np.zeros(3), geo.quat_from_axis_angle(self.axis, self.amount))
        return pose if self.then is None else geo.compose(pose, self.then.pose())


def corners(
    tolerance: TeachingTolerance, scale: float = 1.0, combined: bool = False
) -> list[Corner]:
    """The corners of ``tolerance``, each ``scale`` times as far (none for a zero tolerance).

    ``combined`` adds every tilt followed by every spin.
    """
    found = []
    for sign in (1.0, -1.0):
        if tolerance.normal_cone > 0.0:
            for axis in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)):
                found.append(Corner("tilt", axis, sign * scale * tolerance.normal_cone))
        if tolerance.spin_tolerance > 0.0:
            found.append(Corner("spin", (0.0, 0.0, 1.0), sign * scale * tolerance.spin_tolerance))
        for axis in tolerance.slide_axes:
            found.append(Corner("slide", tuple(axis), sign * scale * tolerance.slide_range))
    if combined:
        tilts = [corner for corner in found if corner.kind == "tilt"]
        spins = [corner for corner in found if corner.kind == "spin"]
        found += [Corner(t.kind, t.axis, t.amount, then=s) for t in tilts for s in spins]
    return sorted(
        found,
        key=lambda c: (c.then is not None, c.kind, c.axis, c.amount, c.then and c.then.amount),
    )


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
        return float(execute_plan(env, displaced_plan(plan, tooltip, corner), seed)["performance"])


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
    """Markdown: per task and tool (rows), the seeds that succeeded at each corner (columns)."""
    lines = []
    for task in dict.fromkeys(result.task for result in results):
        mine = [result for result in results if result.task == task]
        labels = list(dict.fromkeys(result.corner.label for result in mine))
        lines += [
            f"| {task} | " + " | ".join(labels) + " |",
            "|---|" + "---:|" * len(labels),
        ]
        for tool in dict.fromkeys(result.tool for result in mine):
            by_label = {r.corner.label: r for r in mine if r.tool == tool}
            cells = [
                f"{by_label[label].successes}/{len(by_label[label].performances)}"
                for label in labels
            ]
            lines.append(f"| {tool} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines).rstrip()


def _numbers(text: str) -> list[float]:
    return [float(value) for value in text.split(",")]


def main(argv: list[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument(
        "--tasks",
        type=choice_list("task", tools.TASKS),
        default=tools.TASKS,
        help="comma-separated tasks (default: all)",
    )
    parser.add_argument(
        "--tools",
        type=choice_list("tool", tools.BUILTIN_TOOLS),
        default=tools.BUILTIN_TOOLS,
        help="comma-separated built-in tools (default: all)",
    )
    parser.add_argument("--seeds", default="0,1,2,3,4", help="comma-separated seeds")
    parser.add_argument("--scales", default="1", help="comma-separated multiples of each corner")
    parser.add_argument(
        "--combined", action="store_true", help="also every tilt together with every spin"
    )
    parser.add_argument("--workers", type=int, default=1, help="parallel processes (default 1)")
    args = parser.parse_args(argv)
    scales = _numbers(args.scales)
    if any(scale < 0 for scale in scales):
        parser.error(f"--scales must be >= 0; got {args.scales}")
    seeds = [int(seed) for seed in args.seeds.split(",")]
    results = check(args.tasks, seeds, scales, args.workers, args.tools, args.combined)
    print(
        f"Seeds on which each tool's own plan succeeds, displaced by each corner (seeds "
        f"{args.seeds}, scales {args.scales})\n"
    )
    print(table(results))


if __name__ == "__main__":
    main()
