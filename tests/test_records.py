"""A cell record is one line of cells.jsonl: one writer, one reader, older lines still read."""

import dataclasses
import json
import math

import pytest
from cell_records import cell, failed, scored

from tooltransfer_env.benchmarks.grid.records import CellRecord, Diagnostics
from tooltransfer_env.corrections.structure import ConstraintStructure

KEY = "hook/hammer/sweep/mug/best-fit/3"
OLD_LINE = (
    '{"correction_task": "sweep", "corrections_s": 1.5, "demo_task": "hook", "diagnostics": '
    '{"model": "linear"}, "execute_s": 0.4, "fit_s": 0.01, "key": "hook/hammer/sweep/mug/'
    'best-fit/3", "learner": "best-fit", "performance": 0.75, "replacement_tool": "mug", '
    '"score": 3.0, "seed": 3, "source_tool": "hammer", "status": "ok", "steps": 500, '
    '"success": false, "teacher": "paper", "tooltip_error_keyframes_mm": null, '
    '"tooltip_error_max_at_s": 1.0, "tooltip_error_max_mm": 20.0, "tooltip_similar": true, '
    '"transform_error_deg": 2.0, "transform_error_mm": 5.0, "within": false}'
)
"""A scored line without the fields added later (learner inputs, matrix size, contact)."""


def test_a_scored_record_with_structure_and_video_reads_back_as_written():
    structure = (
        ConstraintStructure("position", 4, 1.0, 2.0, 3.0, 4.0),
        ConstraintStructure("free", 1, math.nan, math.nan, math.nan, math.nan),
    )
    record = scored(KEY, 0.5, {"model": "rotation"}, {"structure": structure}, steps=7)
    record = dataclasses.replace(record, video="videos/best-fit/x.mp4")
    line = record.to_json()
    data = json.loads(line)
    assert list(data) == sorted(data) and data["within"] is False and data["status"] == "ok"
    assert data["structure_position_rows"] == 4 and data["structure_free_rows"] == 1
    assert data["structure_free_rotation_spread_deg"] is None  # NaN is written as null
    again = CellRecord.from_json(line)
    assert again.to_json() == line
    assert again.setup.structure[0] == structure[0]
    assert math.isnan(again.setup.structure[1].rotation_spread_deg)
    assert again.outcome == record.outcome and again.video == record.video


def test_a_failed_record_of_a_lost_worker_has_no_setup_and_reads_back():
    record = CellRecord(cell(KEY), error="the worker died")
    line = record.to_json()
    assert "teacher" not in json.loads(line) and "performance" not in json.loads(line)
    assert CellRecord.from_json(line) == record
    assert CellRecord.from_json(failed(KEY).to_json()) == failed(KEY)


def test_an_older_line_without_the_later_fields_reads_with_them_unknown():
    record = CellRecord.from_json(OLD_LINE)
    assert record.key == KEY and record.ok and not record.within
    assert record.setup.learner_inputs is None and record.setup.corrections_total is None
    assert record.setup.corrections_unreachable is None and record.setup.structure == ()
    assert record.outcome.tool_contact_share is None
    assert record.outcome.performance == 0.75 and record.outcome.diagnostics.model == "linear"


@pytest.mark.parametrize(
    ("old", "new", "message"),
    [
        ('"steps": 500', '"steps": "500"', "steps must be an integer; got '500'"),
        ('"success": false', '"success": 0', "success must be true or false; got 0"),
        ('"teacher": "paper"', '"teacher": null', "teacher is missing"),
        ('"tooltip_similar": true', '"tooltip_similar": 1', "tooltip_similar must be true or"),
        ('"diagnostics": {"model": "linear"}', '"diagnostics": []', "diagnostics must be a JSON"),
        ('"seed": 3', '"seed": 4', "key 'hook/hammer/sweep/mug/best-fit/3' is not the key"),
        ('"within": false', '"within": true', "within must be false"),
        ('"status": "ok"', '"status": "failed"', "error is missing"),
        ('"status": "ok"', '"status": "ok", "error": "x"', "error must be absent"),
        ('"seed": 3', '"seed": 3, "structure_hinge_rows": 1', "unknown field 'structure_hinge"),
        ('"seed": 3', '"seed": 3, "structure_free_rows": 1', "structure_free_rotation_spread"),
    ],
)
def test_a_field_of_the_wrong_type_or_out_of_place_is_named(old, new, message):
    assert old in OLD_LINE
    with pytest.raises(ValueError, match=message.replace("(", r"\(")):
        CellRecord.from_json(OLD_LINE.replace(old, new))


def test_a_record_has_an_outcome_or_an_error():
    record = scored(KEY, 1.0)
    with pytest.raises(ValueError, match="either an outcome or an error"):
        dataclasses.replace(record, error="boom")
    with pytest.raises(ValueError, match="either an outcome or an error"):
        CellRecord(cell(KEY))


def test_the_diagnostics_accessors_read_the_paper_learners_keys():
    fitted = Diagnostics(
        {
            "model": "linear",
            "inliers": [0, 2, 5],
            "delta_linear": 0.002,
            "models": {"rotation": {"failure": "too few rows"}},
            "chosen_point": [0.0, 0.01, 0.2],
        }
    )
    assert fitted.model == "linear" and fitted.inliers == 3 and fitted.fallback_reason is None
    assert fitted.delta("linear") == 0.002 and fitted.delta("rotation") is None
    assert fitted.failure("rotation") == "too few rows" and fitted.failure("linear") is None
    assert fitted.chosen_point.tolist() == [0.0, 0.01, 0.2]
    fallback = Diagnostics({"learner": "best-fit", "fallback": "identity", "reason": "no rows"})
    assert fallback.model == "identity" and fallback.fallback_reason == "no rows"
    assert fallback.chosen_point is None and fallback.inliers == 0
