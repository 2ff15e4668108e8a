"""The paper's pipeline (Sec. 5) for one unit of the grid, run inside a worker.

For a unit (correction task, source tool, replacement tool, seed):

1. demonstrate the correction task with the source tool and plan it with its DMP;
2. execute that plan with the replacement tool under the correction oracle → one correction
   matrix (saved; a rerun loads it, so every learner and every rerun sees the same matrix);
3. fit every learner on that matrix;
4. for each demo task of the protocol: demonstrate it with the source tool, plan it, apply
   each learner's transform to the plan, execute it with the replacement tool, and score it
   from the simulated world.

Each (demo task, learner) gives one record, yielded as soon as it is made.  A learner that
raises in ``fit`` or ``apply``, whose ``fit`` returns something that is not a transform (e.g.
``None``), or whose ``apply`` returns poses of the wrong shape or with NaN, gives a failed
record saying so; the unit goes on.  Only the learner named ``ground-truth`` is the upper
bound: it is not fitted on the corrections but uses the demo task's true transform.
Learner code runs between :class:`Guard` events, so the process running the unit can be
killed when it hangs and the cells it was working for marked failed.
"""

from __future__ import annotations

import importlib
import json
import time
import traceback
from collections.abc import Iterable, Iterator, Sequence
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
from tooltransfer_env.tools.families import register_named
from tooltransfer_env.tools.ground_truth import tooltip_similar, true_transform

GROUND_TRUTH = "ground-truth"
"""The one learner name that gets the demo task's true transform (the upper bound)."""
_MIN_QUAT_NORM = 1e-6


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


def failed_records(job: UnitJob, keys: Iterable[str], reason: str) -> list[dict[str, Any]]:
    """Failed records of the unit's cells named by ``keys`` (made where a worker was lost)."""
    cells = {cell.key: cell for cell in job.unit.cells()}
    return [_record(cells[key], status="failed", error=reason) for key in keys]


@dataclass(frozen=True)
class Guard:
    """A unit's event: a learner's code runs now on behalf of ``keys`` (empty: it returned).

    If that code hangs past the grid's timeout or kills its process, exactly these cells
    fail; the supervisor (:mod:`~tooltransfer_env.benchmarks.backends`) reruns the rest.
    """

    keys: tuple[str, ...] = ()
    what: str = ""


RETURNED = Guard()
"""The guarded learner code returned."""

Event = Guard | dict[str, Any]
"""What a unit yields: guards around learner code, and one record per finished cell."""


@dataclass(frozen=True)
class _Fit:
    transform: Any
    seconds: float
    error: str | None


def _transform_problem(transform: Any, learner: str) -> str | None:
    """Why what ``fit`` returned is not a transform (``None``: a forgotten ``return``)."""
    if transform is None:
        return (
            f"fit() of learner {learner!r} returned None instead of a transform (an object "
            "with apply(poses)); did fit() forget to return it?"
        )
    if not callable(getattr(transform, "apply", None)):
        return (
            f"fit() of learner {learner!r} returned a {type(transform).__name__}, which has no "
            "apply(poses) method, so it is not a transform"
        )
    return None


def _poses_problem(applied: Any, poses: np.ndarray, learner: str) -> str | None:
    """Why what ``apply`` returned is not usable poses (wrong shape, NaN, zero quaternions)."""
    try:
        result = np.asarray(applied, dtype=np.float64)
    except (TypeError, ValueError) as error:
        return (
            f"apply() of learner {learner!r} returned {type(applied).__name__}, not poses: {error}"
        )
    if result.shape != poses.shape:
        return (
            f"apply() of learner {learner!r} returned shape {result.shape}; "
            f"expected {poses.shape}, the shape of the poses it was given"
        )
    bad = np.flatnonzero(~np.isfinite(result).all(axis=1))
    if bad.size:
        more = " ..." if bad.size > 5 else ""
        return (
            f"apply() of learner {learner!r} returned NaN or inf in {bad.size} of "
            f"{len(result)} poses (rows {bad[:5].tolist()}{more})"
        )
    flat = np.flatnonzero(np.linalg.norm(result[:, 3:], axis=1) < _MIN_QUAT_NORM)
    if flat.size:
        return (
            f"apply() of learner {learner!r} returned zero quaternions in rows {flat[:5].tolist()}"
        )
    return None


def _fit(name: str, matrix: CorrectionMatrix) -> _Fit:
    start = time.perf_counter()
    try:
        transform = load_learner(name).fit(matrix)
    except Exception:  # a user's learner may raise anything; the grid goes on
        return _Fit(None, time.perf_counter() - start, traceback.format_exc(limit=3))
    return _Fit(transform, time.perf_counter() - start, _transform_problem(transform, name))


def _apply(transform: Any, poses: np.ndarray, learner: str) -> tuple[np.ndarray | None, str | None]:
    """The poses a transform gives for ``poses``, or why there are none."""
    try:
        applied = transform.apply(poses)
    except Exception:
        return None, traceback.format_exc(limit=3)
    problem = _poses_problem(applied, poses, learner)
    return (None, problem) if problem else (np.asarray(applied, dtype=np.float64), None)


def run_unit(job: UnitJob) -> Iterator[Event]:
    """Run one unit: yield its events, one record per cell not in ``job.skip``.

    BLAS runs on one thread here: the grid is parallel across units, and a fixed thread
    count keeps floating-point sums in the same order on every backend and machine size.
    """
    import_modules(job.imports)
    register_named((job.unit.source_tool, job.unit.replacement_tool))  # generated tools
    with threadpool_limits(limits=1):
        yield from _run_unit(job)


def _run_unit(job: UnitJob) -> Iterator[Event]:
    unit = job.unit
    cells = [c for c in unit.cells() if c.key not in job.skip]
    if not cells:
        return
    matrix, corrections_s = collect_corrections(job)
    structure = structure_columns(matrix)
    fits: dict[str, _Fit] = {}
    for name in dict.fromkeys(c.learner for c in cells):
        if name != GROUND_TRUTH:
            keys = tuple(c.key for c in cells if c.learner == name)
            yield Guard(keys, f"fit() of learner {name!r}")
            fits[name] = _fit(name, matrix)
            yield RETURNED
    for demo_task in dict.fromkeys(c.demo_task for c in cells):
        plan = _plan(demo_task, unit.source_tool, unit.seed, job.randomize)
        env = _env(demo_task, unit.replacement_tool, job.randomize)
        true_offset = true_transform(demo_task, unit.source_tool, unit.replacement_tool)
        similar = tooltip_similar(
            unit.source_tool, unit.replacement_tool, unit.correction_task, demo_task
        )
        for cell in (c for c in cells if c.demo_task == demo_task):
            if cell.learner == GROUND_TRUTH:  # the upper bound: the demo task's true offset
                fit = _Fit(GroundTruthTransform(true_offset, "demo task").fit(matrix), 0.0, None)
            else:
                fit = fits[cell.learner]
            common = {
                "teacher": job.teacher,
                "tooltip_similar": similar,
                "fit_s": fit.seconds,
                "corrections_s": corrections_s,
                **structure,
            }
            if fit.error is not None:
                yield _record(cell, status="failed", error=fit.error, **common)
                continue
            start = time.perf_counter()
            yield Guard((cell.key,), f"apply() of learner {cell.learner!r}")
            applied, error = _apply(fit.transform, plan.poses, cell.learner)
            yield RETURNED
            if applied is None:
                yield _record(cell, status="failed", error=error, **common)
                continue
            result = execute_plan(
                env,
                Plan(plan.times, applied, plan.keyframe_times, plan.constraints),
                seed=unit.seed,
            )
            mm, deg = transform_error(applied, plan, true_offset)
            yield _record(
                cell,
                status="ok",
                score=result["score"],
                performance=result["performance"],
                success=result["success"],
                diagnostics=_diagnostics(fit.transform),
                transform_error_mm=mm,
                transform_error_deg=deg,
                execute_s=time.perf_counter() - start,
                **common,
            )
        env.close()
