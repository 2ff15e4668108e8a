"""Where the grid's units run: a local process pool (default) or Ray tasks.

Both backends call the same picklable ``run(unit)`` function and yield each unit's records as
soon as it finishes, so the caller can append them to ``cells.jsonl`` and advance the progress
bar; only the main process writes files.
"""

from __future__ import annotations

import multiprocessing
import os
from collections.abc import Callable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from typing import Any, TypeVar

from tooltransfer_env.validation import check_choice

BACKENDS = ("local", "ray")
"""Execution backends of the benchmark grid."""

U = TypeVar("U")
Records = list[dict[str, Any]]


def run_local(
    run: Callable[[U], Records], units: Sequence[U], workers: int
) -> Iterator[tuple[U, Records]]:
    """Run units in a pool of ``workers`` processes (in this process when ``workers`` is 1)."""
    if workers <= 1:
        for unit in units:
            yield unit, run(unit)
        return
    # spawn: workers start clean (no inherited MuJoCo/OpenGL state or threads).
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(max_workers=workers, mp_context=context) as pool:
        pending: dict[Future, U] = {pool.submit(run, unit): unit for unit in units}
        while pending:
            done, _ = wait(pending, return_when=FIRST_COMPLETED)
            for future in done:
                yield pending.pop(future), future.result()


def run_ray(
    run: Callable[[U], Records], units: Sequence[U], workers: int
) -> Iterator[tuple[U, Records]]:
    """Run units as Ray tasks on ``$RAY_ADDRESS`` or on a local Ray instance started here."""
    try:
        import ray
    except ImportError as error:
        raise ValueError(
            "the ray backend needs Ray: pip install 'tooltransfer_env[ray]'"
        ) from error
    started_here = not ray.is_initialized()
    if started_here:
        address = os.environ.get("RAY_ADDRESS")
        if address:
            ray.init(address=address, log_to_driver=False)
        else:  # workers import user learners (module:Class) from the driver's directory
            path = os.pathsep.join([os.getcwd(), *filter(None, [os.environ.get("PYTHONPATH")])])
            ray.init(
                num_cpus=max(workers, 1),
                include_dashboard=False,
                log_to_driver=False,
                runtime_env={"env_vars": {"PYTHONPATH": path}},
            )
    try:
        remote = ray.remote(num_cpus=1)(run)
        pending = {remote.remote(unit): unit for unit in units}
        while pending:
            done, _ = ray.wait(list(pending), num_returns=1)
            for reference in done:
                yield pending.pop(reference), ray.get(reference)
    finally:
        if started_here:
            ray.shutdown()


def run_units(
    backend: str, run: Callable[[U], Records], units: Sequence[U], workers: int
) -> Iterator[tuple[U, Records]]:
    """Dispatch to the named backend."""
    check_choice("backend", backend, BACKENDS)
    runner = run_local if backend == "local" else run_ray
    return runner(run, units, workers)
