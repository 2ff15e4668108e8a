"""Performance section of the learners: wall time and memory of one ``fit``.

Every built-in learner fits the matrices of the synthetic Fig. 3 suite
(:mod:`tooltransfer_env.corrections.synthetic`, the data the tests use): K = 7-12 keyframes (the
paper's
demonstration lengths), both structures, every built-in tool, the ``paper`` teacher's noise,
10 % outliers and 0-50 % uncorrected keyframes (``tool-aware`` without a context: its rigid
offset seed).  Reported: the median and p95 fit time over
those, best-fit's median at K = 12 in wall and CPU time (target: at most 20 ms on one core;
CPU time is what a shared machine inflates least), and the time and peak traced memory of
one fit on 10⁴ rows (target: < 1 s and < 200 MB for every learner; the fits are linear in
K); and ``tool-aware``'s median fit time per grid cell with real contexts
(:func:`tool_aware_fit_time`).  Run it alone with
``python -c "from tooltransfer_env.benchmarks.perf.learners import main; main()"``.
"""

from __future__ import annotations

import time
import tracemalloc

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.baselines import BUILTIN_LEARNERS, GroundTruthTransform, ToolAwareTransfer
from tooltransfer_env.benchmarks.perf import SEED, Row
from tooltransfer_env.corrections import CorrectionMatrix, synthetic
from tooltransfer_env.learners import Learner
from tooltransfer_env.tasks import TASKS

LARGE_ROWS = 10_000


def _learners() -> dict[str, Learner]:
    learners = {name: factory() for name, factory in BUILTIN_LEARNERS.items()}
    learners["ground-truth"] = GroundTruthTransform(geo.IDENTITY_POSE)  # no tool lookup
    return learners


def learner_fit_time(per_cell: int = 1) -> list[Row]:
    """Fit time (ms) over the suite, best-fit at K = 12, and one 10⁴-row fit per learner."""
    matrices = [m.corrections for m in synthetic.suite(SEED, per_cell)]
    rng = np.random.default_rng(SEED)
    twelve = [
        synthetic.synthetic_matrix(rng, structure, "sweep", "hammer", "mug", 12).corrections
        for structure in synthetic.STRUCTURES
        for _ in range(15)
    ]
    large = synthetic.synthetic_matrix(rng, "tooltip", "sweep", "hammer", "mug", LARGE_ROWS)
    rows = []
    for name, learner in _learners().items():
        milli = 1e3 * np.array([_seconds(learner, matrix) for matrix in matrices])
        rows += [
            Row("learners", f"{name} fit median", float(np.median(milli)), "ms"),
            Row("learners", f"{name} fit p95", float(np.percentile(milli, 95)), "ms"),
        ]
        if name == "best-fit":
            at_twelve = 1e3 * np.array([_seconds(learner, m, both=True) for m in twelve])
            median_wall, median_cpu = np.median(at_twelve, axis=0)
            rows += [
                Row("learners", "best-fit fit median, K = 12", float(median_wall), "ms"),
                Row("learners", "best-fit fit median, K = 12, CPU time", float(median_cpu), "ms"),
            ]
        seconds = _seconds(learner, large.corrections)
        tracemalloc.start()
        learner.fit(large.corrections)
        peak = tracemalloc.get_traced_memory()[1]
        tracemalloc.stop()
        rows += [
            Row("learners", f"{name} fit, K = {LARGE_ROWS}", seconds, "s"),
            Row("learners", f"{name} peak memory, K = {LARGE_ROWS}", peak / 1e6, "MB"),
        ]
    return rows


def _seconds(learner: Learner, corrections: CorrectionMatrix, both: bool = False):
    """Wall seconds of one fit, or ``(wall, CPU)`` seconds."""
    start, cpu = time.perf_counter(), time.process_time()
    learner.fit(corrections)
    wall = time.perf_counter() - start
    return (wall, time.process_time() - cpu) if both else wall


def tool_aware_fit_time() -> list[Row]:
    """Median time per grid cell to fill a context and to fit ``tool-aware`` with it.

    Real contexts (replays in MuJoCo) for every task, source tool and replacement tool at
    seed 0, with the correction task's matrix from the oracle.  The first context of a cell
    replays the demonstrations and the correction episode; its pieces (clouds, contacts, free
    surfaces) are then cached, as in a grid worker, and the cells after it cost the fit only.
    """
    from tooltransfer_env import tools
    from tooltransfer_env.corrections.oracle import CorrectionOracle
    from tooltransfer_env.envs.tool_transfer import ToolTransferEnv
    from tooltransfer_env.learners.observe import transfer_context
    from tooltransfer_env.skills.demos import demonstrate, task_model

    learner = ToolAwareTransfer()
    first, build, fit = [], [], []
    for task in TASKS:
        for source in tools.SOURCE_TOOLS:
            plan = task_model(demonstrate(task, source, SEED)).plan()
            correction_task = synthetic.TASKS[(synthetic.TASKS.index(task) + 1) % 3]
            corrected_plan = task_model(demonstrate(correction_task, source, SEED)).plan()
            for replacement in tools.REPLACEMENT_TOOLS:
                env = ToolTransferEnv(
                    task=correction_task, tool=replacement, control_mode="ee_pose"
                )
                matrix = CorrectionOracle(env, source).collect(corrected_plan, seed=SEED)
                env.close()
                arguments = (
                    tools.get(source),
                    tools.get(replacement),
                    task,
                    plan,
                    [(matrix, corrected_plan)],
                    SEED,
                )
                start = time.perf_counter()
                learner.fit(matrix, transfer_context(*arguments, True))  # fill the caches
                first.append(time.perf_counter() - start)
                start = time.perf_counter()
                context = transfer_context(*arguments, True)
                build.append(time.perf_counter() - start)
                start = time.perf_counter()
                learner.fit(matrix, context)
                fit.append(time.perf_counter() - start)
    return [
        Row("learners", "tool-aware first context + fit median", float(np.median(first)), "s"),
        Row(
            "learners", "tool-aware context per cell median (cached)", 1e3 * np.median(build), "ms"
        ),
        Row("learners", "tool-aware fit per cell median", 1e3 * float(np.median(fit)), "ms"),
        Row("learners", "tool-aware fit per cell p95", 1e3 * float(np.percentile(fit, 95)), "ms"),
    ]


def main() -> None:
    """Print this section's rows."""
    for row in learner_fit_time() + tool_aware_fit_time():
        print(f"{row.metric:45s} {row.value:10.3f} {row.unit}")
