"""The paper's pipeline (Sec. 5) for one unit of the grid, run inside a worker.

For a unit (correction task, source tool, replacement tool, seed):

1. demonstrate the correction task with the source tool and plan it with its DMP;
2. execute that plan with the replacement tool under the correction oracle → one correction
   matrix (sent to the driver, which saves it; a rerun hands the saved one back, so every
   learner and every rerun sees the same matrix);
3. fit every learner on that matrix;
4. for each demo task of the protocol: demonstrate it with the source tool, plan it, fit the
   learners that take a :class:`~tooltransfer_env.learners.TransferContext` (it names the demo
   task, so they are fitted once per demo task; :mod:`.context` fills it), apply each
   learner's transform to the plan, execute it with the replacement tool, and score it from
   the simulated world.

Each (demo task, learner) gives one record, yielded as soon as it is made; the executions of
the cells in ``UnitJob.videos`` are also recorded as mp4.  A learner that
raises in ``fit`` or ``apply``, whose ``fit`` returns something that is not a transform (e.g.
``None``), or whose ``apply`` returns poses of the wrong shape or with NaN, gives a failed
record saying so; the unit goes on.  Only the learner named ``ground-truth`` is the upper
bound: it is not fitted on the corrections but uses the demo task's true transform.
Learner code and each call of the teacher run between :class:`Guard` events, so the process
running the unit can be killed when it hangs and the cells it was working for marked failed
(for a teacher: every cell of its unit).  Plans, environments
and executions repeated across units come from the worker's caches
(:mod:`~tooltransfer_env.benchmarks.grid.worker_cache`).
"""

from __future__ import annotations

import importlib
import json
import time
import traceback
from collections.abc import Generator, Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from threadpoolctl import threadpool_limits

from tooltransfer_env import geometry as geo
from tooltransfer_env import tools
from tooltransfer_env.baselines import GroundTruthTransform, load_learner
from tooltransfer_env.benchmarks.grid import worker_cache
from tooltransfer_env.benchmarks.grid.cells import GROUND_TRUTH, Cell, Unit, trial_learner
from tooltransfer_env.benchmarks.grid.records import CellRecord, CellSetup, Diagnostics, Outcome
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.corrections.structure import correction_structure
from tooltransfer_env.envs.video import FrameRecorder
from tooltransfer_env.learners import TransferContext, takes_context, to_jsonable
from tooltransfer_env.learners.observe import transfer_context
from tooltransfer_env.learners.sandbox import Sandbox, Trial, practice_seeds
from tooltransfer_env.learners.view import DEFAULT_LEARNER_INPUTS, learner_view
from tooltransfer_env.skills.demos import Execution, execute_plan
from tooltransfer_env.skills.plan import Plan
from tooltransfer_env.tools.ground_truth import tooltip_similar, true_transform

_MIN_QUAT_NORM = 1e-6
VIDEO_SIZE = (240, 320)
"""Height and width (pixels) of the grid's execution videos."""


@dataclass(frozen=True)
class UnitJob:
    """Everything a worker needs to run a unit (picklable)."""

    unit: Unit
    teacher: str
    randomize: bool
    corrections_paths: tuple[Path, ...]
    """Where the driver saves the unit's correction matrices, one per correction task
    (workers never write files)."""
    skip: frozenset[str] = frozenset()
    """Keys of cells already finished (not executed again)."""
    imports: tuple[str, ...] = ()
    """Modules imported before the unit runs (e.g. ones that register user tools)."""
    corrections: tuple[CorrectionMatrix | None, ...] = ()
    """Per correction task, the matrix saved by an earlier run (loaded by the driver), so a
    worker on any node fits the same matrix; ``None`` or missing: the worker collects it and
    sends it back."""
    videos: Mapping[str, Path] = field(default_factory=dict)
    """Cell key → mp4 path, for the cells whose execution is recorded (``--videos``)."""
    learner_inputs: str = DEFAULT_LEARNER_INPUTS
    """What learners are shown of the matrix (a level of
    :data:`~tooltransfer_env.learners.view.LEARNER_INPUTS`)."""


def import_modules(names: Sequence[str]) -> None:
    """Import each named module (registering its tools, learners, ...); clear errors."""
    for name in names:
        try:
            importlib.import_module(name)
        except ImportError as error:
            raise ValueError(f"cannot import module {name!r} given by --import: {error}") from error


def saved_matrix(job: UnitJob, index: int) -> CorrectionMatrix | None:
    """The saved matrix of the unit's ``index``-th correction task, if the driver gave one."""
    return job.corrections[index] if index < len(job.corrections) else None


def collect_corrections(
    job: UnitJob, index: int, keys: tuple[str, ...]
) -> Generator[Guard, None, tuple[CorrectionMatrix, float]]:
    """The unit's ``index``-th correction matrix (the saved one if given) and its seconds.

    Each call of the teacher runs between :class:`Guard` events on behalf of ``keys`` (the
    unit's cells to run), so a teacher that hangs or kills its process fails those cells.
    """
    saved = saved_matrix(job, index)
    if saved is not None:
        return saved, 0.0
    unit = job.unit
    task = unit.correction_tasks[index]
    start = time.perf_counter()
    plan = worker_cache.plan(task, unit.source_tool, unit.seed, job.randomize)
    env = worker_cache.env(task, unit.replacement_tool, job.randomize)
    calls = CorrectionOracle(env, unit.source_tool, job.teacher).collecting(plan, seed=unit.seed)
    while True:
        try:
            call = next(calls)
        except StopIteration as done:
            return done.value, time.perf_counter() - start
        yield RETURNED if call is None else Guard(keys, f"{call} of teacher {job.teacher!r}")


def pooled(matrices: Sequence[CorrectionMatrix]) -> CorrectionMatrix:
    """Several views' rows as one matrix, for a learner that fits one (multi-task protocol).

    Keyframe times are left out: rows of different episodes share no clock.
    """
    if len(matrices) == 1:
        return matrices[0]

    def stacked(name: str) -> np.ndarray | None:
        values = [getattr(matrix, name) for matrix in matrices]
        return None if any(value is None for value in values) else np.concatenate(values)

    labels = [matrix.constraints for matrix in matrices]
    return CorrectionMatrix(
        np.concatenate([matrix.original for matrix in matrices]),
        np.concatenate([matrix.corrected for matrix in matrices]),
        corrected_mask=stacked("corrected_mask"),
        reachable=stacked("reachable"),
        constraints=None if any(c is None for c in labels) else sum(map(tuple, labels), ()),
    )


def transform_error(
    applied: np.ndarray, plan: Plan, true_offset: np.ndarray
) -> tuple[float, float]:
    """Mean translation (mm) and rotation (°) error of transformed poses against the truth."""
    ideal = geo.compose(plan.poses, true_offset)
    position, angle = geo.pose_distance(applied, ideal)
    return float(position.mean() * 1e3), float(np.degrees(angle).mean())


@dataclass(frozen=True)
class TooltipError:
    """Where a transformed plan puts the replacement tool's tooltip, against the source's.

    A transform can be right at the keyframes it was corrected on and wrong elsewhere (Eq. 4
    adds t̂ in the world, so it holds only at the corrected keyframes' orientation): these
    say which.
    """

    keyframes_mm: float | None
    """Largest tooltip distance (mm) at the plan's constrained keyframes (None if none)."""
    max_mm: float
    """Largest tooltip distance (mm) over the whole plan."""
    max_at_s: float
    """Plan time (s) of that largest distance."""


def tooltip_error(
    applied: np.ndarray, plan: Plan, source_tooltip: np.ndarray, replacement_tooltip: np.ndarray
) -> TooltipError:
    """The replacement tooltip under ``applied`` against the source tooltip under ``plan``.

    The tooltips are the demo task's, each in its tool's TCP frame.
    """
    placed = geo.compose(applied, replacement_tooltip)[:, :3]
    wanted = geo.compose(plan.poses, source_tooltip)[:, :3]
    distance = 1e3 * np.linalg.norm(placed - wanted, axis=1)
    constrained = [
        int(np.argmin(np.abs(plan.times - time)))
        for time, constraint in zip(plan.keyframe_times, plan.constraints, strict=False)
        if constraint != "free"
    ]
    worst = int(np.argmax(distance))
    at_keyframes = float(distance[constrained].max()) if constrained else None
    return TooltipError(at_keyframes, float(distance[worst]), float(plan.times[worst]))


def _diagnostics(transform: Any) -> Diagnostics:
    """A transform's diagnostics as a JSON object (a user's transform may have none).

    Diagnostics that are not JSON are kept as their ``repr`` under ``"unserializable"``, and
    JSON that is not an object under ``"value"``.
    """
    diagnostics = to_jsonable(getattr(transform, "diagnostics", {}))
    try:
        json.dumps(diagnostics, allow_nan=False)
    except (TypeError, ValueError):
        return Diagnostics({"unserializable": repr(diagnostics)[:500]})
    return Diagnostics(diagnostics if isinstance(diagnostics, dict) else {"value": diagnostics})


def failed_records(job: UnitJob, keys: Iterable[str], reason: str) -> list[CellRecord]:
    """Failed records of the unit's cells named by ``keys`` (made where a worker was lost)."""
    cells = {cell.key: cell for cell in job.unit.cells()}
    return [CellRecord(cells[key], error=reason) for key in keys]


@dataclass(frozen=True)
class Guard:
    """A unit's event: learner or teacher code runs now on behalf of ``keys`` (empty: returned).

    If that code hangs past the grid's timeout or kills its process, exactly these cells
    fail; the supervisor (:mod:`~tooltransfer_env.benchmarks.grid.backends`) reruns the rest.
    """

    keys: tuple[str, ...] = ()
    what: str = ""


RETURNED = Guard()
"""The guarded learner or teacher code returned."""


@dataclass(frozen=True)
class Collected:
    """A unit's newly collected correction matrix, for the driver to save.

    Workers may run on other machines, so they send results back instead of writing files.
    """

    matrix: CorrectionMatrix
    index: int = 0
    """Which of the unit's correction tasks it is for."""


Event = Guard | Collected | CellRecord
"""What a unit yields: guards around learner code, its new correction matrix, and one record
per finished cell."""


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


def _fit(
    name: str,
    views: Sequence[CorrectionMatrix],
    context: TransferContext | None = None,
    sandbox: Sandbox | None = None,
) -> _Fit:
    """Fit learner ``name`` on ``views`` of the unit's matrices (and the context, if taken).

    Several views (multi-task) go to ``fit_tasks`` if the learner has one, else to ``fit``
    as one :func:`pooled` matrix; with a ``sandbox`` (the trial-and-error track), to
    ``fit_with_trials`` (one view, or the list of several).
    """
    start = time.perf_counter()
    try:
        learner = load_learner(trial_learner(name)[0])
        arguments = () if context is None else (context,)
        if sandbox is not None:
            given = views[0] if len(views) == 1 else list(views)
            transform = learner.fit_with_trials(given, context, sandbox)
        elif len(views) > 1 and callable(getattr(learner, "fit_tasks", None)):
            transform = learner.fit_tasks(list(views), *arguments)
        else:
            transform = learner.fit(pooled(views), *arguments)
    except Exception:  # a user's learner may raise anything; the grid goes on
        return _Fit(None, time.perf_counter() - start, traceback.format_exc(limit=3))
    return _Fit(transform, time.perf_counter() - start, _transform_problem(transform, name))


def _fits_with_context(
    job: UnitJob,
    cells: Sequence[Cell],
    matrices: Sequence[CorrectionMatrix],
    views: Sequence[CorrectionMatrix],
    demo_task: str,
    plan: Plan,
) -> Iterator[Guard | tuple[str, _Fit]]:
    """Fit each context-taking learner of ``cells`` for ``demo_task`` (guards around each).

    ``matrices`` are the unit's full matrices (the context is observed from them), ``views``
    what the learners are shown of them.
    """
    names = [name for name in dict.fromkeys(c.learner for c in cells) if name != GROUND_TRUTH]
    names = [name for name in names if _takes_context(name)]
    if not names:
        return
    unit = job.unit
    corrected = [
        (matrix, worker_cache.plan(task, unit.source_tool, unit.seed, job.randomize))
        for matrix, task in zip(matrices, unit.correction_tasks, strict=True)
    ]
    context = transfer_context(
        tools.get(unit.source_tool),
        tools.get(unit.replacement_tool),
        demo_task,
        plan,
        corrected,
        unit.seed,
        job.randomize,
    )
    for name in names:
        keys = tuple(c.key for c in cells if c.learner == name and c.demo_task == demo_task)
        budget = trial_learner(name)[1]
        sandbox = None if budget is None else _sandbox(job, demo_task, budget)
        yield Guard(keys, f"fit() of learner {name!r} for demo task {demo_task!r}")
        fit = _fit(name, views, context, sandbox)
        yield RETURNED
        yield name, fit


def _takes_context(name: str) -> bool:
    """Whether the cell learner ``name`` is fitted with a context (every trial learner is)."""
    base, budget = trial_learner(name)
    return budget is not None or takes_context(load_learner(base))


def _sandbox(job: UnitJob, demo_task: str, budget: int) -> Sandbox:
    """``budget`` practice rollouts of ``demo_task`` with the unit's replacement tool.

    Rollout ``i`` runs in episode :func:`~tooltransfer_env.learners.sandbox.practice_seeds`
    ``[i]``: the source's plan for that episode's layout, transformed, executed.
    """
    unit = job.unit

    def rollout(transform: Any, seed: int) -> Trial:
        plan = worker_cache.plan(demo_task, unit.source_tool, seed, job.randomize)
        applied, error = _apply(transform, plan.poses.copy(), "a practice rollout's transform")
        if applied is None:
            raise ValueError(error)
        result = worker_cache.execute(
            demo_task, unit.replacement_tool, job.randomize, plan.with_poses(applied), seed
        )
        return Trial(result.performance, result.success)

    return Sandbox(budget, rollout, practice_seeds(unit.seed, budget))


def _apply(transform: Any, poses: np.ndarray, learner: str) -> tuple[np.ndarray | None, str | None]:
    """The poses a transform gives for ``poses``, or why there are none."""
    try:
        applied = transform.apply(poses)
    except Exception:
        return None, traceback.format_exc(limit=3)
    problem = _poses_problem(applied, poses, learner)
    return (None, problem) if problem else (np.asarray(applied, dtype=np.float64), None)


def _recorded_execution(job: UnitJob, task: str, plan: Plan, video: Path) -> Execution:
    """``execute_plan`` of ``plan`` while recording it to ``video`` (never from the cache)."""
    env = worker_cache.env(task, job.unit.replacement_tool, job.randomize)
    recorder = FrameRecorder(env.model, size=VIDEO_SIZE)
    result = execute_plan(env, plan, seed=job.unit.seed, on_step=recorder.capture)
    recorder.save(video)
    return result


def run_unit(job: UnitJob) -> Iterator[Event]:
    """Run one unit: yield its events, one record per cell not in ``job.skip``.

    BLAS runs on one thread here: the grid is parallel across units, and a fixed thread
    count keeps floating-point sums in the same order on every backend and machine size.
    """
    import_modules(job.imports)
    unknown = [
        name
        for name in (job.unit.source_tool, job.unit.replacement_tool)
        if name not in tools.names()
    ]
    if unknown:  # generated family members, rebuilt from their names
        # Imported only then: the families' designs import trimesh (~1.5 s of a worker's start).
        from tooltransfer_env.tools.families import register_named

        register_named(unknown)
    with threadpool_limits(limits=1):
        yield from _run_unit(job)


def _run_unit(job: UnitJob) -> Iterator[Event]:
    unit = job.unit
    cells = [c for c in unit.cells() if c.key not in job.skip]
    if not cells:
        return
    keys = tuple(c.key for c in cells)
    matrices, corrections_s = [], 0.0
    for index in range(len(unit.correction_tasks)):
        matrix, seconds = yield from collect_corrections(job, index, keys)
        if saved_matrix(job, index) is None:
            yield Collected(matrix, index)
        matrices.append(matrix)
        corrections_s += seconds
    matrix = pooled(matrices)
    structure = correction_structure(matrix)
    # Rows whose teacher pose the arm could not reach (None: a matrix saved without the flag).
    unreachable = None if matrix.reachable is None else int((~matrix.reachable).sum())
    views = [learner_view(m, job.learner_inputs) for m in matrices]
    fits: dict[str, _Fit] = {}
    for name in dict.fromkeys(c.learner for c in cells):
        if name != GROUND_TRUTH and not _takes_context(name):
            keys = tuple(c.key for c in cells if c.learner == name)
            yield Guard(keys, f"fit() of learner {name!r}")
            fits[name] = _fit(name, views)
            yield RETURNED
    for demo_task in dict.fromkeys(c.demo_task for c in cells):
        plan = worker_cache.plan(demo_task, unit.source_tool, unit.seed, job.randomize)
        true_offset = true_transform(demo_task, unit.source_tool, unit.replacement_tool)
        similar = all(
            tooltip_similar(unit.source_tool, unit.replacement_tool, task, demo_task)
            for task in unit.correction_tasks
        )
        task_fits = dict(fits)
        for event in _fits_with_context(job, cells, matrices, views, demo_task, plan):
            if isinstance(event, Guard):
                yield event
            else:
                task_fits[event[0]] = event[1]
        for cell in (c for c in cells if c.demo_task == demo_task):
            if cell.learner == GROUND_TRUTH:  # the upper bound: the demo task's true offset
                fit = _Fit(GroundTruthTransform(true_offset, "demo task").fit(matrix), 0.0, None)
            else:
                fit = task_fits[cell.learner]
            setup = CellSetup(
                teacher=job.teacher,
                tooltip_similar=bool(similar),
                fit_s=fit.seconds,
                corrections_s=corrections_s,
                learner_inputs=job.learner_inputs,
                corrections_total=len(matrix),
                corrections_unreachable=unreachable,
                structure=structure,
            )
            if fit.error is not None:
                yield CellRecord(cell, error=fit.error, setup=setup)
                continue
            start = time.perf_counter()
            yield Guard((cell.key,), f"apply() of learner {cell.learner!r}")
            applied, error = _apply(fit.transform, plan.poses.copy(), cell.learner)
            yield RETURNED
            if applied is None:
                yield CellRecord(cell, error=error, setup=setup)
                continue
            transformed = plan.with_poses(applied)
            video = job.videos.get(cell.key)
            if video is None:
                result = worker_cache.execute(
                    demo_task, unit.replacement_tool, job.randomize, transformed, unit.seed
                )
            else:
                result = _recorded_execution(job, demo_task, transformed, video)
            mm, deg = transform_error(applied, plan, true_offset)
            tooltip = tooltip_error(
                applied,
                plan,
                tools.get(unit.source_tool).tooltip_in_tcp(demo_task),
                tools.get(unit.replacement_tool).tooltip_in_tcp(demo_task),
            )
            share = result.extras.get("tool_contact_share")
            outcome = Outcome(
                score=float(result.score),
                performance=float(result.performance),
                success=bool(result.success),
                steps=int(result.steps),
                diagnostics=_diagnostics(fit.transform),
                transform_error_mm=mm,
                transform_error_deg=deg,
                tooltip_error_keyframes_mm=tooltip.keyframes_mm,
                tooltip_error_max_mm=tooltip.max_mm,
                tooltip_error_max_at_s=tooltip.max_at_s,
                execute_s=time.perf_counter() - start,
                tool_contact_share=None if share is None else float(share),
            )
            yield CellRecord(
                cell, setup=setup, outcome=outcome, video=None if video is None else str(video)
            )
