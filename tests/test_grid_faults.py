"""The grid under faults, with real processes: the real ``tooltransfer-bench`` on grids of one
to four units, with learners that hang, kill their worker or wait for the test, and a main
process that is interrupted, SIGKILLed or started twice.

In every case each cell is saved exactly once, the run finishes (or a rerun does), and no
process of the run outlives it by more than 5 s.  Each run's processes carry a marker in their
environment, so the test finds every one of them (workers included) in ``/proc``.
"""

import json
import os
import signal
import subprocess
import sys
import time
import uuid
from pathlib import Path

import pytest
from grid_learners import GATE, admit

TESTS = Path(__file__).resolve().parent
GRID = ["--protocol", "within", "--tasks", "hammer", "--sources", "hammer"]
MARKER = "TOOLTRANSFER_FAULT_TEST"

pytestmark = pytest.mark.skipif(not Path("/proc/self/environ").exists(), reason="needs /proc")


def bench(out: Path, *options: str) -> tuple[subprocess.Popen, str]:
    """Start ``tooltransfer-bench``; return the process and its marker."""
    marker = uuid.uuid4().hex
    path = os.pathsep.join(filter(None, [str(TESTS), os.environ.get("PYTHONPATH")]))
    environment = {**os.environ, MARKER: marker, "PYTHONPATH": path, GATE: str(out / "gate")}
    command = [sys.executable, "-m", "tooltransfer_env.benchmarks.grid.cli", "--out", str(out)]
    process = subprocess.Popen(
        [*command, *GRID, *options],
        env=environment,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
        # Ctrl-C as in a terminal, even when the suite itself was started in the background
        # (a background job of a non-interactive shell inherits SIGINT ignored).
        preexec_fn=_default_sigint,
    )
    return process, marker


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def processes_with(marker: str) -> list[int]:
    """PIDs of the live processes whose environment carries ``marker``."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                environ = (entry / "environ").read_bytes()
                state = (entry / "stat").read_text().rsplit(")", 1)[1].split()[0]
            except OSError:
                continue
            if f"{MARKER}={marker}".encode() in environ.split(b"\0") and state != "Z":
                found.append(int(entry.name))
    return found


def assert_all_gone(marker: str, within: float = 5.0) -> None:
    deadline = time.monotonic() + within
    while processes_with(marker) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not processes_with(marker), f"processes outlived the run by > {within} s"


def wait_for_cells(out: Path, count: int, process: subprocess.Popen, limit: float = 600) -> None:
    cells = out / "cells.jsonl"
    deadline = time.monotonic() + limit
    while time.monotonic() < deadline and process.poll() is None:
        if cells.exists() and len(cells.read_bytes().splitlines()) >= count:
            return
        time.sleep(0.1)
    raise AssertionError(f"fewer than {count} cells saved; stderr: {process.communicate()[1]}")


def saved(out: Path) -> dict[str, dict]:
    records = [json.loads(line) for line in (out / "cells.jsonl").read_text().splitlines()]
    keys = [r["key"] for r in records]
    assert len(keys) == len(set(keys)), "a cell was saved twice"
    return {r["learner"]: r for r in records}


@pytest.mark.slow
def test_hung_and_dying_learners_fail_their_own_cells_only(tmp_path):
    learners = "no-tf,grid_learners:Hangs,grid_learners:KillsWorker,ground-truth"
    options = ["--replacements", "mug", "--learners", learners, "--workers", "1", "--timeout", "10"]
    process, marker = bench(tmp_path, *options)
    _, stderr = process.communicate(timeout=900)
    assert process.returncode == 0, stderr
    assert_all_gone(marker)
    records = saved(tmp_path)
    assert set(records) == {"no-tf", "grid_learners:Hangs", "grid_learners:KillsWorker"} | {
        "ground-truth"
    }
    hung, died = records["grid_learners:Hangs"], records["grid_learners:KillsWorker"]
    assert hung["status"] == died["status"] == "failed"
    assert hung["error"] == "timed out after 10 s (--timeout) in fit() of learner " + (
        "'grid_learners:Hangs'"
    )
    assert died["error"] == (
        "the worker process died (exit code 3) in fit() of learner 'grid_learners:KillsWorker'"
    )
    assert records["no-tf"]["status"] == records["ground-truth"]["status"] == "ok"
    assert records["ground-truth"]["performance"] >= 0.85
    assert "Failed cells (2)" in (tmp_path / "report.md").read_text()
    assert "Traceback" not in stderr


@pytest.mark.slow
def test_interrupt_then_sigkill_then_rerun_saves_every_cell_once(tmp_path):
    # Four units, one at a time: a unit's cells are saved together once its learners are fitted,
    # and the gated one returns only when admitted, so at every interruption below units are
    # still to run, a worker waiting in learner code.
    options = ["--replacements", "mug,scrub-brush", "--sources", "hammer,spatula"]
    options += ["--workers", "1", "--learners", "no-tf,grid_learners:Gated,rigid-offset"]
    # Ctrl-C after the first unit: a one-line summary (within 30 s even on 2 busy cores: a
    # worker may be starting), no traceback, no workers left.
    admit(tmp_path / "gate", 1)
    process, marker = bench(tmp_path, *options)
    wait_for_cells(tmp_path, 1, process)
    process.send_signal(signal.SIGINT)
    _, stderr = process.communicate(timeout=30)
    assert process.returncode == 130
    assert "Traceback" not in stderr and "KeyboardInterrupt" not in stderr
    summary = stderr.strip().splitlines()[-1]
    assert summary.startswith("tooltransfer-bench: interrupted: ")
    assert "cell(s) saved by this run" in summary and "rerun the same command" in summary
    assert_all_gone(marker)
    first = saved(tmp_path)
    assert 0 < len(first) < 12
    # SIGKILL of the main process: the workers die with it; the stale lock blocks nothing.
    admit(tmp_path / "gate", 1)
    process, marker = bench(tmp_path, *options)
    wait_for_cells(tmp_path, len(first) + 1, process)
    # Kill while a worker is busy (between units the supervisor may have none running).
    deadline = time.monotonic() + 120
    while len(processes_with(marker)) < 2 and process.poll() is None:
        assert time.monotonic() < deadline, "no worker process came up to be orphaned"
        time.sleep(0.05)
    assert process.poll() is None, "the run finished before it could be killed"
    process.kill()
    process.wait()
    assert_all_gone(marker)
    # The rerun finishes the grid: every cell once.
    admit(tmp_path / "gate", 4)
    process, marker = bench(tmp_path, *options)
    _, stderr = process.communicate(timeout=900)
    assert process.returncode == 0, stderr
    assert_all_gone(marker)
    records = [json.loads(x) for x in (tmp_path / "cells.jsonl").read_text().splitlines()]
    keys = [r["key"] for r in records]
    assert len(keys) == len(set(keys)) == 12  # 4 units × 3 learners
    assert all(r["status"] == "ok" for r in records)


@pytest.mark.slow
def test_second_run_into_the_same_out_is_refused_naming_the_first(tmp_path):
    options = ["--replacements", "mug", "--learners", "grid_learners:Gated", "--workers", "1"]
    (tmp_path / "gate").mkdir()
    first, first_marker = bench(tmp_path, *options)  # waits in the gated fit until admitted
    lock = tmp_path / "run.lock"
    deadline = time.monotonic() + 300
    while time.monotonic() < deadline and not (lock.exists() and lock.read_text().strip()):
        time.sleep(0.05)
    second, second_marker = bench(tmp_path, *options)
    _, stderr = second.communicate(timeout=300)
    assert second.returncode == 1
    assert stderr.strip() == (
        f"tooltransfer-bench: error: another tooltransfer-bench run (PID {first.pid}) is "
        f"writing into {tmp_path}; wait for it to finish or use another --out directory"
    )
    assert_all_gone(second_marker)
    admit(tmp_path / "gate", 1)
    _, stderr = first.communicate(timeout=900)
    assert first.returncode == 0, stderr
    assert_all_gone(first_marker)
    assert len(saved(tmp_path)) == 1
