"""Which cells a command runs: the options shared by every command that selects cells.

They are ``--tasks``, ``--sources``, ``--replacements``, ``--tools``, ``--seeds`` and
``--learners``.  :func:`add_cell_options` adds those a command takes to its parser, as one
argument group; :func:`cell_selection` checks what was given and returns a
:class:`CellSelection`.  Every error names the option, the bad value and the valid ones, e.g.
``unknown task 'push'; valid tasks: hammer, hook, sweep`` or ``--seeds lists 0 more than
once``.  Names are checked when :func:`cell_selection` runs, so that tools registered by a
command's ``--import`` count.  Learners are checked by the command (they are loaded by name).
"""

from __future__ import annotations

import argparse
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

from tooltransfer_env import tasks, tools
from tooltransfer_env.validation import check_choice

KINDS = {
    "tasks": "task",
    "sources": "source tool",
    "replacements": "replacement tool",
    "tools": "tool",
    "seeds": "seed",
    "learners": "learner",
}
"""The options of a cell selection and what each of their names is."""
DEFAULTS: dict[str, tuple[str, ...]] = {
    "tasks": tasks.names(),
    "sources": tools.SOURCE_TOOLS,
    "replacements": tools.REPLACEMENT_TOOLS,
    "tools": tools.BUILTIN_TOOLS,
    "seeds": ("0",),
}
"""What an option selects when it is not given (``--learners`` has the command's default)."""
FIVE_SEEDS = ("0", "1", "2", "3", "4")
"""The studies' default ``--seeds``."""


@dataclass(frozen=True)
class CellSelection:
    """The tasks, tools, seeds and learners a command was asked for (empty: not an option)."""

    tasks: tuple[str, ...] = ()
    sources: tuple[str, ...] = ()
    replacements: tuple[str, ...] = ()
    tools: tuple[str, ...] = ()
    """The tools used as they are (demonstrating tools, tools checked on their own plan)."""
    seeds: tuple[int, ...] = ()
    learners: tuple[str, ...] = ()


def split_names(text: str) -> tuple[str, ...]:
    """A comma-separated list as given: its names, stripped, without empty parts."""
    return tuple(part.strip() for part in text.split(",") if part.strip())


def add_cell_options(
    parser: argparse.ArgumentParser,
    options: Sequence[str],
    defaults: Mapping[str, Sequence[str]] | None = None,
    helps: Mapping[str, str] | None = None,
) -> None:
    """Add ``--<option>`` for each of ``options`` (keys of :data:`KINDS`) as one group.

    Args:
        parser: the command's parser.
        options: which of the selection's options the command takes.
        defaults: an option's default where it is not :data:`DEFAULTS`'s (as strings).
        helps: an option's help where the command says more than the default text.
    """
    defaults, helps = {**DEFAULTS, **(defaults or {})}, helps or {}
    group = parser.add_argument_group("cells", "which cells to run, as comma-separated lists")
    for option in options:
        default = tuple(str(value) for value in defaults[option])
        shown = ",".join(default)
        text = helps.get(option, f"comma-separated {KINDS[option]}s (default: {shown})")
        group.add_argument(f"--{option}", type=split_names, default=default, help=text)


def cell_selection(
    args: argparse.Namespace,
    valid: Mapping[str, Iterable[str]] | None = None,
    form_only: bool = False,
) -> CellSelection:
    """The selection ``args`` holds, checked: each list not empty, each name once and known.

    Tasks must be among :func:`tooltransfer_env.tasks.names`, tools registered (or generated
    family members; :func:`tooltransfer_env.tools.get`), seeds integers >= 0.  ``valid``
    narrows an option to the names it lists (e.g. ``{"tools": tools.BUILTIN_TOOLS}``).  With
    ``form_only``, only the lists' form is checked (not empty, each entry once), as a
    command does before it imports what registers its tools; seeds stay as given then.

    Raises:
        ValueError: the message names the option, the bad value and the valid ones.
    """
    valid = {"tasks": tasks.names(), **(valid or {})}
    chosen: dict[str, tuple] = {}
    for option, kind in KINDS.items():
        if not hasattr(args, option):
            continue
        given = tuple(getattr(args, option))
        if not given:
            example = " (integers >= 0, e.g. 0,1,2)" if option == "seeds" else ""
            raise ValueError(f"--{option} needs at least one {kind}{example}; got none")
        if option == "seeds" and not form_only:
            given = _seeds(given)
        repeated = sorted({str(name) for name in given if given.count(name) > 1})
        if repeated:
            raise ValueError(
                f"--{option} lists {', '.join(repeated)} more than once (each would be run and "
                f"counted twice); give each once; got {','.join(map(str, given))}"
            )
        for name in () if form_only else given:
            if option in valid:
                check_choice(kind.split()[-1], name, valid[option])
            elif option in ("sources", "replacements", "tools"):
                tools.get(name)
        chosen[option] = given
    return CellSelection(**chosen)


def add_own_plan_options(parser: argparse.ArgumentParser) -> None:
    """Add ``--tasks``, ``--tools`` and ``--seeds`` (default 0-4) for built-in tools' own plans."""
    add_cell_options(
        parser,
        ("tasks", "tools", "seeds"),
        {"seeds": FIVE_SEEDS},
        {"tools": "comma-separated built-in tools (default: all)"},
    )


def own_plan_selection(args: argparse.Namespace) -> CellSelection:
    """:func:`cell_selection` of :func:`add_own_plan_options`: tools must be built-in ones."""
    return cell_selection(args, {"tools": tools.BUILTIN_TOOLS})


def _seeds(texts: tuple[str, ...]) -> tuple[int, ...]:
    try:
        seeds = tuple(int(text) for text in texts)
    except ValueError:
        seeds = (-1,)
    if min(seeds) < 0:
        raise ValueError(f"--seeds must be integers >= 0 (e.g. 0,1,2); got {','.join(texts)}")
    return seeds
