"""The paired-difference study: one row per replacement tool, per family for generated tools."""

import pytest
from cell_records import failed, scored

from tooltransfer_env.benchmarks.studies.paired_by_tool import table


def test_rows_pair_each_cell_with_the_reference_and_count_failures_as_zero():
    records = [
        scored("hook/spatula/sweep/mug/part-matching/0", 1.0),
        scored("hook/spatula/sweep/mug/rigid-offset/0", 0.25),
        scored("hook/spatula/sweep/scrub-brush/part-matching/0", 0.5),
        failed("hook/spatula/sweep/scrub-brush/rigid-offset/0"),  # counts 0
        scored("hook/spatula/hook/mug/part-matching/0", 0.75),
        scored("hook/spatula/hook/mug/rigid-offset/0", 0.75),
        scored("sweep/spatula/hook/mug/part-matching/0", 0.9),  # no reference: left out
        scored("sweep/spatula/hook+hammer/mug/part-matching/0", 0.6),
        scored("sweep/spatula/hook+hammer/mug/rigid-offset/0", 0.2),
    ]
    lines = table(records, "part-matching", "rigid-offset")
    assert lines[0] == "| part-matching − rigid-offset | within-task | across-task | multi-task |"
    rows = {line.split(" | ")[0].lstrip("| "): line for line in lines[2:]}
    assert rows["mug"].startswith("| mug | 0.000 ") and "| 0.750 " in rows["mug"]
    assert "| 0.400 " in rows["mug"]  # the multi-task cell
    assert rows["scrub-brush"].startswith("| scrub-brush | – | 0.500 ")
    assert "| 0.625 " in rows["all"]  # across: (0.75 + 0.5) / 2


@pytest.mark.parametrize("member", ["mug.s0.0", "mug.s0.3"])
def test_generated_tools_are_grouped_by_family(member):
    records = [
        scored(f"hook/spatula/sweep/{member}/part-matching/0", 1.0),
        scored(f"hook/spatula/sweep/{member}/rigid-offset/0", 0.0),
    ]
    lines = table(records, "part-matching", "rigid-offset")
    assert [line.split(" | ")[0] for line in lines[2:]] == ["| mug", "| all"]
