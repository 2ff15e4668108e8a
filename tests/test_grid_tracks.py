"""The multi-task protocol and the trial-and-error track, run on the real grid."""

import shutil
from pathlib import Path

import pytest

from tooltransfer_env.benchmarks.grid import cli as grid
from tooltransfer_env.benchmarks.grid.cells import make_units
from tooltransfer_env.benchmarks.grid.storage import read_cells
from tooltransfer_env.learners.sandbox import practice_seeds

TESTS = Path(__file__).parent
ONE_PAIR = ["--sources", "spatula", "--replacements", "mug", "--seeds", "0", "--workers", "2"]


def _run(out: Path, *options: str) -> list:
    grid.run(grid.parse_args(["--out", str(out), *ONE_PAIR, *options]))
    return read_cells(out)


def test_the_multi_task_protocol_leaves_one_task_out_per_cell():
    units = make_units("multi-task", ("hook", "sweep", "hammer"), ("a",), ("m",), ("x",), (0,))
    assert [(u.correction_task, u.demo_tasks) for u in units] == [
        ("sweep+hammer", ("hook",)),
        ("hook+hammer", ("sweep",)),
        ("hook+sweep", ("hammer",)),
    ]
    assert units[0].matrix_files == ("sweep_a_m_seed0.npz", "hammer_a_m_seed0.npz")
    with pytest.raises(ValueError, match="two tasks and transfers to a third"):
        make_units("multi-task", ("hook", "sweep"), ("a",), ("m",), ("x",), (0,))


@pytest.mark.slow
def test_multi_task_and_trial_cells_run_score_and_get_tables_of_their_own(tmp_path):
    """Multi-task cells fit on both matrices; trial cells practise B times; neither enters
    the paper's tables."""
    multi = tmp_path / "multi"
    learners = "rigid-offset,part-matching,ground-truth"
    records = _run(multi, "--protocol", "multi-task", "--learners", learners)
    assert len(records) == 3 * 3 and all(r.ok for r in records)
    assert {r.cell.correction_task for r in records} == {
        "sweep+hammer",
        "hook+hammer",
        "hook+sweep",
    }
    assert all(r.cell.demo_task not in r.cell.correction_task for r in records)
    assert all(r.setup.corrections_total > 8 for r in records)  # both matrices' rows
    assert all(r.outcome.performance == 1.0 for r in records if r.cell.learner == "ground-truth")
    saved = sorted(path.name for path in (multi / "corrections").iterdir())
    assert saved == [f"{t}_spatula_mug_seed0.npz" for t in ("hammer", "hook", "sweep")]
    report = (multi / "report.md").read_text()
    assert "## Multi-task: corrections on two tasks" in report
    assert "Fig. 10b" not in report  # multi-task cells are not across-task cells

    trials = tmp_path / "trials"
    shutil.copytree(multi / "corrections", trials / "corrections")  # the same matrices
    records = _run(
        trials,
        "--protocol", "across", "--tasks", "hook,hammer",
        "--learners", "part-matching,surface-search,ground-truth", "--trials", "1,2",
    )  # fmt: skip
    searched = [r for r in records if r.cell.learner.startswith("surface-search@trials=")]
    assert {r.cell.learner for r in searched} == {
        "surface-search@trials=1",
        "surface-search@trials=2",
    }
    for record in searched:
        budget = int(record.cell.learner.rsplit("=", 1)[1])
        practice = record.outcome.diagnostics.values["practice_performance"]
        assert len(practice) == budget
    report = (trials / "report.md").read_text()
    paper_tables = report.split("## Fig. 10b")[1].split("## Trial and error")[0]
    assert "part-matching" in paper_tables and "surface-search" not in paper_tables
    assert "| mug (n=2) |" in report.split("## Trial and error")[1]
    assert 0 not in practice_seeds(0, 2)


def test_trials_needs_a_learner_that_practises(tmp_path):
    with pytest.raises(ValueError, match="--trials needs a learner with fit_with_trials"):
        _run(tmp_path, "--learners", "rigid-offset", "--trials", "3")
    with pytest.raises(ValueError, match="--trials takes integers >= 1"):
        _run(tmp_path, "--learners", "surface-search", "--trials", "0")


def test_a_trial_learner_that_overspends_its_budget_fails_its_cells(tmp_path, monkeypatch):
    monkeypatch.syspath_prepend(str(TESTS))
    records = _run(
        tmp_path,
        "--protocol", "across", "--tasks", "hook,hammer",
        "--learners", "grid_learners:Overspends", "--trials", "1",
    )  # fmt: skip
    assert [r.cell.learner for r in records] == ["grid_learners:Overspends@trials=1"] * 2
    assert all(not r.ok and "budget of 1 rollouts is spent" in r.error for r in records)
