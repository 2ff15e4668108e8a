"""The DMP task model reproduces keyframe demonstrations; Plan validates and interpolates."""

import fcntl
import os
import subprocess
import sys
import time

import numpy as np
import pytest
from movement_primitives.dmp import CartesianDMP
from threadpoolctl import threadpool_limits

from tooltransfer_env import geometry as geo
from tooltransfer_env.cache import CACHE_ENV
from tooltransfer_env.robot.trajectory import PosePath
from tooltransfer_env.skills.demos import demonstrate, task_model
from tooltransfer_env.skills.dmp import TaskModel
from tooltransfer_env.skills.plan import Plan


def demo_keyframes(k: int = 9):
    rng = np.random.default_rng(3)
    positions = np.array([0.45, 0.0, 0.2]) + rng.uniform(-0.1, 0.1, size=(k, 3))
    quats = geo.multiply(
        np.array([0.0, 1.0, 0.0, 0.0]),
        geo.quat_from_axis_angle(rng.normal(size=(k, 3)), rng.uniform(0, 0.6, size=k)),
    )
    return geo.make_pose(positions, quats), np.arange(k) * 1.2


def test_the_demonstration_path_passes_through_its_keyframes():
    poses, times = demo_keyframes()
    path = PosePath(poses[0], poses[1:], np.diff(times))
    for pose, t in zip(poses, times, strict=True):
        reached = path.pose_at(t - times[0])
        assert np.linalg.norm(reached[:3] - pose[:3]) < 1e-9
        assert geo.quat_angle(reached[3:], pose[3:]) < 1e-6


def test_dmp_reproduces_demonstration_keyframes_within_a_millimetre():
    poses, times = demo_keyframes()
    plan = TaskModel(poses, times).plan()
    planned = plan.keyframe_poses()
    position_error, angle_error = geo.pose_distance(planned, poses)
    assert position_error.max() < 1e-3
    assert np.degrees(angle_error).max() < 0.5
    assert plan.duration == pytest.approx(times[-1], abs=0.02)


def test_plan_validation_and_transform():
    poses, times = demo_keyframes()
    plan = TaskModel(poses, times, constraints=("free",) + ("position",) * 8).plan()
    shifted = plan.transformed(lambda p: p + np.array([0, 0, 0.1, 0, 0, 0, 0]))
    np.testing.assert_allclose(shifted.poses[:, 2] - plan.poses[:, 2], 0.1)
    assert shifted.constraints == plan.constraints
    with pytest.raises(ValueError, match="NaN"):
        Plan(plan.times, np.full_like(plan.poses, np.nan), plan.keyframe_times)
    with pytest.raises(ValueError, match="at least one keyframe"):
        Plan(plan.times, plan.poses, np.zeros(0))
    with pytest.raises(ValueError, match="constraint"):
        Plan(plan.times, plan.poses, plan.keyframe_times, ("sideways",) * len(times))


def _plans_in(cache):
    return sorted((cache / "plans").glob("*.npz"))


def test_a_plan_comes_back_from_the_cache_bit_for_bit_without_fitting(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    poses, times = demo_keyframes()
    start = poses[0] + np.array([0.02, -0.01, 0.0, 0, 0, 0, 0])
    fresh = TaskModel(poses, times).plan()
    fresh_from_start = TaskModel(poses, times).plan(start=start)
    assert len(_plans_in(tmp_path)) == 2  # the demonstration's start and another: two keys

    def no_fitting(*arguments, **keywords):
        raise AssertionError("a cached plan fitted the DMP again")

    monkeypatch.setattr(CartesianDMP, "imitate", no_fitting)
    for cached, expected in (
        (TaskModel(poses, times).plan(), fresh),
        (TaskModel(poses, times).plan(start=start), fresh_from_start),
    ):
        assert cached.times.tobytes() == expected.times.tobytes()
        assert cached.poses.tobytes() == expected.poses.tobytes()
        assert cached.keyframe_times.tobytes() == expected.keyframe_times.tobytes()
    other_constraints = ("free",) + ("position",) * (len(times) - 1)
    with pytest.raises(AssertionError, match="fitted the DMP again"):  # another key: a miss
        TaskModel(poses, times, constraints=other_constraints).plan()


def test_a_damaged_or_unwritable_cache_costs_time_never_a_plan(monkeypatch, tmp_path):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path))
    poses, times = demo_keyframes()
    expected = TaskModel(poses, times).plan()
    (stored,) = _plans_in(tmp_path)
    stored.write_bytes(stored.read_bytes()[:1000])  # a file cut short (a full disk, a kill)
    replanned = TaskModel(poses, times).plan()
    assert replanned.poses.tobytes() == expected.poses.tobytes()
    with np.load(stored) as rewritten:  # and the file was written again, whole
        assert rewritten["poses"].shape == expected.poses.shape
    blocked = tmp_path / "a-file"
    blocked.write_text("not a directory")
    monkeypatch.setenv(CACHE_ENV, str(blocked))  # <cache>/plans cannot be made
    unwritable = TaskModel(poses, times).plan()
    assert unwritable.poses.tobytes() == expected.poses.tobytes()


def test_a_plan_does_not_depend_on_the_callers_blas_threads(monkeypatch, tmp_path):
    # A real demonstration: its fit's sums change in the last bits with the thread count.
    demo = demonstrate("hammer", "hammer", seed=0)
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "any-threads"))
    with threadpool_limits(limits=max(2, os.cpu_count() or 1)):
        many = task_model(demo).plan()
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "one-thread"))
    with threadpool_limits(limits=1):
        one = task_model(demo).plan()
    assert many.poses.tobytes() == one.poses.tobytes()  # so a cached plan is right for anyone


WAITING_PLANNER = """
import sys
import numpy as np
from tooltransfer_env.skills.dmp import TaskModel
keyframes = np.load(sys.argv[1])
print("ready", flush=True)
np.save(sys.argv[2], TaskModel(keyframes["poses"], keyframes["times"]).plan().poses)
"""


def test_a_plan_another_process_is_fitting_is_waited_for_not_fitted_again(tmp_path):
    cache = tmp_path / "cache"
    poses, times = demo_keyframes()
    environment = {**os.environ, CACHE_ENV: str(cache)}
    with pytest.MonkeyPatch.context() as patch:
        patch.setenv(CACHE_ENV, str(cache))
        fitted = TaskModel(poses, times).plan()
    (stored,) = _plans_in(cache)
    stored.unlink()  # a miss again, and this process plays the one fitting it
    np.savez(tmp_path / "keyframes.npz", poses=poses, times=times)
    with open(stored.with_suffix(".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        child = subprocess.Popen(
            [sys.executable, "-c", WAITING_PLANNER, tmp_path / "keyframes.npz", tmp_path / "got"],
            env=environment,
            stdout=subprocess.PIPE,
            text=True,
        )
        assert child.stdout.readline() == "ready\n"
        time.sleep(0.5)  # the child missed the plan and waits for the lock (a fit takes > 1 s)
        assert child.poll() is None
        marked = fitted.poses.copy()
        marked[:, :3] += 1.0  # a plan only a waiting reader can return
        np.savez(stored, times=fitted.times, poses=marked)
    assert child.wait(timeout=120) == 0
    assert np.load(tmp_path / "got.npy").tobytes() == marked.tobytes()
