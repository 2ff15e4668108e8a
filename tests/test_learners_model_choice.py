"""The model-choice report reads a grid's cells.jsonl and compares best-fit with the paper."""

import dataclasses

import numpy as np
import pytest
from cell_records import scored, write_cells

from tooltransfer_env import geometry as geo
from tooltransfer_env.benchmarks.grid import worker_cache
from tooltransfer_env.benchmarks.studies.model_choice import main, read_cells, summary
from tooltransfer_env.benchmarks.studies.shortfall import corrected_stretch, split_execution
from tooltransfer_env.corrections import synthetic
from tooltransfer_env.corrections.oracle import CorrectionOracle
from tooltransfer_env.corrections.structure import fixed_point_centre_bound
from tooltransfer_env.skills.plan import Plan


def record(cell, learner, performance, teacher="minimal-effort", tooltip=(), **diagnostics):
    keyframes, worst, at = tooltip or (None, 0.0, 0.0)
    return scored(
        f"{cell}/{learner}/0",
        performance,
        diagnostics,
        {"teacher": teacher},
        transform_error_mm=12.0,
        transform_error_deg=3.0,
        tooltip_error_keyframes_mm=keyframes,
        tooltip_error_max_mm=worst,
        tooltip_error_max_at_s=at,
    )


@pytest.fixture
def results(tmp_path):
    lines = [
        record("hook/hammer/hook/mug", "linear", 1.0),
        record("hook/hammer/hook/mug", "rotation", 0.2),
        record("hook/hammer/hook/mug", "best-fit", 1.0, model="linear", inliers=[1, 2]),
        record("sweep/hammer/sweep/mug", "linear", 0.1),
        record("sweep/hammer/sweep/mug", "rotation", 0.9),
        record("sweep/hammer/sweep/mug", "best-fit", 0.1, model="linear", delta_linear=0.02),
        record("sweep/hammer/sweep/mug", "no-tf", 0.0),
        record("hammer/hammer/hammer/mug", "linear", 0.5),  # best-fit missing: skipped
    ]
    write_cells(tmp_path, lines)
    return tmp_path


def test_counts_the_better_model_and_the_paper_figures(results, capsys):
    cells = read_cells([results])
    assert [cell.picked_better for cell in cells] == [True, False]
    text = summary(cells)
    assert "| best-fit mean, mug (n=2) | 0.550 | 0.765 |" in text
    assert "| better model ≥ 85 % (n=2) | 100% | 83% |" in text
    assert "| best-fit picks the better model | 50% | 72% |" in text
    assert "| sweep/hammer/sweep/mug/0 | 0.10 | 0.90 | 0.10 | linear ✗ |" in text
    main([str(results)])
    assert "best-fit picks the better model" in capsys.readouterr().out


def test_a_bad_line_names_the_file_and_line(results):
    with (results / "cells.jsonl").open("a") as cells:
        cells.write("{not json\n")
    with pytest.raises(ValueError, match=r"cells.jsonl line 9 is not a cell record: invalid JSON"):
        read_cells([results])


def test_a_short_cell_says_why_with_the_tooltip_and_the_centre_bound(tmp_path):
    """The rotational model's failure, its centre bound from the saved matrix, and where
    best-fit's tooltip went wrong (Eq. 4's world-frame t̂ away from the corrected keyframes)."""
    matrix = synthetic.synthetic_matrix(
        np.random.default_rng(3), "tooltip", "sweep", "hammer", "mug", keyframes=8
    )
    (tmp_path / "corrections").mkdir()
    matrix.corrections.save(tmp_path / "corrections" / "sweep_hammer_mug_seed0.npz")
    failure = "every sample was degenerate: 0 of 3 rows turned by 10.0° or more"
    lines = [
        record("sweep/hammer/sweep/mug", "linear", 0.3, "paper"),
        record("sweep/hammer/sweep/mug", "rotation", 0.0, "paper"),
        record(
            "sweep/hammer/sweep/mug",
            "best-fit",
            0.3,
            "paper",
            (6.0, 120.0, 1.5),
            model="linear",
            models={"rotation": {"failure": failure}},
        ),
    ]
    write_cells(tmp_path, lines)
    (cell,) = read_cells([tmp_path])
    rows = matrix.corrections.corrected_mask
    bound = fixed_point_centre_bound(
        matrix.corrections.original[rows], matrix.corrections.corrected[rows], 0.003, 0.02618
    )
    assert cell.centre_bound_mm == pytest.approx(bound, rel=1e-3) and bound > 1.0
    assert f"rotation: {failure}" in cell.why
    assert f"closer than {bound:.0f} mm RMS" in cell.why
    assert "6 mm off at the corrected keyframes, up to 120 mm elsewhere" in cell.why
    assert "(worst at t = 1.5 s)" in cell.why
    text = summary([cell])
    assert f"| 6 / 120 (1.5) | {bound:.0f} |" in text
    assert "Why 1 of 1 cells fall short of 85 %:" in text
    # A cell that reached 85 % with both models has nothing to explain.
    fine = [
        dataclasses.replace(line, outcome=dataclasses.replace(line.outcome, performance=1.0))
        for line in lines
    ]
    write_cells(tmp_path, fine)
    assert read_cells([tmp_path])[0].why == ""


def test_corrected_stretch_follows_the_nearest_keyframe():
    plan = Plan(
        np.linspace(0.0, 4.0, 9),
        np.tile(geo.make_pose([0.4, 0.0, 0.3], geo.IDENTITY_QUAT), (9, 1)),
        np.array([0.0, 2.0, 4.0]),
        ("free", "orientation", "free"),
    )
    # t = 1 s and 3 s lie halfway between two keyframes: the earlier one wins.
    np.testing.assert_array_equal(
        corrected_stretch(plan), [False, False, False, True, True, True, True, False, False]
    )


@pytest.mark.slow
def test_split_execution_finds_the_stretch_that_breaks_a_cell():
    """hook/spatula→mug, seed 2, the one within-task best-fit cell of seeds 0-4 below 85 %:
    best-fit's transform kept only near the corrected keyframes (the true one elsewhere)
    succeeds, and so does the reverse, while the learned transform everywhere fails: the two
    stretches break the cell only together."""
    plan = worker_cache.plan("hook", "spatula", 2, True)
    env = worker_cache.env("hook", "mug", True)
    matrix = CorrectionOracle(env, "spatula").collect(plan, seed=2)
    split = split_execution(scored("hook/spatula/hook/mug/best-fit/2", 0.0), matrix, True)
    assert split.learned_everywhere < 0.85
    assert split.learned_on_corrected >= 0.85 and split.learned_elsewhere >= 0.85
    assert "neither stretch alone, only both together" in split.reason
    exact = split_execution(scored("hook/spatula/hook/mug/ground-truth/2", 1.0), matrix, True)
    assert exact.learned_everywhere == exact.learned_on_corrected == exact.learned_elsewhere >= 0.85
