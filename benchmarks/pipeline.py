"""The paper's pipeline for one unit of the grid (DESIGN.md §1), run inside a worker.

For a unit (correction task, source tool, replacement tool, seed):

1. demonstrate the correction task with the source tool and plan it with its DMP;
2. execute that plan with the replacement tool under the correction oracle → one correction
   matrix (saved; a rerun loads it, so every learner and every rerun sees the same matrix);
3. fit every learner on that matrix;
4. for each demo task of the protocol: demonstrate it with the source tool, plan it, apply
   each learner's transform to the plan, execute it with the replacement tool, and score it
   from the simulated world.

Each (demo task, learner) gives one record.  A learner that raises in ``fit`` or ``apply``
gives a failed record with its error; the unit goes on.  The ground-truth upper bound is
not fitted on the corrections: it uses the demo task's true transform.
"""

from __future__ import annotations

import importlib
import json
import time
import traceback
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from tooltransfer_env import geometry as geo
from tooltransfer_env.baselines import GroundTruthTransform, load_learner
from tooltransfer_env.benchmarks.cells import Cell, Unit
from tooltransfer_env.correction_structure import structure_columns
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.demos import demonstrate, execute_plan, task_model
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
from tooltransfer_env.learners import to_jsonable
from tooltransfer_env.oracle import CorrectionOracle
from tooltransfer_env.plan import Plan
from tooltransfer_env.tools.ground_truth import tooltip_similar, true_transform


@dataclass(frozen=True)
class UnitJob:
    """Everything a worker needs to run a unit (picklable)."""

    unit: Unit
    teacher: str
    randomize: bool
    corrections_path: Path
    skip: frozenset[str] = frozenset()
    """Keys of cells already finished (not executed again)."""
    imports: tuple[str, ...] = ()
    """Modules imported before the unit runs (e.g. ones that register user tools)."""


def import_modules(names: Sequence[str]) -> None:
    """Import each named module (registering its tools, learners, ...); clear errors."""
    for name in names:
        try:
            importlib.import_module(name)
        except ImportError as error:
            raise ValueError(f"cannot import module {name!r} given by --import: {error}") from error


def _env(task: str, tool: str, randomize: bool) -> ToolTransferEnv:
    return ToolTransferEnv(task=task, tool=tool, control_mode="ee_pose", randomize=randomize)


def _plan(task: str, tool: str, seed: int, randomize: bool) -> Plan:
    return task_model(demonstrate(task, tool, seed, randomize=randomize)).plan()


def collect_corrections(job: UnitJob) -> tuple[CorrectionMatrix, float]:
    """The unit's correction matrix (loaded if saved) and the seconds spent collecting it."""
    if job.corrections_path.exists():
        return CorrectionMatrix.load(job.corrections_path), 0.0
    unit = job.unit
    start = time.perf_counter()
    plan = _plan(unit.correction_task, unit.source_tool, unit.seed, job.randomize)
    env = _env(unit.correction_task, unit.replacement_tool, job.randomize)
    oracle = CorrectionOracle(env, unit.source_tool, job.teacher)
    matrix = oracle.collect(plan, seed=unit.seed)
    oracle.close()
    matrix.save(job.corrections_path)
    return matrix, time.perf_counter() - start


def transform_error(
    applied: np.ndarray, plan: Plan, true_offset: np.ndarray
) -> tuple[float, float]:
    """Mean translation (mm) and rotation (°) error of transformed poses against the truth."""
    ideal = geo.compose(plan.poses, true_offset)
    position, angle = geo.pose_distance(applied, ideal)
    return float(position.mean() * 1e3), float(np.degrees(angle).mean())


def _diagnostics(transform: Any) -> Any:
    """A transform's diagnostics as JSON-ready data (a user's transform may have none)."""
    diagnostics = to_jsonable(getattr(transform, "diagnostics", {}))
    try:
        json.dumps(diagnostics, allow_nan=False)
    except (TypeError, ValueError):
        return {"unserializable": repr(diagnostics)[:500]}
    return diagnostics


def _record(cell: Cell, **fields: Any) -> dict[str, Any]:
    base = {"key": cell.key, **vars(cell), "within": cell.within}
    return to_jsonable({**base, **fields})


def run_unit(job: UnitJob) -> list[dict[str, Any]]:
    """Run one unit; return one record per cell not in ``job.skip``.

    BLAS runs on one thread here: the grid is parallel across units, and a fixed thread
    count keeps floating-point sums in the same order on every backend and machine size.
    """
    import_modules(job.imports)
    with threadpool_limits(limits=1):
        return _run_unit(job)


def _run_unit(job: UnitJob) -> list[dict[str, Any]]:
    unit = job.unit
    cells = [c for c in unit.cells() if c.key not in job.skip]
    if not cells:
        return []
    matrix, corrections_s = collect_corrections(job)
    structure = structure_columns(matrix)
    transforms: dict[str, tuple[Any, float, str | None]] = {}
    for name in unit.learners:
        start = time.perf_counter()
        try:
            learner = load_learner(name)
            transform = None if isinstance(learner, GroundTruthTransform) else learner.fit(matrix)
            transforms[name] = (transform, time.perf_counter() - start, None)
        except Exception:  # a user's learner may raise anything; the grid goes on
            transforms[name] = (None, time.perf_counter() - start, traceback.format_exc(limit=3))
    records = []
    for demo_task in dict.fromkeys(c.demo_task for c in cells):
        plan = _plan(demo_task, unit.source_tool, unit.seed, job.randomize)
        env = _env(demo_task, unit.replacement_tool, job.randomize)
        true_offset = true_transform(demo_task, unit.source_tool, unit.replacement_tool)
        similar = tooltip_similar(
            unit.source_tool, unit.replacement_tool, unit.correction_task, demo_task
        )
        for cell in (c for c in cells if c.demo_task == demo_task):
            transform, fit_s, error = transforms[cell.learner]
            if transform is None and error is None:  # the ground-truth upper bound
                transform = GroundTruthTransform(true_offset, "demo task").fit(matrix)
            common = {
                "tooltip_similar": similar,
                "fit_s": fit_s,
                "corrections_s": corrections_s,
                **structure,
            }
            if error is not None:
                records.append(_record(cell, status="failed", error=error, **common))
                continue
            start = time.perf_counter()
            try:
                applied = transform.apply(plan.poses)
                result = execute_plan(
                    env,
                    Plan(plan.times, applied, plan.keyframe_times, plan.constraints),
                    seed=unit.seed,
                )
            except Exception:
                records.append(
                    _record(cell, status="failed", error=traceback.format_exc(limit=3), **common)
                )
                continue
            mm, deg = transform_error(applied, plan, true_offset)
            records.append(
                _record(
                    cell,
                    status="ok",
                    score=result["score"],
                    performance=result["performance"],
                    success=result["success"],
                    diagnostics=_diagnostics(transform),
                    transform_error_mm=mm,
                    transform_error_deg=deg,
                    execute_s=time.perf_counter() - start,
                    **common,
                )
            )
        env.close()
    return records
