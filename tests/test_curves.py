"""Teacher parameters as protocol axes: levels, the --vary run, curves and paired differences."""

import json

import numpy as np
import pytest
from cell_records import failed, scored

from tooltransfer_env.benchmarks.grid import cli as grid
from tooltransfer_env.benchmarks.grid.curves import level_directory, paired_difference
from tooltransfer_env.corrections.teachers import TEACHER_PROFILES, teacher_settings


def test_a_noise_level_sets_both_noises_in_the_papers_ratio():
    settings = teacher_settings("minimal-effort@noise=10")
    assert settings.position_sigma == pytest.approx(0.010)
    assert np.degrees(settings.rotation_sigma) == pytest.approx(5.0)
    assert settings.minimal_effort and settings.outlier_probability == 0.0
    paper = teacher_settings("minimal-effort@noise=3")
    assert paper == TEACHER_PROFILES["minimal-effort"]  # the profile's own level


def test_keyframe_and_under_correction_levels_set_their_settings():
    assert teacher_settings("hurried@keyframes=1").corrected_keyframes == 1
    assert teacher_settings("minimal-effort@under=40").under_correction == pytest.approx(0.4)
    with pytest.raises(ValueError, match="count >= 1"):
        teacher_settings("minimal-effort@keyframes=0")


def test_an_outlier_level_is_a_percentage_of_corrections():
    assert teacher_settings("paper@outliers=20").outlier_probability == pytest.approx(0.2)
    with pytest.raises(ValueError, match="percentage"):
        teacher_settings("paper@outliers=150")


@pytest.mark.parametrize(
    ("options", "message"),
    [
        (
            ["--vary", "loudness=1,2"],
            "valid varied teacher parameters: keyframes, noise, outliers, under",
        ),
        (["--vary", "noise=3,1"], "must increase"),
        (["--vary", "noise=1,x"], "AXIS=L1,L2"),
    ],
)
def test_bad_vary_options_name_what_is_valid(options, message, capsys):
    with pytest.raises(SystemExit):
        grid.parse_args(options)
    assert message in capsys.readouterr().err


def test_vary_needs_a_profile_and_a_reference_among_the_learners(tmp_path):
    args = grid.parse_args(
        ["--vary", "noise=0,10", "--teacher", "my:Teacher", "--out", str(tmp_path)]
    )
    with pytest.raises(ValueError, match="--teacher must be one of"):
        grid.run_varied(args)
    args = grid.parse_args(["--vary", "noise=0", "--learners", "linear", "--out", str(tmp_path)])
    with pytest.raises(ValueError, match="--reference 'best-fit' is not among --learners"):
        grid.run_varied(args)


def _record(learner, seed, performance, task="hook"):
    return scored(f"{task}/hammer/{task}/mug/{learner}/{seed}", performance)


def test_a_paired_difference_is_the_mean_over_shared_cells_resampling_seeds():
    records = [_record("best-fit", s, 0.5) for s in range(4)]
    records += [_record("mine", s, 0.5 + 0.1 * s) for s in range(4)]
    records.append(_record("mine", 9, 1.0))  # best-fit lacks this cell: not paired
    difference = paired_difference(records, "mine", "best-fit", within=True)
    assert difference.mean == pytest.approx(0.15) and difference.n == 4
    assert difference.clusters == 4 and difference.low < 0.15 < difference.high
    lost = [failed(r.key) if r.cell.learner == "mine" else r for r in records]
    assert paired_difference(lost, "mine", "best-fit", within=True).mean == pytest.approx(-0.5)


@pytest.mark.slow
def test_a_noise_curve_runs_a_grid_per_level_and_draws_every_learner(tmp_path):
    options = ["--vary", "noise=0,10", "--protocol", "within", "--tasks", "hammer"]
    options += ["--sources", "hammer", "--replacements", "mug", "--seeds", "0,1"]
    options += ["--learners", "linear,best-fit,rigid-offset", "--workers", "1"]
    grid.run_varied(grid.parse_args([*options, "--out", str(tmp_path)]))
    matrices = []
    for level in (0, 10):
        directory = level_directory(tmp_path, "noise", level)
        config = json.loads((directory / "config.json").read_text())
        assert config["teacher"] == f"minimal-effort@noise={level}"
        matrices.append(np.load(next((directory / "corrections").glob("*seed0.npz")))["corrected"])
    assert not np.allclose(*matrices)  # the noisier teacher gave other corrections
    text = (tmp_path / "curves.md").read_text()
    assert "--vary noise=0,10 --reference best-fit" in text
    for title in ("within-task: performance", "paired difference from best-fit", "below 85%"):
        assert title in text
    assert "| rigid-offset | " in text and "0 mm | 10 mm |" in text
    assert (tmp_path / "curves.png").stat().st_size > 10_000


def test_a_teacher_correcting_k_keyframes_confirms_the_other_constrained_ones_unchanged():
    from tooltransfer_env.benchmarks.grid import worker_cache
    from tooltransfer_env.corrections.oracle import CorrectionOracle

    plan = worker_cache.plan("hammer", "hammer", 0, True)
    env = worker_cache.env("hammer", "mug", True)
    constrained = np.array([label != "free" for label in plan.constraints])
    assert constrained.sum() > 2
    matrix = CorrectionOracle(env, "hammer", "minimal-effort@keyframes=2").collect(plan, seed=0)
    corrected = matrix.corrected_mask[constrained]
    assert corrected.tolist() == [True, True] + [False] * (len(corrected) - 2)
    untouched = ~matrix.corrected_mask & constrained
    np.testing.assert_array_equal(matrix.corrected[untouched], matrix.original[untouched])


def test_a_report_is_the_same_whatever_order_its_cells_finished_in():
    from tooltransfer_env.benchmarks.grid.report import markdown_report

    rng = np.random.default_rng(4)
    records = []
    for seed in range(3):
        for task in ("hook", "sweep", "hammer"):
            for learner in ("best-fit", "rigid-offset"):
                records.append(_record(learner, seed, float(rng.uniform()), task))
    shuffled = [records[i] for i in rng.permutation(len(records))]
    assert markdown_report(shuffled) == markdown_report(records)
    assert "| rigid-offset | " in markdown_report(records)  # the paired difference is there
