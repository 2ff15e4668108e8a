"""A real two-node Ray cluster on this machine, started with the ``ray`` CLI (for tests).

The head (``ray start --head``) and a worker node (``ray start --address=HEAD``) are separate
``--block`` processes, each in its own process group, as on two machines.  They listen on two
loopback addresses (127.0.0.2 and 127.0.0.3: Ray replaces 127.0.0.1 itself with the machine's
network address, and all traffic here must stay on loopback).  The head has no CPUs, so every
task runs on the worker node.  Both process groups are killed on exit.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from collections.abc import Iterator
from pathlib import Path

HEAD_IP, WORKER_IP = "127.0.0.2", "127.0.0.3"
READY = "block forever"
"""What ``ray start --block`` prints once its node is up."""
ATTEMPTS = 3
START_LIMIT_S = 300.0
"""A guard against a hang (a busy 2-core machine takes ~40 s per node), not a speed limit."""


def _free_port(host: str) -> int:
    with socket.socket() as probe:
        probe.bind((host, 0))
        return probe.getsockname()[1]


def _ray(*arguments: str, log: Path) -> subprocess.Popen:
    ray = Path(sys.executable).with_name("ray")
    environment = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    environment.pop("RAY_ADDRESS", None)
    with open(log, "w") as handle:
        return subprocess.Popen(
            [str(ray), "start", *arguments, "--block", "--disable-usage-stats"],
            stdout=handle,
            stderr=subprocess.STDOUT,
            env=environment,
            start_new_session=True,  # its own process group, killed as a whole
        )


def _start(*arguments: str, log: Path) -> subprocess.Popen:
    """A node's ``ray start`` process once its node is up.

    Tried up to ``ATTEMPTS`` times: Ray gives a raylet a fixed 30 s to register, which a
    loaded 2-core machine can miss.
    """
    for _ in range(ATTEMPTS):
        process = _ray(*arguments, log=log)
        deadline = time.monotonic() + START_LIMIT_S
        while time.monotonic() < deadline and process.poll() is None:
            if READY in log.read_text():
                return process
            time.sleep(0.5)
        _kill(process)
    raise RuntimeError(f"ray start did not come up; its log:\n{log.read_text()[-3000:]}")


def _kill(process: subprocess.Popen) -> None:
    with contextlib.suppress(ProcessLookupError):
        os.killpg(process.pid, signal.SIGKILL)
    process.wait()


@contextlib.contextmanager
def ray_cluster(worker_cpus: int = 1) -> Iterator[str]:
    """A head and a worker node with ``worker_cpus`` CPUs; yields the ``RAY_ADDRESS``."""
    # Short: Ray's unix sockets live under it (at most 107 characters a path).
    root = Path(tempfile.mkdtemp(prefix="ttray", dir="/tmp"))
    address = f"{HEAD_IP}:{_free_port(HEAD_IP)}"
    processes = []
    try:
        head = _start(
            "--head",
            f"--node-ip-address={HEAD_IP}",
            f"--port={address.rsplit(':', 1)[1]}",
            "--num-cpus=0",
            "--include-dashboard=false",
            f"--temp-dir={root / 'head'}",
            log=root / "head.log",
        )
        processes.append(head)
        worker = _start(
            f"--address={address}",
            f"--node-ip-address={WORKER_IP}",
            f"--num-cpus={worker_cpus}",
            f"--temp-dir={root / 'worker'}",
            log=root / "worker.log",
        )
        processes.append(worker)
        yield address
    finally:
        for process in reversed(processes):
            _kill(process)
        shutil.rmtree(root, ignore_errors=True)
