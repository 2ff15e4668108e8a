"""A grid worker's caches: bounded, and a cache hit or a reused env gives the fresh result."""

import json
from dataclasses import replace

import numpy as np
import pytest

from tooltransfer_env.benchmarks.grid import worker_cache
from tooltransfer_env.benchmarks.grid.cells import Unit
from tooltransfer_env.benchmarks.grid.pipeline import Collected, UnitJob, run_unit
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.corrections.teachers import DEFAULT_TEACHER
from tooltransfer_env.skills.plan import Plan

TIMINGS = ("fit_s", "corrections_s", "execute_s")
"""Record fields that measure time (they differ between any two runs)."""


def test_bounded_cache_drops_the_least_recently_used():
    made = []
    cache = worker_cache.Bounded(2, lambda x: made.append(x) or x * 10)
    assert [cache.get(k, k) for k in (1, 2, 1, 3)] == [10, 20, 10, 30]  # 3 drops 2, not 1
    assert len(cache) == 2 and (cache.hits, cache.misses) == (1, 3)
    assert cache.get(1, 1) == 10 and cache.get(2, 2) == 20
    assert made == [1, 2, 3, 2]
    with pytest.raises(ValueError, match="size >= 1"):
        worker_cache.Bounded(0, str)


def test_plan_digest_sees_one_ulp_of_one_pose():
    plan = worker_cache.plan("hammer", "hammer", 0, True)
    with pytest.raises(ValueError, match="read-only"):  # shared by later units: never changed
        plan.poses[0, 0] = 0.0
    poses = plan.poses.copy()
    poses[len(poses) // 2, 0] = np.nextafter(poses[len(poses) // 2, 0], np.inf)
    moved = Plan(plan.times, poses, plan.keyframe_times, plan.constraints)
    assert worker_cache.plan_digest(moved) != worker_cache.plan_digest(plan)
    again = Plan(plan.times, poses.copy(), plan.keyframe_times, plan.constraints)
    assert worker_cache.plan_digest(again) == worker_cache.plan_digest(moved)


def _records(job: UnitJob) -> tuple[dict[str, dict], list[Collected]]:
    events = list(run_unit(job))
    records = {e.key: json.loads(e.to_json()) for e in events if isinstance(e, CellRecord)}
    return records, [e for e in events if isinstance(e, Collected)]


def _unit(correction_task: str) -> Unit:
    learners = ("no-tf", "ground-truth", "rigid-offset")
    return Unit(correction_task, "hammer", "mug", 0, ("hammer",), learners)


@pytest.mark.slow
def test_warm_worker_gives_the_records_of_a_fresh_one(tmp_path):
    """Unit B after unit A (its no-tf and ground-truth executions are cache hits; its
    rigid-offset runs in the env A's executions and B's oracle used) equals B run fresh."""
    worker_cache.clear()

    def job(task: str) -> UnitJob:
        return UnitJob(_unit(task), DEFAULT_TEACHER, True, (tmp_path / f"{task}.npz",))

    _records(job("hook"))
    warm, collected = _records(job("hammer"))
    hits, _ = worker_cache.stats()["executions"]
    assert hits == 2, worker_cache.stats()  # no-tf and ground-truth: same poses as unit A's
    worker_cache.clear()
    fresh, _ = _records(replace(job("hammer"), corrections=(collected[0].matrix,)))
    assert worker_cache.stats()["executions"] == (0, 3)
    assert warm.keys() == fresh.keys() and len(warm) == 3
    for key, record in warm.items():
        assert record["status"] == "ok", record
        without = {k: v for k, v in record.items() if k not in TIMINGS}
        assert without == {k: v for k, v in fresh[key].items() if k not in TIMINGS}, key


def test_a_worker_that_finished_a_unit_gets_one_sharing_its_executions_next(tmp_path):
    from collections import deque

    from tooltransfer_env.benchmarks.grid.backends import _take

    units = [
        Unit(t, "hammer", r, 0, ("hook",), ("no-tf",))
        for t in ("hook", "sweep")
        for r in ("mug", "scrub-brush")
    ]
    jobs = deque(UnitJob(u, DEFAULT_TEACHER, True, (tmp_path / u.matrix_files[0],)) for u in units)
    first = jobs[0]
    assert _take(jobs, None) is first  # nothing finished yet: queue order
    taken = _take(jobs, first)  # (sweep, mug) before (hook, scrub-brush): same source/replacement
    assert taken.unit == units[2]
    assert [j.unit for j in jobs] == [units[1], units[3]]
