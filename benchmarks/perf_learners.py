"""Performance section of the learners: wall time of one ``fit`` per correction matrix.

Every built-in learner fits the same seeded synthetic matrices with K = 7-12 keyframes (the
paper's demonstration lengths): half orientation-constraint corrections (one EE-frame
rotation, offsets along a line), half tooltip-constraint corrections (the EE revolving about
a tooltip), with 1 mm / 0.5° teacher noise and one wrongly grabbed keyframe in five.  The
target is a best-fit median of at most 20 ms on one core.  Add the section to
:data:`tooltransfer_env.benchmarks.perf.SECTIONS` as
``"tooltransfer_env.benchmarks.perf_learners:learner_fit_time"``.
"""

from __future__ import annotations

import time

import numpy as np

from tooltransfer_env import geometry as geo
from tooltransfer_env.baselines import BUILTIN_LEARNERS, GroundTruthTransform
from tooltransfer_env.benchmarks.perf import SEED, Row
from tooltransfer_env.corrections import CorrectionMatrix

KEYFRAME_COUNTS = range(7, 13)
_APPROACH = np.array([0.0, 0.0, 1.0])
_DOWN = geo.quat_from_axis_angle([1.0, 0.0, 0.0], np.pi)


def synthetic_matrix(rng: np.random.Generator, count: int, tooltip: bool) -> CorrectionMatrix:
    """One seeded synthetic correction matrix of either constraint type."""
    tilt = geo.quat_from_rotvec(rng.normal(0.0, np.radians(2.0), (count, 3)))
    original = geo.make_pose(
        rng.uniform([0.35, -0.2, 0.1], [0.65, 0.2, 0.3], (count, 3)), geo.multiply(tilt, _DOWN)
    )
    if tooltip:
        axes = np.cross(_APPROACH, rng.normal(size=(count, 3)))
        turns = geo.quat_from_axis_angle(axes, np.radians(rng.uniform(-35.0, 35.0, count)))
        offsets = geo.make_pose(0.18 * _APPROACH - 0.15 * geo.rotate(turns, _APPROACH), turns)
        ideal = geo.compose(original, offsets)
    else:
        line = rng.normal(size=3)
        shift = 0.03 + rng.uniform(-0.06, 0.06, (count, 1)) * line / np.linalg.norm(line)
        turn = geo.quat_from_axis_angle([0.3, 1.0, 0.2], np.radians(25.0))
        ideal = geo.make_pose(original[:, :3] + shift, geo.multiply(original[:, 3:], turn))
    noise = geo.quat_from_rotvec(rng.normal(0.0, np.radians(0.5), (count, 3)))
    corrected = geo.make_pose(
        ideal[:, :3] + rng.normal(0.0, 0.001, (count, 3)), geo.multiply(noise, ideal[:, 3:])
    )
    for row in np.flatnonzero(rng.random(count) < 0.2):
        wrong = geo.quat_from_axis_angle(rng.normal(size=3), rng.uniform(0.3, 1.0))
        corrected[row, :3] += rng.uniform(-0.1, 0.1, 3)
        corrected[row, 3:] = geo.multiply(wrong, corrected[row, 3:])
    return CorrectionMatrix(original, corrected)


def learner_fit_time(matrices_per_count: int = 10) -> list[Row]:
    """Median and p95 fit time (ms) of every built-in learner over the synthetic matrices."""
    rng = np.random.default_rng(SEED)
    matrices = [
        synthetic_matrix(rng, count, tooltip=bool(i % 2))
        for count in KEYFRAME_COUNTS
        for i in range(matrices_per_count)
    ]
    learners = {name: factory() for name, factory in BUILTIN_LEARNERS.items()}
    learners["ground-truth"] = GroundTruthTransform(geo.IDENTITY_POSE)  # no tool lookup
    rows = []
    for name, learner in learners.items():
        seconds = []
        for matrix in matrices:
            start = time.perf_counter()
            learner.fit(matrix)
            seconds.append(time.perf_counter() - start)
        milli = 1e3 * np.asarray(seconds)
        rows += [
            Row("learners", f"{name} fit median", float(np.median(milli)), "ms"),
            Row("learners", f"{name} fit p95", float(np.percentile(milli, 95)), "ms"),
        ]
    return rows
