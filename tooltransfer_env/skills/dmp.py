"""Cartesian DMP task model (position + quaternion), trained on demonstration keyframes.

The paper trains a Dynamic Movement Primitive on each keyframe demonstration and plans the
task with it (Sec. 5.1).  We use the maintained ``movement_primitives`` implementation
(``CartesianDMP``, quaternions ``[w, x, y, z]`` like MuJoCo).  A keyframe demonstration is
turned into a dense trajectory by minimum-jerk segments between consecutive keyframes -
what replaying the keyframes on the arm produces - and the DMP imitates that trajectory.

Fitting and integrating the DMP takes 1-3 s in ``movement_primitives``' Python integrator,
while everything that runs the benchmark asks for the same few plans again and again (every
grid worker, every run, every test).  A plan is a pure function of the keyframes, their times
and constraints, the DMP settings, the start and goal, and the versions of the packages doing
the arithmetic, so :meth:`TaskModel.plan` keeps it in the user cache
(``<cache>/plans/<sha256 of all of that>.npz``, :mod:`tooltransfer_env.cache`) and reads it
back bit for bit; the DMP is fitted only when a plan is not there.  Processes that miss the
same plan at once (a grid's workers starting together) take turns on a lock file beside it:
one fits and writes the plan, the others wait and read it.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import importlib.metadata
import json
import os
import tempfile
import zipfile
from collections.abc import Iterator
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike
from threadpoolctl import threadpool_limits

from tooltransfer_env import geometry as geo
from tooltransfer_env.cache import cache_dir
from tooltransfer_env.geometry import Array
from tooltransfer_env.robot.trajectory import PosePath
from tooltransfer_env.skills.plan import Plan

if TYPE_CHECKING:
    from movement_primitives.dmp import CartesianDMP

DEFAULT_DT = 0.01
"""Planning step (s) of the dense trajectory."""
DEFAULT_WEIGHTS_PER_DIM = 50
"""Basis functions per dimension; 50 reproduces 8-12 keyframes to well under 1 mm."""
PLAN_CACHE_FORMAT = 2
"""Bumped whenever what a cached plan file holds, or how a plan is made, changes (2: one
BLAS thread)."""
PLAN_PACKAGES = ("movement_primitives", "pytransform3d", "numpy")
"""The packages whose releases can change a plan's floating-point numbers (part of its key)."""


def _dense(poses: Array, times: Array, dt: float) -> tuple[Array, Array]:
    path = PosePath(poses[0], poses[1:], np.diff(times))
    dense_times = np.arange(0.0, path.duration + 0.5 * dt, dt)
    return dense_times + times[0], np.stack([path.pose_at(t) for t in dense_times])


def _checked_keyframes(keyframe_poses: ArrayLike, keyframe_times: ArrayLike) -> tuple[Array, Array]:
    poses = geo.as_pose(keyframe_poses, "keyframe poses")
    times = np.asarray(keyframe_times, dtype=np.float64)
    if poses.ndim != 2 or len(poses) < 2 or times.shape != (len(poses),):
        raise ValueError(
            f"need K >= 2 keyframe poses (K, 7) and K times; got {poses.shape}, {times.shape}"
        )
    if not np.all(np.isfinite(times)):
        raise ValueError(f"keyframe times must be finite: {times}")
    return poses, times


class TaskModel:
    """A Cartesian DMP trained on one keyframe demonstration; ``plan()`` reproduces the task.

    Args:
        keyframe_poses: ``(K, 7)`` EE poses of the demonstration, K >= 2.
        keyframe_times: ``(K,)`` increasing times (s); the first is taken as 0.
        constraints: one label per keyframe (see :data:`tooltransfer_env.tasks.base.CONSTRAINTS`).
        dt: planning step (s).
        weights_per_dim: DMP basis functions per dimension.
    """

    def __init__(
        self,
        keyframe_poses: ArrayLike,
        keyframe_times: ArrayLike,
        constraints: tuple[str, ...] = (),
        dt: float = DEFAULT_DT,
        weights_per_dim: int = DEFAULT_WEIGHTS_PER_DIM,
    ) -> None:
        poses, times = _checked_keyframes(keyframe_poses, keyframe_times)
        self.keyframe_times = times - times[0]
        self.constraints = tuple(constraints)
        self.dt = dt
        self._keyframe_poses = poses
        self._weights_per_dim = weights_per_dim
        self._dmp: CartesianDMP | None = None  # fitted for the first plan not in the cache

    def plan(self, start: ArrayLike | None = None, goal: ArrayLike | None = None) -> Plan:
        """Plan the task from ``start`` to ``goal`` (default: the demonstration's own)."""
        start_pose = None if start is None else geo.as_pose(start, "start pose")
        goal_pose = None if goal is None else geo.as_pose(goal, "goal pose")
        path = cache_dir() / "plans" / f"{self._digest(start_pose, goal_pose)}.npz"
        stored = _load(path)
        if stored is None:
            with _turn(path):  # another process may be fitting this plan: wait for its file
                stored = _load(path)
                if stored is None:
                    stored = self._integrate(start_pose, goal_pose)
                    _store(path, *stored)
        times, poses = stored
        return Plan(times - times[0], poses, self.keyframe_times, self.constraints)

    def _integrate(self, start: Array | None, goal: Array | None) -> tuple[Array, Array]:
        """Fit the DMP (once) and integrate it open loop from ``start`` to ``goal``.

        On one BLAS thread: the fit's sums come out in another order with more threads (the
        plans of 2 and 1 threads differ by 6e-16, enough for an execution's contacts to go
        another way), and a cached plan must be the same number whatever process made it.
        """
        # Imported on a miss only: movement_primitives pulls in scipy.interpolate (~1 s of a
        # grid worker's start), and a process whose plans are all cached needs none of it.
        from movement_primitives.dmp import CartesianDMP

        with threadpool_limits(limits=1):
            if self._dmp is None:
                demo_times, demo_poses = _dense(self._keyframe_poses, self.keyframe_times, self.dt)
                # Keep quaternions on one hemisphere so the DMP sees a continuous signal.
                flips = np.sum(demo_poses[1:, 3:] * demo_poses[:-1, 3:], axis=1) < 0
                demo_poses[1:, 3:] *= np.cumprod(np.where(flips, -1.0, 1.0))[:, None]
                self._dmp = CartesianDMP(
                    execution_time=float(demo_times[-1]),
                    dt=self.dt,
                    n_weights_per_dim=self._weights_per_dim,
                )
                self._dmp.imitate(demo_times, demo_poses)
                self._demo_start, self._demo_goal = demo_poses[0], demo_poses[-1]
            self._dmp.configure(
                start_y=self._demo_start if start is None else start,
                goal_y=self._demo_goal if goal is None else goal,
            )
            return self._dmp.open_loop()

    def _digest(self, start: Array | None, goal: Array | None) -> str:
        """sha256 of everything a plan depends on (``None``: the demonstration's own pose)."""
        digest = hashlib.sha256()
        for array in (self._keyframe_poses, self.keyframe_times):
            digest.update(np.ascontiguousarray(array, dtype=np.float64).tobytes())
        for pose in (start, goal):
            digest.update(b"demonstration's" if pose is None else pose.tobytes())
        settings = {
            "format": PLAN_CACHE_FORMAT,
            "constraints": self.constraints,
            "dt": self.dt,
            "weights_per_dim": self._weights_per_dim,
            "versions": {name: importlib.metadata.version(name) for name in PLAN_PACKAGES},
        }
        digest.update(json.dumps(settings, sort_keys=True).encode())
        return digest.hexdigest()


def _load(path: Path) -> tuple[Array, Array] | None:
    """A cached plan's ``(times, poses)``, or None if the file is absent or damaged."""
    try:
        with np.load(path) as stored:
            return stored["times"], stored["poses"]
    except (OSError, EOFError, KeyError, ValueError, zipfile.BadZipFile):
        return None


@contextlib.contextmanager
def _turn(path: Path) -> Iterator[None]:
    """Hold the lock file ``<plan>.lock`` (blocking); without a writable cache, go on unlocked."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        lock = open(path.with_suffix(".lock"), "a")  # held for the with block below
    except OSError:
        yield
        return
    with lock:
        fcntl.flock(lock, fcntl.LOCK_EX)  # released when the file is closed
        yield


def _store(path: Path, times: Array, poses: Array) -> None:
    """Write a plan file atomically (a concurrent reader sees all of it or nothing)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        handle, staging = tempfile.mkstemp(dir=path.parent, prefix=".staging-", suffix=".npz")
        with os.fdopen(handle, "wb") as file:
            np.savez(file, times=times, poses=poses)
        os.replace(staging, path)
    except OSError:  # a read-only or full cache costs time, never a plan
        pass
