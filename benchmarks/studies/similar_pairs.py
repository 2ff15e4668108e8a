"""The tooltip-similar across-task pairs (paper Sec. 5.4.2, Fig. 10c), and how many could be.

Run ``python -m tooltransfer_env.benchmarks.studies.similar_pairs [--tolerance DEG]``.  For each
replacement tool it prints the angle between the source's and the replacement's tooltip
relation for every (source tool, correction task, demo task) - the 18 across-task
executions of the paper - and how many are similar (:func:`~tooltransfer_env.tools.
ground_truth.tooltip_similar`; the paper: 12 of 18 for the mug, 10 for the scrub-brush).

Then it asks whether other tooltip choices could reach the paper's counts: over every
assignment of the replacement tool's named tooltips to the three tasks (a surface may serve
several), each frame also spun by 0, 90, 180 or 270° about its normal (another choice of
its +x), the largest count, with the source tools as they are.  That bounds what any
redesign of the replacement tool's task tooltips could give among the surfaces it has.
``--search-sources spatula`` searches those source tools' task tooltips (among their named
tooltips) jointly with the replacement's.
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env import tools
from tooltransfer_env.benchmarks.grid.paper import SIMILAR_EXECUTIONS
from tooltransfer_env.tasks import TASKS
from tooltransfer_env.tools.ground_truth import DEFAULT_SIMILAR_TOLERANCE_DEG

SPINS_DEG = (0.0, 90.0, 180.0, 270.0)


@dataclass(frozen=True)
class SimilarPairs:
    """One replacement tool's similar executions, and the most any tooltip choice gives."""

    replacement: str
    angles: dict[tuple[str, str, str], float]
    """(source, correction task, demo task) → angle (°) between the two tools' relations."""
    count: int
    best_count: int
    best_choice: dict[str, str]
    """Task → ``"<tooltip>@<spin°>"`` of one choice that reaches ``best_count``."""
    best_sources: dict[str, dict[str, str]]
    """For each searched source tool, task → its tooltip in that choice."""


def _relations(orientations: np.ndarray) -> np.ndarray:
    """``(n, n, 4)``: the rotation of frame j in frame i, for frames ``(n, 4)``."""
    return geo.canonical(
        geo.multiply(geo.conjugate(orientations)[:, None, :], orientations[None, :, :])
    )


def _tooltip_orientations(tool: str, choice: dict[str, str] | None = None) -> np.ndarray:
    """``(3, 4)``: the tool's tooltip orientation per task (its own, or ``choice``'s)."""
    known = tools.get(tool)
    names = choice or {task: known.task_tooltips[task] for task in TASKS}
    return np.array([np.asarray(known.tooltips[names[task]])[3:] for task in TASKS])


def _angle_table(theirs: np.ndarray, ours: np.ndarray) -> np.ndarray:
    """Angles (°) between task relations ``(3, 3, 4)`` and frame relations ``(n, n, 4)``.

    The result ``(3, 3, n, n)`` holds, for tasks (a, b) and frames (i, j), the angle between
    the source's relation of b to a and the rotation of frame j in frame i.
    """
    return np.degrees(geo.quat_angle(ours[None, None], theirs[:, :, None, None]))


def similar_pairs(
    replacement: str,
    sources: Sequence[str] = tools.SOURCE_TOOLS,
    tolerance_deg: float = DEFAULT_SIMILAR_TOLERANCE_DEG,
    searched_sources: Sequence[str] = (),
) -> SimilarPairs:
    """The similar executions of ``replacement`` and the most its surfaces could give.

    ``searched_sources`` (some of ``sources``) have their task tooltips searched too, among
    their named tooltips, jointly with the replacement's.
    """
    unknown = sorted(set(searched_sources) - set(sources))
    if unknown:
        raise ValueError(f"searched sources must be among {', '.join(sources)}; got {unknown}")
    own = _relations(_tooltip_orientations(replacement))
    angles = {}
    for source in sources:
        theirs = _relations(_tooltip_orientations(source))
        for a, b in itertools.permutations(range(len(TASKS)), 2):
            key = (source, TASKS[a], TASKS[b])
            angles[key] = float(np.degrees(geo.quat_angle(theirs[a, b], own[a, b])))
    count = sum(angle <= tolerance_deg for angle in angles.values())
    tool = tools.get(replacement)
    names = [f"{name}@{spin:.0f}" for name in tool.tooltips for spin in SPINS_DEG]
    frames = np.array(
        [
            geo.multiply(
                np.asarray(pose)[3:], geo.quat_from_axis_angle([0.0, 0.0, 1.0], np.radians(spin))
            )
            for pose in tool.tooltips.values()
            for spin in SPINS_DEG
        ]
    )
    ours = _relations(frames)
    fixed = [source for source in sources if source not in searched_sources]
    fixed_matches = sum(
        (_angle_table(_relations(_tooltip_orientations(source)), ours) <= tolerance_deg)
        for source in fixed
    )
    options = {
        source: [
            dict(zip(TASKS, names_, strict=True))
            for names_ in itertools.product(tools.get(source).tooltips, repeat=len(TASKS))
        ]
        for source in searched_sources
    }
    best_count, best_choice, best_sources = -1, {}, {}
    for picked in itertools.product(*options.values()):
        matches = fixed_matches + sum(
            (_angle_table(_relations(_tooltip_orientations(source, choice)), ours) <= tolerance_deg)
            for source, choice in zip(options, picked, strict=True)
        )
        # total[i, j, k]: similar executions with frames i, j, k for hook, sweep, hammer.
        total = sum(
            np.expand_dims(matches[a, b] if a < b else matches[a, b].T, 3 - a - b)
            for a, b in itertools.permutations(range(3), 2)
        )
        index = np.unravel_index(int(np.argmax(total)), total.shape)
        if int(total[index]) > best_count:
            best_count = int(total[index])
            best_choice = {task: names[i] for task, i in zip(TASKS, index, strict=True)}
            best_sources = dict(zip(options, picked, strict=True))
    return SimilarPairs(replacement, angles, count, best_count, best_choice, best_sources)


def table(results: Sequence[SimilarPairs], tolerance_deg: float) -> str:
    """Markdown: the similar executions per replacement tool beside the paper's."""
    lines = [
        f"| replacement | similar of 18 (≤ {tolerance_deg:g}°) | paper | most any choice of its "
        "tooltips gives | that choice (hook, sweep, hammer) |",
        "|---|---|---|---|---|",
    ]
    for result in results:
        choice = ", ".join(result.best_choice[task] for task in TASKS)
        for source, picked in result.best_sources.items():
            choice += f"; {source}: " + ", ".join(picked[task] for task in TASKS)
        lines.append(
            f"| {result.replacement} | {result.count} | "
            f"{SIMILAR_EXECUTIONS.get(result.replacement, '-')} | {result.best_count} | {choice} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Print each replacement tool's relation angles and the counts table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--tolerance",
        type=float,
        default=DEFAULT_SIMILAR_TOLERANCE_DEG,
        help="angle (deg) within which two relations count as the same (default %(default)s)",
    )
    parser.add_argument(
        "--search-sources",
        default="",
        help="comma-separated source tools whose task tooltips are searched too (e.g. spatula)",
    )
    args = parser.parse_args(argv)
    if not 0.0 <= args.tolerance <= 180.0:
        parser.error(f"--tolerance must be in [0, 180]; got {args.tolerance}")
    searched = [name for name in args.search_sources.split(",") if name]
    try:
        results = [
            similar_pairs(name, tolerance_deg=args.tolerance, searched_sources=searched)
            for name in tools.REPLACEMENT_TOOLS
        ]
    except ValueError as error:
        parser.error(str(error))
    for result in results:
        print(f"## {result.replacement}: relation angle (°) per source, correction → demo task\n")
        for (source, first, second), angle in result.angles.items():
            mark = " similar" if angle <= args.tolerance else ""
            print(f"- {source}, {first} → {second}: {angle:.0f}{mark}")
        print()
    print(table(results, args.tolerance))


if __name__ == "__main__":
    main()
