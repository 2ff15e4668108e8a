"""The benchmark grid: cells, storage, resume after SIGKILL, user learners, Ray, bad input."""

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from cell_records import scored

from tooltransfer_env import geometry as geo
from tooltransfer_env import tools
from tooltransfer_env.benchmarks.grid import cli as grid
from tooltransfer_env.benchmarks.grid.cells import make_units
from tooltransfer_env.benchmarks.grid.pipeline import tooltip_error
from tooltransfer_env.benchmarks.grid.report import markdown_report
from tooltransfer_env.benchmarks.grid.storage import ResultsDir, read_cells
from tooltransfer_env.skills.plan import Plan
from tooltransfer_env.tools.ground_truth import true_transform

TESTS = Path(__file__).resolve().parent
SMALL = ["--tasks", "hammer,hook", "--sources", "hammer", "--replacements", "mug"]


def run_grid(out: Path, *options: str) -> list[dict]:
    grid.run(grid.parse_args(["--out", str(out), "--workers", "1", *SMALL, *options]))
    return [json.loads(line) for line in (out / "cells.jsonl").read_text().splitlines()]


def test_paper_grid_sizes():
    tasks, sources, replacements = ("hook", "sweep", "hammer"), ("a", "b", "c"), ("m", "s")
    for protocol, cells in (("within", 18), ("across", 36), ("all", 54)):
        units = make_units(protocol, tasks, sources, replacements, ("x",), (0,))
        assert len(units) == 18
        all_cells = [c for u in units for c in u.cells()]
        assert len(all_cells) == len({c.key for c in all_cells}) == cells


def test_grid_records_every_cell_and_writes_the_report(tmp_path):
    records = run_grid(tmp_path, "--protocol", "all", "--learners", "no-tf,best-fit,ground-truth")
    assert len(records) == 2 * 2 * 3  # 2 correction tasks × 2 demo tasks × 3 learners
    by_key = {r["key"]: r for r in records}
    assert len(by_key) == len(records)
    for record in records:
        assert record["status"] == "ok"
        assert 0.0 <= record["performance"] <= 1.0
        assert record["transform_error_mm"] >= 0.0
        assert record["tooltip_error_max_mm"] >= record["tooltip_error_keyframes_mm"] >= 0.0
    truth = [r for r in records if r["learner"] == "ground-truth"]
    assert all(r["transform_error_mm"] < 1e-6 for r in truth)
    assert all(r["tooltip_error_max_mm"] < 1e-6 for r in truth)
    assert all(r["performance"] >= 0.85 for r in truth)
    untransformed = [r for r in records if r["learner"] == "no-tf"]
    assert max(r["performance"] for r in untransformed) < 0.5
    for name in ("report.md", "report.csv", "within_distribution.png", "transform_error.png"):
        assert (tmp_path / name).stat().st_size > 0
    assert "Fig. 10a" in (tmp_path / "report.md").read_text()
    assert len(list((tmp_path / "corrections").glob("*.npz"))) == 2
    # A rerun finds every cell finished and adds nothing.
    assert run_grid(tmp_path, "--protocol", "all", "--learners", "no-tf,best-fit,ground-truth") == (
        records
    )


def test_tooltip_error_tells_the_corrected_keyframes_from_the_rest_of_the_plan():
    """Eq. 4's world-frame t̂ from keyframes at one orientation is off where the plan turns."""
    source, replacement = (
        tools.get("hammer").tooltip_in_tcp("hook"),
        tools.get("mug").tooltip_in_tcp("hook"),
    )
    offset = true_transform("hook", "hammer", "mug")
    times = np.linspace(0.0, 4.0, 41)
    level = geo.quat_from_axis_angle([1.0, 0.0, 0.0], np.pi)
    turning = geo.multiply(geo.quat_from_axis_angle([0.0, 0.0, 1.0], np.minimum(times, 1.0)), level)
    poses = geo.make_pose(np.c_[0.4 + 0.02 * times, 0.1 * np.sin(times), 0.3 + 0 * times], turning)
    plan = Plan(times, poses, np.array([0.0, 2.0, 3.0]), ("free", "orientation", "orientation"))
    exact = geo.compose(poses, offset)
    assert tooltip_error(exact, plan, source, replacement).max_mm < 1e-9
    at_corrected = geo.compose(poses[30], offset)  # t = 3 s, where the turn is done
    world = geo.make_pose(
        poses[:, :3] + (at_corrected[:3] - poses[30, :3]),
        geo.multiply(poses[:, 3:], geo.multiply(geo.conjugate(poses[30, 3:]), at_corrected[3:])),
    )
    error = tooltip_error(world, plan, source, replacement)
    assert error.keyframes_mm < 1e-6  # right at every constrained keyframe
    assert error.max_mm > 50.0 and error.max_at_s < 1.0  # wrong before the plan turned
    no_constraints = Plan(times, poses, np.array([0.0]), ("free",))
    assert tooltip_error(world, no_constraints, source, replacement).keyframes_mm is None


def test_user_learner_and_failing_learner(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))
    records = run_grid(
        tmp_path,
        "--protocol",
        "within",
        "--learners",
        "grid_learners:LastCorrection,grid_learners:Broken,grid_learners:BareTransform",
    )
    user = [r for r in records if r["learner"] == "grid_learners:LastCorrection"]
    broken = [r for r in records if r["learner"] == "grid_learners:Broken"]
    assert len(user) == len(broken) == 2
    assert all(r["status"] == "ok" for r in user)
    assert all(r["status"] == "failed" and "broken on purpose" in r["error"] for r in broken)
    assert "Failed cells (2)" in markdown_report(read_cells(tmp_path))
    bare = [r for r in records if r["learner"] == "grid_learners:BareTransform"]
    assert [r["status"] for r in bare] == ["ok", "ok"] and bare[0]["diagnostics"] == {}


@pytest.mark.slow
def test_context_taking_learners_are_fitted_per_demo_task_and_fail_cleanly(tmp_path, monkeypatch):
    """``fit(corrections, context)`` learners: one fit per demo task; failures end as cells."""
    monkeypatch.syspath_prepend(str(TESTS))
    learners = [
        "grid_learners:ContextTargetTask",
        "grid_learners:ContextBroken",
        "grid_learners:ContextNaN",
        "grid_learners:ContextNotATransform",
    ]
    records = run_grid(
        tmp_path, "--protocol", "all", "--tasks", "hammer,hook", "--learners", ",".join(learners)
    )
    assert len(records) == 2 * 2 * len(learners)
    by_learner = {name: [r for r in records if r["learner"] == name] for name in learners}
    for record in by_learner["grid_learners:ContextTargetTask"]:
        assert record["status"] == "ok"
        assert record["diagnostics"]["same_task"] == record["within"]
        assert record["diagnostics"]["contacts"] > 0  # both demonstrations touch their objects
    reasons = {
        "grid_learners:ContextBroken": "context learner broken on purpose",
        "grid_learners:ContextNaN": "NaN or inf",
        "grid_learners:ContextNotATransform": "not a transform",
    }
    for name, reason in reasons.items():
        assert all(r["status"] == "failed" and reason in r["error"] for r in by_learner[name])


def test_user_teacher_given_as_module_class_runs_and_is_named_in_the_report(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))
    teacher = "grid_teachers:ExactTeacher"
    options = ["--protocol", "within", "--tasks", "hammer", "--learners", "rigid-offset"]
    records = run_grid(tmp_path, *options, "--teacher", teacher)
    assert [r["status"] for r in records] == ["ok"] and records[0]["teacher"] == teacher
    assert records[0]["performance"] == 1.0  # exact corrections: the offset is learned exactly
    (path,) = (tmp_path / "corrections").glob("*.npz")
    from tooltransfer_env.corrections import CorrectionMatrix

    assert CorrectionMatrix.load(path).teacher["kind"] == "exact-test-teacher"
    assert f"`{teacher}`" in (tmp_path / "report.md").read_text()


def test_user_tool_registered_by_an_imported_module(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))
    monkeypatch.setenv("TOOLTRANSFER_CACHE", str(tmp_path / "cache"))
    options = [
        "--import",
        "grid_tools",
        "--tasks",
        "hammer",
        "--sources",
        "hammer",
        "--replacements",
        "grid-paddle",
        "--learners",
        "no-tf,ground-truth",
        "--protocol",
        "within",
        "--out",
        str(tmp_path / "out"),
        "--workers",
        "1",
    ]
    grid.run(grid.parse_args(options))
    records = [json.loads(x) for x in (tmp_path / "out" / "cells.jsonl").read_text().splitlines()]
    assert {r["replacement_tool"] for r in records} == {"grid-paddle"}
    assert all(r["status"] == "ok" for r in records)
    with pytest.raises(ValueError, match="cannot import module 'no_such_tools'"):
        grid.run(grid.parse_args(["--import", "no_such_tools", "--out", str(tmp_path / "x")]))


@pytest.mark.slow
def test_sigkill_midway_then_rerun_has_every_cell_once(tmp_path):
    command = [
        sys.executable,
        "-m",
        "tooltransfer_env.benchmarks.grid.cli",
        "--out",
        str(tmp_path),
        "--workers",
        "1",
        "--protocol",
        "all",
        "--learners",
        "no-tf,rigid-offset",
        "--tasks",
        "hammer,hook,sweep",
        "--sources",
        "hammer",
        "--replacements",
        "mug",
    ]
    cells = tmp_path / "cells.jsonl"
    process = subprocess.Popen(command, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 900  # a guard against a hang, not a speed limit (busy 2-core CI)
    while time.time() < deadline and (not cells.exists() or cells.stat().st_size == 0):
        time.sleep(0.2)
    os.kill(process.pid, signal.SIGKILL)
    process.wait()
    partial = cells.read_text().splitlines()
    assert 0 < len(partial) < 18, "the kill should land midway"
    subprocess.run(command, check=True, capture_output=True)
    keys = [json.loads(line)["key"] for line in cells.read_text().splitlines()]
    assert len(keys) == len(set(keys)) == 18  # 3 correction tasks × 3 demo tasks × 2 learners


def test_cut_last_line_is_repaired(tmp_path):
    results = ResultsDir(tmp_path, {"a": 1})
    x, y = scored("hook/hammer/hook/mug/no-tf/0", 0.5), scored("hook/hammer/hook/mug/no-tf/1", 1)
    results.append([x, y])
    with open(results.cells_path, "a") as handle:
        handle.write('{"key": "z", "trunc')
    assert ResultsDir(tmp_path, {"a": 1}).finished_keys() == {x.key, y.key}
    assert results.cells_path.read_text().endswith("\n")


@pytest.mark.xdist_group("ray")
@pytest.mark.slow
def test_ray_backend_equals_local_backend(tmp_path):
    pytest.importorskip("ray")
    options = ["--protocol", "within", "--learners", "no-tf,best-fit,rigid-offset"]
    local = run_grid(tmp_path / "local", *options)
    grid.run(
        grid.parse_args(
            ["--out", str(tmp_path / "ray"), "--workers", "2", "--backend", "ray", *SMALL, *options]
        )
    )
    remote = [json.loads(x) for x in (tmp_path / "ray" / "cells.jsonl").read_text().splitlines()]

    def comparable(records):
        keep = ("key", "status", "score", "performance", "success", "transform_error_mm")
        return sorted(({k: r[k] for k in keep} for r in records), key=lambda r: r["key"])

    assert comparable(remote) == comparable(local)


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--learners", "no-tf,magic"], "valid learners"),
        (["--learners", "nosuchmodule:Learner"], "cannot import"),
        (["--tasks", "juggle"], "valid tasks"),
        (["--replacements", "spoon"], "valid tools"),
        (["--seeds", "zero"], "integers"),
    ],
)
def test_bad_options_fail_before_any_work(tmp_path, options, message):
    with pytest.raises(ValueError, match=message):
        grid.run(grid.parse_args(["--out", str(tmp_path / "out"), *options]))
    assert not (tmp_path / "out").exists()


def test_unwritable_and_foreign_results_directories(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a directory")
    with pytest.raises(ValueError, match="cannot create results directory"):
        grid.run(grid.parse_args(["--out", str(blocker / "out"), *SMALL]))
    ResultsDir(tmp_path / "old", {"protocol": "within"})
    with pytest.raises(ValueError, match="different configuration"):
        grid.run(grid.parse_args(["--out", str(tmp_path / "old"), *SMALL]))
    assert not (tmp_path / "old" / "cells.jsonl").exists()


@pytest.mark.slow
def test_videos_record_the_first_cells_of_each_learner(tmp_path, monkeypatch):
    import imageio.v3 as iio

    monkeypatch.syspath_prepend(str(TESTS))
    learners = "no-tf,grid_learners:LastCorrection"
    records = run_grid(tmp_path, "--protocol", "within", "--learners", learners, "--videos", "1")
    videos = sorted((tmp_path / "videos").rglob("*.mp4"))
    # One per learner (a module:Class name becomes a safe folder name), named by its cell.
    assert {path.parent.name for path in videos} == {"no-tf", "grid_learners_LastCorrection"}
    recorded = [r for r in records if "video" in r]
    assert sorted(Path(r["video"]) for r in recorded) == videos
    for record in recorded:
        frames = iio.imread(record["video"])
        assert frames.shape[1:] == (240, 320, 3) and frames.std() > 0
        assert frames.shape[0] > 25  # 25 frames per simulated second; executions last longer
    assert all("video" not in r for r in records if r not in recorded)
