"""What a learner is shown: no tool, task or teacher name anywhere, at every input level.

A cheating learner (``grid_learners:Cheater``) searches everything the grid hands it, the
corrections and the context, for any string that contains a registered tool, task or teacher
name.  On the real grid it finds nothing; on the oracle's own matrix, the same search finds the
names, so the search would catch a path that handed them over again.
"""

import json

import numpy as np
import pytest
from learner_inputs import names_found

from tooltransfer_env.benchmarks.grid import cli as grid
from tooltransfer_env.benchmarks.grid import worker_cache
from tooltransfer_env.corrections import CorrectionMatrix
from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.learners.view import LEARNER_INPUTS, learner_view


@pytest.fixture(scope="module")
def oracle_matrix() -> CorrectionMatrix:
    plan = worker_cache.plan("hammer", "hammer", 0, True)
    env = worker_cache.env("hammer", "mug", True)
    return CorrectionOracle(env, "hammer", "minimal-effort").collect(plan, seed=0)


def test_the_oracle_matrix_names_the_answer_and_the_view_does_not(oracle_matrix):
    assert {"hammer", "mug", "minimal-effort"} <= names_found(oracle_matrix)
    for level in LEARNER_INPUTS:
        view = learner_view(oracle_matrix, level)
        assert names_found(view) == set(), level
        assert view.task == view.source_tool == view.replacement_tool == ""
        assert view.teacher == {} and view.seed is None
        np.testing.assert_array_equal(view.original, oracle_matrix.original)
        np.testing.assert_array_equal(view.corrected, oracle_matrix.corrected)
        np.testing.assert_array_equal(view.corrected_mask, oracle_matrix.corrected_mask)
        np.testing.assert_array_equal(view.keyframe_times, oracle_matrix.keyframe_times)


def test_only_the_labels_level_shows_constraint_labels_and_reachability(oracle_matrix):
    paper, labels = learner_view(oracle_matrix, "paper"), learner_view(oracle_matrix, "labels")
    assert paper.constraints is None and paper.reachable is None
    assert labels.constraints == oracle_matrix.constraints
    np.testing.assert_array_equal(labels.reachable, oracle_matrix.reachable)


def test_an_unknown_input_level_names_the_valid_ones(oracle_matrix):
    with pytest.raises(ValueError, match=r"valid learner inputss?: labels, paper"):
        learner_view(oracle_matrix, "everything")


@pytest.mark.slow
@pytest.mark.parametrize("level", LEARNER_INPUTS)
def test_a_cheating_learner_finds_no_name_in_what_the_grid_hands_it(tmp_path, monkeypatch, level):
    monkeypatch.syspath_prepend(str(__import__("pathlib").Path(__file__).parent))
    options = ["--protocol", "all", "--tasks", "hammer,hook", "--sources", "hammer"]
    options += ["--replacements", "mug", "--learners", "grid_learners:Cheater"]
    grid.run(
        grid.parse_args(
            ["--out", str(tmp_path), "--workers", "1", "--learner-inputs", level, *options]
        )
    )
    records = [json.loads(line) for line in (tmp_path / "cells.jsonl").read_text().splitlines()]
    assert len(records) == 4
    for record in records:
        assert record["status"] == "ok", record.get("error")
        assert record["learner_inputs"] == level
        assert record["diagnostics"]["found"] == [], record["key"]
        assert record["diagnostics"]["corrected_tasks"] == 1  # searched the corrected task too
    assert f"input level `{level}`" in (tmp_path / "report.md").read_text()
