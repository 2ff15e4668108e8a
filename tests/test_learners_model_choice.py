"""The model-choice report reads a grid's cells.jsonl and compares best-fit with the paper."""

import json

import pytest

from tooltransfer_env.benchmarks.model_choice import main, read_cells, summary


def record(cell, learner, performance, **diagnostics):
    return {
        "key": f"{cell}/{learner}/0",
        "learner": learner,
        "seed": 0,
        "within": True,
        "replacement_tool": cell.split("/")[3],
        "performance": performance,
        "transform_error_mm": 12.0,
        "transform_error_deg": 3.0,
        "diagnostics": diagnostics,
    }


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
    (tmp_path / "cells.jsonl").write_text("".join(json.dumps(line) + "\n" for line in lines))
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
    with pytest.raises(ValueError, match=r"cells.jsonl:9: not a JSON line"):
        read_cells([results])
