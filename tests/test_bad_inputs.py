"""Bad input a new user brings: each gives a clear error or a correct result.

The grid's faults with real processes (hangs, dying workers, kills, two runs at once) are in
``test_grid_faults.py``.
"""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest
from cell_records import scored

import tooltransfer_env  # noqa: F401 - registers the ids
from tooltransfer_env.benchmarks.grid import cli as grid
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.benchmarks.grid.report import interval_table, markdown_report
from tooltransfer_env.benchmarks.grid.storage import ResultsDir, exclusive, read_cells
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.envs.tool_transfer import ToolTransferEnv

TESTS = Path(__file__).resolve().parent
ONE_UNIT = ["--protocol", "within", "--tasks", "hammer", "--sources", "hammer"]
ONE_UNIT += ["--replacements", "mug", "--workers", "1"]


def records_of(out: Path) -> dict[str, CellRecord]:
    records = read_cells(out)
    assert len(records) == len({r.key for r in records}), "a cell was saved twice"
    return {r.cell.learner: r for r in records}


# -- 1: a learner that returns no transform is a failed cell, never the upper bound ------------


def test_learner_without_a_transform_fails_and_only_ground_truth_is_the_upper_bound(
    tmp_path, monkeypatch
):
    monkeypatch.syspath_prepend(str(TESTS))
    learners = "grid_learners:ForgotReturn,grid_learners:NotATransform,grid_learners:NaNPoses"
    grid.run(grid.parse_args(["--out", str(tmp_path), *ONE_UNIT, "--learners", learners]))
    records = records_of(tmp_path)
    none = records["grid_learners:ForgotReturn"]
    assert none.status == "failed" and none.outcome is None
    assert "returned None instead of a transform" in none.error
    assert "forget to return" in none.error
    array = records["grid_learners:NotATransform"]
    assert array.status == "failed" and "returned a ndarray" in array.error
    nan = records["grid_learners:NaNPoses"]
    assert nan.status == "failed" and "returned NaN or inf" in nan.error
    assert "Failed cells (3)" in markdown_report(list(records.values()))
    table = interval_table(list(records.values()), "within")["mug"]
    assert {entry.mean for entry in table.values()} == {0.0}  # none of them is scored 1.0


# -- 2 (in process; the two-process run is in test_grid_faults.py) -------------------------------


def test_a_locked_results_directory_is_refused_naming_the_holder(tmp_path):
    with exclusive(tmp_path):
        assert (tmp_path / "run.lock").read_text().strip() == str(os.getpid())
        with pytest.raises(ValueError, match=rf"another .* run \(PID {os.getpid()}\) is writing"):
            grid.run(grid.parse_args(["--out", str(tmp_path), *ONE_UNIT, "--learners", "no-tf"]))
    assert not (tmp_path / "cells.jsonl").exists()
    with exclusive(tmp_path):  # released: the next run may write
        pass


# -- 3, 4, 10d: repeated, empty and invalid command-line entries ---------------------------------


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (["--seeds", "0,0"], "--seeds lists 0 more than once"),
        (["--learners", "no-tf,no-tf"], "--learners lists no-tf more than once"),
        (["--tasks", "hook,hook"], "--tasks lists hook more than once"),
        (["--replacements", "mug,mug"], "--replacements lists mug more than once"),
        (["--learners", ""], "--learners needs at least one learner; got none"),
        (["--learners", " , "], "--learners needs at least one learner"),
        (["--timeout", "0"], "--timeout: must be a number of seconds > 0; got '0'"),
        (["--timeout", "soon"], "--timeout: must be a number of seconds > 0"),
    ],
)
def test_repeated_or_empty_options_are_rejected(tmp_path, capsys, options, message):
    with pytest.raises(SystemExit):
        grid.parse_args(["--out", str(tmp_path / "out"), *options])
    assert message in capsys.readouterr().err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(
    ("seeds", "message"),
    [
        ("-1", r"--seeds must be integers >= 0 \(e.g. 0,1,2\); got -1"),
        ("0,00", "--seeds lists 0 more than once"),
    ],
)
def test_bad_seeds_fail_before_any_work(tmp_path, seeds, message):
    with pytest.raises(ValueError, match=message):
        grid.run(grid.parse_args(["--out", str(tmp_path / "out"), "--seeds", seeds]))
    assert not (tmp_path / "out").exists()


def test_help_states_the_default_timeout(capsys):
    with pytest.raises(SystemExit):
        grid.parse_args(["--help"])
    assert "(default: 120)" in " ".join(capsys.readouterr().out.split())


# -- 9, 11: unwritable and corrupt results files ------------------------------------------------


def test_unwritable_cells_file_is_refused_before_any_work(tmp_path):
    (tmp_path / "cells.jsonl").mkdir()  # root may write anything, but not into a directory
    with pytest.raises(ValueError, match=r"cannot write .*cells\.jsonl: .*another --out"):
        grid.run(grid.parse_args(["--out", str(tmp_path), *ONE_UNIT, "--learners", "no-tf"]))
    assert not list((tmp_path / "corrections").iterdir())  # nothing was collected


@pytest.mark.skipif(os.geteuid() == 0, reason="root writes read-only files")
def test_read_only_cells_file_is_refused_before_any_work(tmp_path):
    (tmp_path / "cells.jsonl").write_text("")
    (tmp_path / "cells.jsonl").chmod(0o444)
    with pytest.raises(ValueError, match="cannot write"):
        ResultsDir(tmp_path, {"a": 1})


def test_corrupt_config_names_the_file(tmp_path):
    (tmp_path / "config.json").write_text('{"protocol": "within",')
    with pytest.raises(ValueError, match=r"config\.json is corrupt \(invalid JSON at line 1"):
        ResultsDir(tmp_path, {"protocol": "within"})
    (tmp_path / "config.json").write_bytes(b'{"protocol": "\xff"}')
    with pytest.raises(ValueError, match=r"config\.json is corrupt \(invalid UTF-8"):
        ResultsDir(tmp_path, {"protocol": "within"})


GOOD_LINE = scored("hook/hammer/hook/mug/no-tf/0", 0.5).to_json().encode()


@pytest.mark.parametrize(
    ("line", "message"),
    [
        (GOOD_LINE.replace(b'"hook"', b'"\xff"', 1), "line 2 is not a cell record: invalid UTF-8"),
        (
            GOOD_LINE.replace(b'"performance": 0.5', b'"performance": "high"'),
            "line 2 .* performance must be a finite number",
        ),
        (
            GOOD_LINE.replace(b'"performance": 0.5', b'"performance": NaN'),
            "line 2 .* performance must be a finite number",
        ),
        (GOOD_LINE[:-1], "line 2 is not a cell record: invalid JSON"),
        (b'["b"]', "line 2 .* string 'key'"),
        (GOOD_LINE.replace(b'"steps": 100', b'"steps": 1.5'), "line 2 .* steps must be an integer"),
        (GOOD_LINE.replace(b'"status": "ok"', b'"status": "done"'), "line 2 .* status must be one"),
        (GOOD_LINE.replace(b'"score"', b'"scroe"'), "line 2 .* score is missing"),
        (GOOD_LINE.replace(b"{", b'{"colour": "red", ', 1), "line 2 .* unknown field.*colour"),
    ],
)
def test_bad_middle_line_of_cells_names_file_and_line(tmp_path, line, message):
    results = ResultsDir(tmp_path, {"a": 1})
    good = GOOD_LINE + b"\n"
    results.cells_path.write_bytes(good + line + b"\n" + good.replace(b"no-tf", b"linear"))
    with pytest.raises(ValueError, match=r"cells\.jsonl " + message):
        results.records()


# -- the report counts a cell once ---------------------------------------------------------------


def test_report_counts_each_cell_once_and_says_so():
    record = scored("hammer/hammer/hammer/mug/no-tf/0", 0.25)
    other = scored("hammer/hammer/hammer/mug/no-tf/1", 0.75)
    records = [record, other, scored(record.key, 1.0), other]
    entry = interval_table(records, "within")["mug"]["no-tf"]
    assert (entry.mean, entry.n) == (0.5, 2)
    report = markdown_report(records)
    assert "**2 duplicate record(s) ignored**" in report
    assert "| mug (n=2) | 0.500" in report
    assert "duplicate" not in markdown_report([record, other])


# -- 10c: a .npy file given as a correction matrix ------------------------------------------------


def test_npy_file_as_correction_matrix_says_what_it_is(tmp_path):
    np.save(tmp_path / "poses.npy", np.zeros((4, 7)))
    with pytest.raises(ValueError, match=r"holds one array of shape \(4, 7\) \(a \.npy file\)"):
        CorrectionMatrix.load(tmp_path / "poses.npy")


# -- 5, 10b, 13: environment arguments ------------------------------------------------------------


@pytest.mark.parametrize(
    ("arguments", "message"),
    [
        ({"randomize": "no"}, "randomize must be True or False; got 'no' (str)"),
        ({"randomize": 1}, "randomize must be True or False; got 1 (int)"),
        ({"frame_skip": 10**9}, "frame_skip must be an integer in [1, 1000]; got 1000000000"),
        ({"frame_skip": "10"}, "frame_skip must be an integer in [1, 1000]; got '10' (str)"),
        ({"frame_skip": True}, "got True (bool)"),
        ({"width": 64.5}, "width must be an integer in [1, "),
        ({"max_episode_steps": "5"}, "max_episode_steps must be an integer >= 1 or None"),
        ({"tool": None}, "tool must be a tool name (str); got None (NoneType); valid tools: "),
        ({"task": 3}, "task must be a task name (str) or a tasks.Task; got 3 (int)"),
    ],
)
def test_bad_env_arguments_say_what_was_given(arguments, message):
    with pytest.raises(ValueError) as error:
        ToolTransferEnv(**{"task": "hook", **arguments})
    assert message in str(error.value)


def test_task_tool_id_refuses_another_tool():
    with pytest.raises(ValueError) as error:
        gym.make("ToolTransfer/Sweep-Mug-v2", tool="hammer")
    assert str(error.value) == (
        "ToolTransfer/Sweep-Mug-v2 fixes the tool to 'mug'; got tool='hammer'. "
        "For another tool use ToolTransfer/Sweep-v2 with tool='hammer'"
    )
    env = gym.make("ToolTransfer/Sweep-Mug-v2", tool="mug")  # repeating the id's tool is fine
    assert env.spec.kwargs["tool"] == "mug"
    env.close()


def test_action_none_or_not_numbers_says_what_was_given():
    env = ToolTransferEnv("hook", control_mode="ee_pose")
    env.reset(seed=0)
    with pytest.raises(ValueError, match=r"action is None; step\(\) needs an array of shape"):
        env.step(None)
    with pytest.raises(ValueError, match=r"shape \(7,\) .*; got 'left' \(str\)"):
        env.step("left")
    env.close()


# -- 12: rendering without a display or MUJOCO_GL raises instead of killing the process -----------

_HEADLESS = textwrap.dedent(
    """
    import gymnasium as gym
    from gymnasium.utils.env_checker import check_env
    import tooltransfer_env
    from tooltransfer_env.envs.tool_transfer import RenderError, ToolTransferEnv

    cases = {
        "pixels": lambda: ToolTransferEnv("hook", obs_mode="pixels"),
        "rgb_array": lambda: ToolTransferEnv("hook", render_mode="rgb_array"),
        "human": lambda: ToolTransferEnv("hook", render_mode="human"),
        "check_env": lambda: check_env(gym.make("ToolTransfer/Hook-v2").unwrapped),
    }
    for name, make in cases.items():
        try:
            make()
            print(name, "no error")
        except RenderError as error:
            print(name, "RenderError:", error)
    print("process alive")
    """
)


def test_rendering_without_display_or_mujoco_gl_raises_with_the_fix():
    environment = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY")}
    environment.pop("WAYLAND_DISPLAY", None)
    done = subprocess.run(
        [sys.executable, "-c", _HEADLESS], env=environment, capture_output=True, text=True
    )
    assert done.returncode == 0, done.stderr
    lines = dict(line.split(" ", 1) for line in done.stdout.splitlines())
    assert lines.pop("process") == "alive"
    for name, text in lines.items():
        assert text.startswith("RenderError:"), (name, text)
        assert "set MUJOCO_GL=egl" in text and "rgb_array" in text, (name, text)
    assert "MUJOCO_GL is not set and there is no display" in lines["pixels"]
    assert "render_mode='human' opens a MuJoCo viewer window" in lines["human"]
    assert "render_mode='human'" in lines["check_env"]  # its default render check tries human
