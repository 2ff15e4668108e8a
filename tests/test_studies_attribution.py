"""The attribution study counts, per task, the learner cells that reached 85 % and who did it."""

import json

import pytest
from cell_records import scored, write_cells

from tooltransfer_env.benchmarks.studies import attribution


def _record(task, learner, performance, share, success):
    key = f"{task}/hammer/{task}/mug/{learner}/0"
    return scored(key, performance, tool_contact_share=share, success=success)


def test_only_learner_cells_at_85_percent_count_and_the_tool_and_success_are_told_apart():
    records = [
        _record("hammer", "best-fit", 1.0, 0.9, True),
        _record("hammer", "linear", 1.0, 0.9, False),  # the tool, but not its working face
        _record("hammer", "rigid-offset", 1.0, 0.2, False),  # mostly the robot
        _record("hammer", "no-tf", 0.2, 0.9, False),  # below 85 %: not counted
        _record("hammer", "ground-truth", 1.0, 1.0, True),  # the upper bound: left out
        _record("hook", "best-fit", 0.9, None, False),  # no contact recorded
    ]
    lines = attribution.table(records).splitlines()
    assert lines[2] == "| hammer | 3 | 2 | 1 |"
    assert lines[3] == "| hook | 1 | 0 | 0 |"


def test_a_directory_without_records_is_an_error(tmp_path, capsys):
    with pytest.raises(SystemExit):
        attribution.main([str(tmp_path)])
    assert "holds no run (config.json is missing)" in capsys.readouterr().err


def test_the_page_opens_with_the_runs_command_versions_and_commit(tmp_path, capsys):
    write_cells(tmp_path, [_record("hammer", "best-fit", 1.0, 0.9, True)])
    config = {"command": "tooltransfer-bench --seeds 0", "versions": {"mujoco": "9.9"}}
    (tmp_path / "config.json").write_text(json.dumps({**config, "commit": "abc123"}))
    attribution.main([str(tmp_path)])
    out = capsys.readouterr().out.splitlines()
    assert out[0] == (
        "Command: `tooltransfer-bench --seeds 0`, then "
        f"`python -m tooltransfer_env.benchmarks.studies.attribution {tmp_path}`"
    )
    assert out[2] == "Computed with mujoco 9.9; commit `abc123`."
    assert "| hammer | 1 | 1 | 1 |" in out
