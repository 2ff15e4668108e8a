"""Whether every built-in tool's own plan is a success of its env: the competence check.

``python -m tooltransfer_env.benchmarks.studies.own_plans`` demonstrates each task
(``--tasks``) with each built-in tool (``--tools``) on each ``--seeds`` (default 0-4) with
``skills.demos.demonstrate`` (the tool's own tooltip path), executes the learned plan in the
task-tool id with ``ee_pose`` control and the same reset seed, and prints a Markdown table
per task and tool: how many episodes end a success (``info["success"]``), the lowest final
``performance`` and the lowest ``working_contact_share``. A success definition that a
competent plan cannot meet would make the env unlearnable; the table shows whether each is
met.
"""

from __future__ import annotations

import argparse
from collections.abc import Sequence
from dataclasses import dataclass

import gymnasium as gym
from tqdm import tqdm

from tooltransfer_env.envs import env_id
from tooltransfer_env.provenance import command_line, current_header
from tooltransfer_env.selection import add_own_plan_options, own_plan_selection
from tooltransfer_env.skills.demos import Execution, demonstrate, execute_plan, task_model


@dataclass(frozen=True)
class Row:
    """One task and tool's executions, one per seed."""

    task: str
    tool: str
    executions: tuple[Execution, ...]

    @property
    def successes(self) -> int:
        """Episodes that end a success."""
        return sum(execution.success for execution in self.executions)


def run(task_names: Sequence[str], tool_names: Sequence[str], seeds: Sequence[int]) -> list[Row]:
    """Each task and tool's own plan on every seed, with a progress bar."""
    pairs = [(task, tool) for task in task_names for tool in tool_names]
    rows = []
    with tqdm(total=len(pairs) * len(seeds), unit="plan") as progress:
        for task, tool in pairs:
            env = gym.make(env_id(task, tool), control_mode="ee_pose")
            executions = []
            for seed in seeds:
                plan = task_model(demonstrate(task, tool, seed)).plan()
                executions.append(execute_plan(env, plan, seed))
                progress.update()
            env.close()
            rows.append(Row(task, tool, tuple(executions)))
    return rows


def table(rows: Sequence[Row]) -> str:
    """A Markdown table, one row per task and tool, and the total."""
    lines = [
        "| task | tool | success | lowest performance | lowest working share |",
        "|---|---|---:|---:|---:|",
    ]
    for row in rows:
        lowest = min(e.performance for e in row.executions)
        share = min(e.extras["working_contact_share"] for e in row.executions)
        lines.append(
            f"| {row.task} | {row.tool} | {row.successes} / {len(row.executions)} "
            f"| {lowest:.2f} | {share:.2f} |"
        )
    total = sum(len(row.executions) for row in rows)
    lines.append(f"| all | | {sum(row.successes for row in rows)} / {total} | | |")
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> None:
    """Command-line entry point."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    add_own_plan_options(parser)
    args = parser.parse_args(argv)
    try:
        selection = own_plan_selection(args)
    except ValueError as error:
        parser.error(str(error))
    seeds = list(selection.seeds)
    print("\n".join(current_header(command_line(__spec__.name, argv))))
    print(f"Own plans of the built-in tools, seeds {','.join(map(str, seeds))}\n")
    print(table(run(selection.tasks, selection.tools, seeds)))


if __name__ == "__main__":
    main()
