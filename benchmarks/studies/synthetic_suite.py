"""Transfer by correction on the synthetic Fig. 3 suite, per tool, and the ray-axis table.

Run ``python -m tooltransfer_env.benchmarks.studies.synthetic_suite [--per-cell N] [--seed S]``.  It
prints two Markdown tables, both read from the tools at run time:

* the suite (:mod:`tooltransfer_env.corrections.synthetic`): per held tool, the linear model's
rotation
  and translation error on Fig. 3a matrices, the rotational model's centre error on Fig. 3b
  matrices, how often best-fit picks the generating model, and how many uncorrected rows
  entered a consensus set (the paper omits them, Sec. 4.1).  Beside each error, "known rows"
  is the same model fitted to exactly the matrix's consistent rows (corrected, not wrong
  grabs) without RANSAC: what the noise leaves when the inliers are known, so the gap to it
  is what RANSAC's choice of inliers costs.  For the centre, "bound" is the Cramér-Rao bound
  of those rows under the matrix's noise
  (:func:`tooltransfer_env.corrections.structure.fixed_point_centre_bound`): no unbiased
  estimate from them is closer on average;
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
from dataclasses import dataclass, replace

import numpy as np
from tqdm import tqdm

from tooltransfer_env import geometry as geo
from tooltransfer_env import tools
from tooltransfer_env.baselines.ransac import DegenerateSampleError
from tooltransfer_env.baselines.transfer_by_correction import (
    TransferByCorrection,
    TransferFit,
    linear_model,
    rotation_model,
)
from tooltransfer_env.corrections import synthetic
from tooltransfer_env.corrections.structure import fixed_point_centre_bound
from tooltransfer_env.tasks import TASKS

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
    known_rows: KnownRowsErrors
    """The same errors of the model fitted to exactly the consistent rows."""


@dataclass(frozen=True)
class KnownRowsErrors:
    """A model's errors when fitted to exactly the consistent rows (None: it cannot be)."""

    linear_rotation_error: float | None = None
    linear_translation_error: float | None = None
    centre_error: float | None = None
    centre_bound: float | None = None
    """The Cramér-Rao bound (RMS, mm) of the centre from the consistent rows (Fig. 3b)."""


def evaluate(matrix: synthetic.SyntheticMatrix, seed: int = 0) -> MatrixResult:
    """Fit best-fit to ``matrix`` and measure its models against the truth."""
    fit: TransferFit = TransferByCorrection("best-fit", seed=seed).fit_models(matrix.corrections)
    errors = KnownRowsErrors()
    linear, rotation = fit.linear, fit.rotation
    if matrix.structure == "orientation" and linear is not None and linear.fitted:
        errors = _linear_errors(matrix, linear.t_hat, linear.r_hat)
    if matrix.structure == "tooltip" and rotation is not None and rotation.fitted:
        errors = _centre_error(matrix, rotation.parameters.centre)
    inliers = [m.inliers for m in (linear, rotation) if m is not None and m.fitted]
    uncorrected = set(matrix.uncorrected.tolist())
    in_consensus = any(uncorrected & set(rows.tolist()) for rows in inliers)
    return MatrixResult(
        matrix.structure,
        matrix.tool,
        fit.chosen,
        errors.linear_rotation_error,
        errors.linear_translation_error,
        errors.centre_error,
        in_consensus,
        known_rows_errors(matrix),
    )


def known_rows_errors(matrix: synthetic.SyntheticMatrix) -> KnownRowsErrors:
    """The generating model fitted to exactly ``matrix``'s consistent rows, without RANSAC."""
    rows = matrix.consistent
    if matrix.structure == "orientation":
        if rows.size == 0:
            return KnownRowsErrors()
        model = linear_model(matrix.corrections, rows)
        everything = np.arange(rows.size)
        t_hat, r_hat = model.sample(model.fit(everything), everything)
        return _linear_errors(matrix, t_hat, r_hat)
    corrections, settings = matrix.corrections, matrix.settings
    model = rotation_model(corrections, rows)
    if rows.size < model.sample_size:
        return KnownRowsErrors()
    bound = fixed_point_centre_bound(
        corrections.original[rows],
        corrections.corrected[rows],
        settings.position_sigma,
        settings.rotation_sigma,
    )
    try:
        parameters = model.fit(np.arange(rows.size))
    except DegenerateSampleError:
        return KnownRowsErrors(centre_bound=bound)
    return replace(_centre_error(matrix, parameters.centre), centre_bound=bound)


def _linear_errors(matrix: synthetic.SyntheticMatrix, t_hat, r_hat) -> KnownRowsErrors:
    """Degrees and millimetres between a linear transform and the matrix's true one."""
    return KnownRowsErrors(
        linear_rotation_error=float(np.degrees(geo.quat_angle(r_hat, matrix.true_r_hat))),
        linear_translation_error=float(1e3 * np.linalg.norm(t_hat - matrix.true_t_hat)),
    )


def _centre_error(matrix: synthetic.SyntheticMatrix, centre) -> KnownRowsErrors:
    """Millimetres between a rotational centre and the matrix's true one."""
    return KnownRowsErrors(centre_error=float(1e3 * np.linalg.norm(centre - matrix.true_centre)))


GENERATING_MODEL = {"orientation": "linear", "tooltip": "rotation"}


def _stat(values: Sequence[float | None]) -> str:
    """``median / p90`` of the fitted values, and how many did not fit."""
    fitted = [value for value in values if value is not None]
    if not fitted:
        return "-"
    text = f"{np.median(fitted):.1f} / {np.percentile(fitted, 90):.1f}"
    return text + (f" ({len(values) - len(fitted)} unfit)" if len(fitted) < len(values) else "")


def suite_table(results: Sequence[MatrixResult]) -> str:
    """The per-tool Markdown table of the suite (errors as median / p90)."""
    lines = [
        "| tool | Fig. 3a n | linear rot. err ° | known rows | linear transl. err mm "
        "| known rows | best-fit = linear | Fig. 3b n | rotation centre err mm | known rows "
        "| bound | best-fit = rotation | uncorrected rows in a consensus set |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    tool_names = dict.fromkeys(result.tool for result in results)
    for tool in [*tool_names, "all"]:
        mine = [r for r in results if tool in ("all", r.tool)]
        a = [r for r in mine if r.structure == "orientation"]
        b = [r for r in mine if r.structure == "tooltip"]
        lines.append(
            f"| {tool} | {len(a)} | {_stat([r.linear_rotation_error for r in a])} "
            f"| {_stat([r.known_rows.linear_rotation_error for r in a])} "
            f"| {_stat([r.linear_translation_error for r in a])} "
            f"| {_stat([r.known_rows.linear_translation_error for r in a])} | {_share(a)} "
            f"| {len(b)} | {_stat([r.centre_error for r in b])} "
            f"| {_stat([r.known_rows.centre_error for r in b])} "
            f"| {_stat([r.known_rows.centre_bound for r in b])} | {_share(b)} "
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
        for task in TASKS:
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
    parser.add_argument(
        "--jitter",
        type=float,
        default=float(np.degrees(synthetic.JITTER)),
        help="per-axis std (deg) of the keyframes' orientations about the matrix's one "
        "orientation (default %(default)s; 0: Fig. 3a's positions lie exactly on a line)",
    )
    args = parser.parse_args(argv)
    if args.per_cell < 1 or args.seed < 0 or args.jitter < 0:
        parser.error(
            "--per-cell must be >= 1, --seed and --jitter >= 0; "
            f"got {args.per_cell}, {args.seed}, {args.jitter}"
        )
    total = 2 * len(tools.BUILTIN_TOOLS) * len(TASKS) * args.per_cell
    matrices = synthetic.suite(args.seed, args.per_cell, jitter=np.radians(args.jitter))
    results = [evaluate(m) for m in tqdm(matrices, total=total, desc="synthetic suite")]
    print(
        f"## Synthetic Fig. 3 suite (seed {args.seed}, {args.per_cell} per tool, task and "
        f"structure, keyframe jitter {args.jitter:g}°)\n"
    )
    print(suite_table(results))
    print("\n## Eq. 13's ray along the TCP approach axis +z (the paper's gripper x axis)\n")
    print(ray_table(ray_rows()))


if __name__ == "__main__":
    main()
