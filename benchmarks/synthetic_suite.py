"""Transfer by correction on the synthetic Fig. 3 suite, per tool, and the ray-axis table.

Run ``python -m tooltransfer_env.benchmarks.synthetic_suite [--per-cell N] [--seed S]``.  It
prints two Markdown tables, both read from the tools at run time:

* the suite (:mod:`tooltransfer_env.synthetic`): per held tool, the linear model's rotation
  and translation error on Fig. 3a matrices, the rotational model's centre error on Fig. 3b
  matrices, how often best-fit picks the generating model, and how many uncorrected rows
  entered a consensus set (the paper omits them, Sec. 4.1);
* the rays of Eq. 13: the paper's robot cast them along its gripper's x axis, the direction
  in which its tools stuck out of the fingers; ours is the TCP's approach axis +z (the
  ``gripper_base`` body of ``models/jaco2/jaco2.xml``: +z = approach, fingers close along y).
  Per tool and task: the angle between that axis and the task tooltip, how far the ray
  passes from the tooltip, and whether a perfect correction passes Eq. 18 (``(D/d)² < 0.25``,
  i.e. the tooltip within 26.6° of the ray) - if not, the paper's rotational model cannot see
  that tooltip as it is held.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from tqdm import tqdm

from tooltransfer_env import geometry as geo
from tooltransfer_env import synthetic, tools
from tooltransfer_env.baselines.transfer_by_correction import TransferByCorrection, TransferFit

RAY_AXIS = np.array([0.0, 0.0, 1.0])
"""Our gripper's counterpart of the paper's x axis: the TCP approach axis."""
PAPER_EQ18_THRESHOLD = 0.25
"""Sec. 4.3.1's ε on Eq. 18's (D / d)²."""


@dataclass(frozen=True)
class MatrixResult:
    """What best-fit found on one synthetic matrix, against the answers it was built from."""

    structure: str
    tool: str
    chosen: str | None
    linear_rotation_error: float | None
    """Degrees between the linear model's r̂ and the true rotation (Fig. 3a only)."""
    linear_translation_error: float | None
    """Millimetres between the linear model's t̂ and the true t̂ (Fig. 3a only)."""
    centre_error: float | None
    """Millimetres between the rotational centre and the true one (Fig. 3b only)."""
    uncorrected_in_consensus: bool
    """Whether any uncorrected row is an inlier of either model."""


def evaluate(matrix: synthetic.SyntheticMatrix, seed: int = 0) -> MatrixResult:
    """Fit best-fit to ``matrix`` and measure its models against the truth."""
    fit: TransferFit = TransferByCorrection("best-fit", seed=seed).fit_models(matrix.corrections)
    rotation_error = translation_error = centre_error = None
    linear, rotation = fit.linear, fit.rotation
    if matrix.structure == "orientation" and linear is not None and linear.fitted:
        rotation_error = float(np.degrees(geo.quat_angle(linear.r_hat, matrix.true_r_hat)))
        translation_error = float(1e3 * np.linalg.norm(linear.t_hat - matrix.true_t_hat))
    if matrix.structure == "tooltip" and rotation is not None and rotation.fitted:
        offset = rotation.parameters.centre - matrix.true_centre
        centre_error = float(1e3 * np.linalg.norm(offset))
    inliers = [m.inliers for m in (linear, rotation) if m is not None and m.fitted]
    uncorrected = set(matrix.uncorrected.tolist())
    in_consensus = any(uncorrected & set(rows.tolist()) for rows in inliers)
    return MatrixResult(
        matrix.structure,
        matrix.tool,
        fit.chosen,
        rotation_error,
        translation_error,
        centre_error,
        in_consensus,
    )


GENERATING_MODEL = {"orientation": "linear", "tooltip": "rotation"}


def _stat(values: Sequence[float | None]) -> str:
    """``median / p90`` of the fitted values, and how many did not fit."""
    fitted = [value for value in values if value is not None]
    if not fitted:
        return "-"
    text = f"{np.median(fitted):.1f} / {np.percentile(fitted, 90):.1f}"
    return text + (f" ({len(values) - len(fitted)} unfit)" if len(fitted) < len(values) else "")


def suite_table(results: Sequence[MatrixResult]) -> str:
    """The per-tool Markdown table of the suite."""
    lines = [
        "| tool | Fig. 3a n | linear rot. err ° (median / p90) | linear transl. err mm "
        "| best-fit = linear | Fig. 3b n | rotation centre err mm | best-fit = rotation "
        "| uncorrected rows in a consensus set |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    tool_names = dict.fromkeys(result.tool for result in results)
    for tool in [*tool_names, "all"]:
        mine = [r for r in results if tool in ("all", r.tool)]
        a = [r for r in mine if r.structure == "orientation"]
        b = [r for r in mine if r.structure == "tooltip"]
        lines.append(
            f"| {tool} | {len(a)} | {_stat([r.linear_rotation_error for r in a])} "
            f"| {_stat([r.linear_translation_error for r in a])} | {_share(a)} "
            f"| {len(b)} | {_stat([r.centre_error for r in b])} | {_share(b)} "
            f"| {sum(r.uncorrected_in_consensus for r in mine)} of {len(mine)} |"
        )
    return "\n".join(lines)


def _share(results: Sequence[MatrixResult]) -> str:
    if not results:
        return "-"
    right = sum(r.chosen == GENERATING_MODEL[r.structure] for r in results)
    return f"{100 * right / len(results):.1f} %"


@dataclass(frozen=True)
class RayRow:
    """How the ray of Eq. 13, cast along :data:`RAY_AXIS`, passes a tool's task tooltip."""

    tool: str
    task: str
    tooltip_mm: tuple[float, float, float]
    angle_deg: float
    """Angle between the ray axis and the direction from the TCP to the tooltip."""
    miss_mm: float
    """Eq. 15's D: the tooltip's distance from the ray (from its origin if behind it)."""
    eq18: float
    """Eq. 18's (D / d)² of a perfect correction at the true centre (inf if behind)."""

    @property
    def visible(self) -> bool:
        """Whether the paper's Eq. 18 accepts a perfect correction about this tooltip."""
        return self.eq18 < PAPER_EQ18_THRESHOLD


def ray_rows(tool_names: Sequence[str] | None = None) -> list[RayRow]:
    """One :class:`RayRow` per built-in tool and task, from the tools' current designs."""
    rows = []
    for name in tools.BUILTIN_TOOLS if tool_names is None else tool_names:
        for task in synthetic.TASKS:
            tooltip = tools.get(name).tooltip_in_tcp(task)[:3]
            along = float(tooltip @ RAY_AXIS)
            across = float(np.linalg.norm(tooltip - along * RAY_AXIS))
            angle = float(np.degrees(np.arctan2(across, along)))
            miss = across if along > 0 else float(np.linalg.norm(tooltip))
            eq18 = (miss / along) ** 2 if along > 0 else float("inf")
            millimetres = tuple(float(v) for v in np.round(1e3 * tooltip, 1))
            rows.append(RayRow(name, task, millimetres, angle, miss * 1e3, eq18))
    return rows


def ray_table(rows: Sequence[RayRow]) -> str:
    """The Markdown ray-axis table."""
    lines = [
        "| tool | task | tooltip in TCP frame (mm) | angle off +z (°) | ray misses tooltip by (mm) "
        "| Eq. 18 (D/d)² | paper's rotational model sees it (< 0.25) |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        x, y, z = row.tooltip_mm
        lines.append(
            f"| {row.tool} | {row.task} | ({x:.0f}, {y:.0f}, {z:.0f}) | {row.angle_deg:.0f} "
            f"| {row.miss_mm:.0f} | {row.eq18:.2f} | {'yes' if row.visible else 'no'} |"
        )
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Print the suite table and the ray table."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument(
        "--per-cell", type=int, default=20, help="matrices per (tool, task, structure)"
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the suite's generator")
    args = parser.parse_args(argv)
    if args.per_cell < 1 or args.seed < 0:
        parser.error(f"--per-cell must be >= 1 and --seed >= 0; got {args.per_cell}, {args.seed}")
    total = 2 * len(tools.BUILTIN_TOOLS) * len(synthetic.TASKS) * args.per_cell
    matrices = synthetic.suite(args.seed, args.per_cell)
    results = [evaluate(m) for m in tqdm(matrices, total=total, desc="synthetic suite")]
    print(
        f"## Synthetic Fig. 3 suite (seed {args.seed}, {args.per_cell} per tool, task and "
        "structure)\n"
    )
    print(suite_table(results))
    print("\n## Eq. 13's ray along the TCP approach axis +z (the paper's gripper x axis)\n")
    print(ray_table(ray_rows()))


if __name__ == "__main__":
    main()
