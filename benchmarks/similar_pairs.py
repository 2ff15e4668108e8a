"""The tooltip-similar across-task pairs (paper Sec. 5.4.2, Fig. 10c), and how many could be.

Run ``python -m tooltransfer_env.benchmarks.similar_pairs [--tolerance DEG]``.  For each
replacement tool it prints the angle between the source's and the replacement's tooltip
relation for every (source tool, correction task, demo task) - the 18 across-task
executions of the paper - and how many are similar (:func:`~tooltransfer_env.tools.
ground_truth.tooltip_similar`; the paper: 12 of 18 for the mug, 10 for the scrub-brush).

Then it asks whether other tooltip choices could reach the paper's counts: over every
assignment of the replacement tool's named tooltips to the three tasks (a surface may serve
several), each frame also spun by 0, 90, 180 or 270° about its normal (another choice of
its +x), the largest count, with the source tools as they are.  That bounds what any
redesign of the replacement tool's task tooltips could give among the surfaces it has.
"""

from __future__ import annotations

import argparse
import itertools
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env import tools
from tooltransfer_env.tools.ground_truth import DEFAULT_SIMILAR_TOLERANCE_DEG

PAPER_SIMILAR = {"mug": 12, "scrub-brush": 10}
"""Tooltip-similar executions of 18 in the paper (Fig. 10c)."""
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


def _relation(first: np.ndarray, second: np.ndarray) -> np.ndarray:
    """Rotation of the second tooltip frame (quaternion) in the first's."""
    return geo.canonical(geo.multiply(geo.conjugate(first), second))


def _pair_angles(
    sources: Sequence[str], first: str, second: str, ours_first: np.ndarray, ours_second: np.ndarray
) -> list[float]:
    """Per source, the angle (°) between its (first, second) relation and ours."""
    ours = _relation(ours_first, ours_second)
    angles = []
    for source in sources:
        tool = tools.get(source)
        theirs = _relation(tool.tooltip(first)[3:], tool.tooltip(second)[3:])
        angles.append(float(np.degrees(geo.quat_angle(theirs, ours))))
    return angles


def _angles(
    sources: Sequence[str], orientations: dict[str, np.ndarray]
) -> dict[tuple[str, str, str], float]:
    """Relation angles against each source for the replacement ``orientations`` per task."""
    angles = {}
    for first, second in itertools.permutations(tools.TASKS, 2):
        pair = _pair_angles(sources, first, second, orientations[first], orientations[second])
        for source, angle in zip(sources, pair, strict=True):
            angles[(source, first, second)] = angle
    return angles


def similar_pairs(
    replacement: str,
    sources: Sequence[str] = tools.SOURCE_TOOLS,
    tolerance_deg: float = DEFAULT_SIMILAR_TOLERANCE_DEG,
) -> SimilarPairs:
    """The similar executions of ``replacement`` and the most its surfaces could give."""
    tool = tools.get(replacement)
    angles = _angles(sources, {task: tool.tooltip(task)[3:] for task in tools.TASKS})
    count = sum(angle <= tolerance_deg for angle in angles.values())
    frames = {
        f"{name}@{spin:.0f}": geo.multiply(
            np.asarray(pose)[3:], geo.quat_from_axis_angle([0.0, 0.0, 1.0], np.radians(spin))
        )
        for name, pose in tool.tooltips.items()
        for spin in SPINS_DEG
    }
    # How many sources each (task pair, frame pair) matches; a choice's count sums them.
    names = list(frames)
    matches = {
        (first, second): np.array(
            [
                [
                    sum(
                        angle <= tolerance_deg
                        for angle in _pair_angles(sources, first, second, frames[a], frames[b])
                    )
                    for b in names
                ]
                for a in names
            ]
        )
        for first, second in itertools.permutations(tools.TASKS, 2)
    }
    best_count, best_choice = -1, {}
    for choice in itertools.product(range(len(names)), repeat=len(tools.TASKS)):
        chosen = dict(zip(tools.TASKS, choice, strict=True))
        reached = sum(int(counts[chosen[a], chosen[b]]) for (a, b), counts in matches.items())
        if reached > best_count:
            best_count = reached
            best_choice = {task: names[index] for task, index in chosen.items()}
    return SimilarPairs(replacement, angles, count, best_count, best_choice)


def table(results: Sequence[SimilarPairs], tolerance_deg: float) -> str:
    """Markdown: the similar executions per replacement tool beside the paper's."""
    lines = [
        f"| replacement | similar of 18 (≤ {tolerance_deg:g}°) | paper | most any choice of its "
        "tooltips gives | that choice (hook, sweep, hammer) |",
        "|---|---|---|---|---|",
    ]
    for result in results:
        choice = ", ".join(result.best_choice[task] for task in tools.TASKS)
        lines.append(
            f"| {result.replacement} | {result.count} | "
            f"{PAPER_SIMILAR.get(result.replacement, '-')} | {result.best_count} | {choice} |"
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
    args = parser.parse_args(argv)
    if not 0.0 <= args.tolerance <= 180.0:
        parser.error(f"--tolerance must be in [0, 180]; got {args.tolerance}")
    results = [
        similar_pairs(name, tolerance_deg=args.tolerance) for name in tools.REPLACEMENT_TOOLS
    ]
    for result in results:
        print(f"## {result.replacement}: relation angle (°) per source, correction → demo task\n")
        for (source, first, second), angle in result.angles.items():
            mark = " similar" if angle <= args.tolerance else ""
            print(f"- {source}, {first} → {second}: {angle:.0f}{mark}")
        print()
    print(table(results, args.tolerance))


if __name__ == "__main__":
    main()
