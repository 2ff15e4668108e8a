"""Where the grid's units run, supervised: local worker processes (default) or Ray tasks.

Each unit runs in a worker process (never in the main process, which only writes files) and
streams its events back: a record per finished cell, and :class:`Guard` events around learner
code.  The supervisor here turns faults into failed cells instead of a stalled or dead grid:

* learner code (``fit``/``apply``) guarded for longer than ``timeout`` seconds: the worker is
  killed, the guarded cells fail with ``timed out after ...``, the unit's other cells rerun;
  a teacher's call (``begin``/``correct``) likewise, failing every cell of its unit;
* a worker that dies (a segfault in native code, ``os._exit``) while guarded: the guarded
  cells fail with the exit code or signal, the rest rerun; dying elsewhere (collecting
  corrections, executing a plan) reruns the unit once, then its remaining cells fail;
* the main process killed (even by SIGKILL): its workers die with it (Linux
  ``PR_SET_PDEATHSIG``, elsewhere a thread polling the parent's PID within a second);
* a lost Ray node: like a dead worker (its units rerun on the other nodes, guarded cells fail).

Workers never write files: records and newly collected correction matrices come back as
events and this (driver) process saves them, so workers may run on other machines.

Records are yielded one cell at a time, as soon as they arrive, so the caller saves every
finished cell of a unit whatever happens to the rest of it.
"""

from __future__ import annotations

import ctypes
import multiprocessing
import os
import signal
import socket
import sys
import threading
import time
import traceback
from collections import deque
from collections.abc import Iterator, Sequence
from dataclasses import dataclass, field, replace
from multiprocessing.connection import Connection, wait
from typing import Any

from tooltransfer_env.benchmarks.grid import worker_cache
from tooltransfer_env.benchmarks.grid.pipeline import (
    Collected,
    Guard,
    UnitJob,
    failed_records,
    run_unit,
)
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.validation import check_choice

BACKENDS = ("local", "ray")
"""Execution backends of the benchmark grid."""
DEFAULT_TIMEOUT = 120.0
"""Seconds one call of a learner's ``fit``/``apply`` or a teacher's ``begin``/``correct`` may
take before its cells fail."""
UNIT_ATTEMPTS = 2
RAY_CONNECT_TIMEOUT = 10.0
"""Seconds to wait for the cluster at ``RAY_ADDRESS`` to accept a connection."""
"""A unit whose worker dies outside learner code runs at most this often."""

Records = list[CellRecord]
_PR_SET_PDEATHSIG = 1
_PARENT_POLL_S = 1.0


@dataclass(frozen=True)
class _Done:
    """The unit finished."""


@dataclass(frozen=True)
class _Raised:
    """The unit's own pipeline raised (not a learner: those give failed records)."""

    error: str


def _events(job: UnitJob) -> Iterator[Any]:
    """A unit's events, ended by :class:`_Done` or :class:`_Raised` (never an exception)."""
    try:
        yield from run_unit(job)
        yield _Done()
    except Exception:
        yield _Raised(traceback.format_exc(limit=5))


def _die_with_parent(parent_pid: int) -> None:
    """Make this worker die when the main process does, even if that one is SIGKILLed."""
    if sys.platform.startswith("linux"):
        try:
            ctypes.CDLL(None, use_errno=True).prctl(_PR_SET_PDEATHSIG, signal.SIGKILL)
        except (OSError, AttributeError):
            pass

    def watch() -> None:  # the portable fallback; also covers a parent gone before prctl
        while os.getppid() == parent_pid:
            time.sleep(_PARENT_POLL_S)
        os._exit(1)

    threading.Thread(target=watch, name="parent-watch", daemon=True).start()


def _worker(connection: Connection, parent_pid: int) -> None:
    """A local worker process: run each unit received, stream its events back."""
    _die_with_parent(parent_pid)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the main process's to handle
    while True:
        try:
            job = connection.recv()
        except (EOFError, OSError):
            return
        if job is None:
            return
        for event in _events(job):
            connection.send(event)


def _exit_reason(exitcode: int | None) -> str:
    if exitcode is not None and exitcode < 0:
        try:
            return f"the worker process was killed by {signal.Signals(-exitcode).name}"
        except ValueError:
            return f"the worker process was killed by signal {-exitcode}"
    return f"the worker process died (exit code {exitcode})"


@dataclass
class _Attempt:
    """One try at running a unit on a worker."""

    job: UnitJob
    handle: Any
    guard: Guard | None = None
    guard_since: float = 0.0
    saved: set[str] = field(default_factory=set)


class _LocalWorkers:
    """Spawned worker processes, reused across units; a lost one is replaced."""

    def __init__(self) -> None:
        # spawn: workers start clean (no inherited MuJoCo/OpenGL state or threads).
        self._context = multiprocessing.get_context("spawn")
        self._idle: list[tuple[Any, Connection]] = []
        self._all: list[Any] = []

    def start(self, job: UnitJob) -> tuple[Any, Connection]:
        while self._idle and not self._idle[-1][0].is_alive():  # died while idle
            process, _ = self._idle.pop()
            process.join()
            self._all.remove(process)
        if self._idle:
            process, connection = self._idle.pop()
        else:
            connection, child = self._context.Pipe()
            process = self._context.Process(
                target=_worker, args=(child, os.getpid()), name="tooltransfer-bench-worker"
            )
            process.start()
            child.close()
            self._all.append(process)
        connection.send(job)
        return process, connection

    def wait(self, attempts: Sequence[_Attempt], timeout: float | None) -> None:
        handles = [a.handle for a in attempts]
        wait([c for _, c in handles] + [p.sentinel for p, _ in handles], timeout)

    def poll(self, attempt: _Attempt) -> tuple[list[Any], str | None]:
        process, connection = attempt.handle
        events = []
        try:
            while connection.poll():
                events.append(connection.recv())
                if isinstance(events[-1], (_Done, _Raised)):
                    self._idle.append((process, connection))
                    return events, None
        except (EOFError, OSError):
            pass
        if process.is_alive():
            return events, None
        process.join()
        self._all.remove(process)
        return events, _exit_reason(process.exitcode)

    def kill(self, attempt: _Attempt) -> None:
        process, connection = attempt.handle
        process.kill()
        process.join()
        connection.close()
        self._all.remove(process)

    def close(self, interrupted: bool) -> None:
        for _, connection in [] if interrupted else self._idle:
            try:
                connection.send(None)  # a clean exit after the last unit
            except OSError:
                pass
        for process in self._all:
            process.join(timeout=0 if interrupted else 2)
            if process.is_alive():
                process.kill()
                process.join()


class _RayTasks:
    """Units as Ray generator tasks: on the cluster at ``$RAY_ADDRESS``, else a local instance.

    Attached to a cluster (``ray start --head`` on one machine, ``ray start --address=HEAD``
    on the others), units run on any node; each node needs the same install of this package
    (and of any module given with ``--import`` or as ``module:Class``).  Workers send records
    and correction matrices back, and only this driver writes files.  ``workers=None``: as
    many units at once as the cluster (or this machine) has CPUs.
    """

    def __init__(self, workers: int | None) -> None:
        try:
            import ray
        except ImportError as error:
            raise ValueError(
                "the ray backend needs Ray: pip install 'tooltransfer_env[ray]'"
            ) from error
        self._ray = ray
        self._started_here = not ray.is_initialized()
        if self._started_here:
            address = os.environ.get("RAY_ADDRESS")
            if address:
                check_ray_address(address)
                ray.init(address=address, log_to_driver=False)
            else:  # workers import user learners (module:Class) from the driver's directory
                path = [os.getcwd(), *filter(None, [os.environ.get("PYTHONPATH")])]
                ray.init(
                    num_cpus=workers or os.cpu_count() or 1,
                    include_dashboard=False,
                    log_to_driver=False,
                    runtime_env={"env_vars": {"PYTHONPATH": os.pathsep.join(path)}},
                )
        self.slots = workers or max(1, int(ray.cluster_resources().get("CPU", 1)))
        # No retries: a crash is reported as failed cells, like on the local backend.
        self._remote = ray.remote(num_cpus=1, max_retries=0)(_events)

    def start(self, job: UnitJob) -> Any:
        return self._remote.remote(job)

    def wait(self, attempts: Sequence[_Attempt], timeout: float | None) -> None:
        self._ray.wait([a.handle for a in attempts], num_returns=1, timeout=timeout)

    def poll(self, attempt: _Attempt) -> tuple[list[Any], str | None]:
        events = []
        while self._ray.wait([attempt.handle], timeout=0)[0]:
            try:
                events.append(self._ray.get(next(attempt.handle)))
            except StopIteration:
                break
            except self._ray.exceptions.RayError as error:
                return events, f"the Ray worker was lost ({type(error).__name__})"
            if isinstance(events[-1], (_Done, _Raised)):
                break
        return events, None

    def kill(self, attempt: _Attempt) -> None:
        self._ray.cancel(attempt.handle, force=True)

    def close(self, interrupted: bool) -> None:
        if self._started_here:
            self._ray.shutdown()


def check_ray_address(address: str, timeout: float = RAY_CONNECT_TIMEOUT) -> None:
    """Refuse a ``RAY_ADDRESS`` nothing listens at, within ``timeout`` seconds.

    ``ray.init`` would otherwise retry for minutes before it gives up.  ``auto`` and
    ``local`` are Ray's own words and are left to it.

    Raises:
        ValueError: ``address`` is not ``HOST:PORT`` (or ``ray://HOST:PORT``), or no TCP
            connection to it opens; the message says what to check.
    """
    if address in ("auto", "local"):
        return
    host, colon, port = address.removeprefix("ray://").rpartition(":")
    if not colon or not host or not port.isdigit():
        raise ValueError(
            f"RAY_ADDRESS={address!r} is not HOST:PORT; set it to the address `ray start "
            "--head` printed (e.g. 10.0.0.5:6379), or unset it to start Ray on this machine"
        )
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=timeout).close()
    except OSError as error:
        raise ValueError(
            f"no Ray cluster answers at RAY_ADDRESS={address} ({error.strerror or error}); "
            "check that `ray start --head` runs on that machine and printed this address "
            "(default port 6379), that this machine can reach it (firewall, network), or unset "
            "RAY_ADDRESS to start Ray on this machine"
        ) from None


def _remaining(attempt: _Attempt) -> list[str]:
    """Keys of the attempt's cells neither skipped nor saved yet."""
    skip, saved = attempt.job.skip, attempt.saved
    return [c.key for c in attempt.job.unit.cells() if c.key not in skip and c.key not in saved]


def with_saved_corrections(job: UnitJob) -> UnitJob:
    """``job`` carrying the correction matrices the driver saved (workers read no files)."""
    saved = tuple(
        CorrectionMatrix.load(path) if path.exists() else None for path in job.corrections_paths
    )
    return replace(job, corrections=saved) if any(m is not None for m in saved) else job


def _take(queue: deque[UnitJob], finished: UnitJob | None) -> UnitJob:
    """The next job; after ``finished``, first one that shares its cached executions.

    A local worker that finishes a unit is the next one started, so it gets such a unit
    and finds those executions in its cache; the order changes no result.
    """
    if finished is not None:
        shared = worker_cache.sharing(finished.unit)
        for index, job in enumerate(queue):
            if worker_cache.sharing(job.unit) == shared:
                del queue[index]
                return job
    return queue.popleft()


def supervise(
    workers: _LocalWorkers | _RayTasks, jobs: Sequence[UnitJob], slots: int, timeout: float
) -> Iterator[Records]:
    """Run ``jobs`` on ``slots`` workers at once; yield records as cells finish or fail."""
    queue = deque(jobs)
    failures: dict[Any, int] = {}
    running: list[_Attempt] = []
    finished: UnitJob | None = None
    interrupted = True
    try:
        while queue or running:
            while queue and len(running) < slots:
                job = with_saved_corrections(_take(queue, finished))
                finished = None
                running.append(_Attempt(job, workers.start(job)))
            guarded = [a.guard_since + timeout for a in running if a.guard is not None]
            wait_s = max(0.0, min(guarded) - time.monotonic()) if guarded else None
            workers.wait(running, wait_s)
            for attempt in list(running):
                events, lost = workers.poll(attempt)
                for event in events:
                    if isinstance(event, Guard):
                        attempt.guard = event if event.keys else None
                        attempt.guard_since = time.monotonic()
                    elif isinstance(event, Collected):  # the driver writes every file
                        event.matrix.save(attempt.job.corrections_paths[event.index])
                    elif isinstance(event, CellRecord):
                        attempt.saved.add(event.key)
                        yield [event]
                    elif isinstance(event, _Raised):
                        reason = f"the unit's pipeline raised:\n{event.error}"
                        yield failed_records(attempt.job, _remaining(attempt), reason)
                if events and isinstance(events[-1], (_Done, _Raised)):
                    running.remove(attempt)
                    finished = attempt.job
                    continue
                if lost is None and attempt.guard is not None:
                    if time.monotonic() - attempt.guard_since > timeout:
                        workers.kill(attempt)
                        lost = f"timed out after {timeout:g} s (--timeout)"
                if lost is not None:
                    running.remove(attempt)
                    yield from _recover(attempt, lost, queue, failures)
        interrupted = False
    finally:
        for attempt in running:
            workers.kill(attempt)
        workers.close(interrupted)


def _recover(
    attempt: _Attempt, reason: str, queue: deque[UnitJob], failures: dict[Any, int]
) -> Iterator[Records]:
    """Fail what the lost worker was guarding (or retry the unit once); requeue the rest."""
    job = attempt.job
    if attempt.guard is not None:
        blamed = [key for key in attempt.guard.keys if key not in attempt.saved]
        yield failed_records(job, blamed, f"{reason} in {attempt.guard.what}")
        attempt.saved.update(blamed)
    else:
        failures[job.unit] = failures.get(job.unit, 0) + 1
        if failures[job.unit] >= UNIT_ATTEMPTS:
            message = f"{reason} outside learner code, {UNIT_ATTEMPTS} times; cell not run"
            yield failed_records(job, _remaining(attempt), message)
            return
    if _remaining(attempt):
        queue.appendleft(replace(job, skip=job.skip | frozenset(attempt.saved)))


def run_units(
    backend: str,
    jobs: Sequence[UnitJob],
    workers: int | None = None,
    timeout: float = DEFAULT_TIMEOUT,
) -> Iterator[Records]:
    """Run ``jobs`` on the named backend, ``workers`` at once; yield records as they come.

    ``workers=None``: this machine's CPU count (local), the cluster's CPUs (Ray).
    """
    check_choice("backend", backend, BACKENDS)
    if not jobs:
        return iter(())
    if backend == "local":
        return supervise(_LocalWorkers(), jobs, workers or os.cpu_count() or 1, timeout)
    tasks = _RayTasks(workers)
    return supervise(tasks, jobs, tasks.slots, timeout)
