"""Independent simulations of one slow test spread over the machine's two cores.

A pytest worker (pytest-xdist, one per CPU) runs one test at a time; a test made of many
independent executions (the 18 within-task cells, 15 own-tool demonstrations) gives them to
a pool instead, so that it does not keep one core busy alone at the end of a run.  Workers
are spawned, not forked: a fork would copy the test process's MuJoCo, EGL and thread state."""

from __future__ import annotations

import multiprocessing
from collections.abc import Callable, Iterable
from concurrent.futures import ProcessPoolExecutor
from typing import Any, TypeVar

WORKERS = 2
"""The cores of the machine the suite's time is measured on (README: 2-core CI)."""

R = TypeVar("R")


def parallel_map(function: Callable[..., R], *arguments: Iterable[Any]) -> list[R]:
    """``[function(*a) for a in zip(*arguments)]``, computed in ``WORKERS`` processes, in order.

    ``function`` must be importable by name: a module-level function of the package or of a
    test module (spawned workers import it).
    """
    context = multiprocessing.get_context("spawn")
    with ProcessPoolExecutor(WORKERS, mp_context=context) as pool:
        return list(pool.map(function, *arguments))
