"""The cell-selection options every command shares: one group, one parser, one set of errors."""

import argparse

import pytest

from tooltransfer_env import tools
from tooltransfer_env.benchmarks.grid import cli as grid
from tooltransfer_env.benchmarks.studies import competence, premise, tolerance_check
from tooltransfer_env.datasets import minari
from tooltransfer_env.selection import (
    KINDS,
    CellSelection,
    add_cell_options,
    cell_selection,
    split_names,
)


def parsed(*argv, options=tuple(KINDS)):
    parser = argparse.ArgumentParser()
    add_cell_options(parser, options, {"learners": ("no-tf",)})
    return parser.parse_args(list(argv))


def test_the_defaults_are_every_task_and_built_in_tool_and_seed_0():
    assert cell_selection(parsed()) == CellSelection(
        tasks=("hook", "sweep", "hammer"),
        sources=tools.SOURCE_TOOLS,
        replacements=tools.REPLACEMENT_TOOLS,
        tools=tools.BUILTIN_TOOLS,
        seeds=(0,),
        learners=("no-tf",),
    )


def test_lists_are_split_on_commas_and_stripped():
    assert split_names(" hook, ,sweep ") == ("hook", "sweep")
    selection = cell_selection(parsed("--tasks", "sweep, hook", "--seeds", "3,1"))
    assert selection.tasks == ("sweep", "hook") and selection.seeds == (3, 1)


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["--tasks", "hook,push"], "unknown task 'push'; valid tasks: hammer, hook, sweep"),
        (["--sources", "spoon"], "unknown tool 'spoon'; valid tools: "),
        (["--replacements", "mug,mug"], "--replacements lists mug more than once"),
        (["--learners", " , "], "--learners needs at least one learner; got none"),
        (["--seeds", ""], r"--seeds needs at least one seed \(integers >= 0, e.g. 0,1,2\)"),
        (["--seeds", "1,x"], r"--seeds must be integers >= 0 \(e.g. 0,1,2\); got 1,x"),
        (["--seeds", "-2"], "--seeds must be integers >= 0"),
        (["--seeds", "2,02"], "--seeds lists 2 more than once"),
    ],
)
def test_a_bad_list_names_the_option_the_value_and_the_valid_ones(argv, message):
    with pytest.raises(ValueError, match=message):
        cell_selection(parsed(*argv))


def test_the_form_alone_is_checked_before_the_names_are_known():
    args = parsed("--tasks", "push", "--seeds", "x")
    assert cell_selection(args, form_only=True).tasks == ("push",)
    with pytest.raises(ValueError, match="--tasks lists push more than once"):
        cell_selection(parsed("--tasks", "push,push"), form_only=True)


def test_an_option_can_be_narrowed_to_some_names():
    with pytest.raises(ValueError, match=r"unknown tool 'mug\.s0\.0'; valid tools: hammer, mug"):
        cell_selection(parsed("--tools", "mug.s0.0"), {"tools": tools.BUILTIN_TOOLS})


def _group_options(parser):
    (group,) = [group for group in parser._action_groups if group.title == "cells"]
    return {action.dest for action in group._group_actions}


def test_every_command_that_selects_cells_takes_the_same_group(monkeypatch):
    seen = []
    original = argparse.ArgumentParser.parse_args

    def capture(self, args=None, namespace=None):
        seen.append(_group_options(self))
        return original(self, args, namespace)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_args", capture)
    grid.parse_args(["--out", "unused"])
    minari.parse_args(["demos"])
    for study in (competence, premise, tolerance_check):
        with pytest.raises(SystemExit):
            study.main(["--seeds", "0,0"])
    assert seen == [
        {"tasks", "sources", "replacements", "learners", "seeds"},
        {"tasks", "tools", "sources", "replacements", "seeds"},
        {"seeds", "tasks"},
        {"seeds"},
        {"tasks", "tools", "seeds"},
    ]
