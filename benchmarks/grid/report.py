"""Tables and plots of a benchmark run, beside the paper's numbers (Figs. 7-10).

Reads the records of ``cells.jsonl`` and writes ``report.md``, ``report.csv`` and PNG plots
into the results directory.  A failed cell (its learner raised, hung or returned no
transform) counts as performance 0 and is listed in the report.  A cell is counted once: a
record whose key was seen before is dropped (the first one counts), and the report says so.

Every mean carries a bootstrap 95 % interval (:mod:`~tooltransfer_env.benchmarks.grid.intervals`):
over the cells of the entry for the built-in replacement tools (the paper's tables), over the
generated tools for the extended protocol's family tables.

Two kinds of cells have tables of their own and never enter the paper's: the multi-task
protocol's (corrections on two tasks) and the trial-and-error track's (learners named
``NAME@trials=B``, which practised on the target task).
"""

from __future__ import annotations

import csv
from collections import defaultdict
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from tooltransfer_env.benchmarks.grid import intervals
from tooltransfer_env.benchmarks.grid import paper as figures
from tooltransfer_env.benchmarks.grid.cells import GROUND_TRUTH, trial_learner
from tooltransfer_env.benchmarks.grid.curves import DEFAULT_REFERENCE, paired_difference
from tooltransfer_env.benchmarks.grid.intervals import Interval, bootstrap_mean
from tooltransfer_env.benchmarks.grid.records import CellRecord
from tooltransfer_env.benchmarks.grid.storage import unique_cells
from tooltransfer_env.provenance import header
from tooltransfer_env.tools.families import Member, family_of

UNREACHABLE_SHARE = 0.5
"""A cell whose corrections are unreachable in more than this share of rows is flagged."""

SUBSETS = {
    "within": ("Fig. 10a: within-task", lambda r: r.within),
    "across": ("Fig. 10b: across-task", lambda r: not r.within),
    "similar": (
        "Fig. 10c: across-task, tooltip-similar subset",
        lambda r: not r.within and r.setup is not None and r.setup.tooltip_similar,
    ),
}
"""Report subsets: title and record filter."""
TRACKS = ("paper", "multi-task", "trials")
"""Which tables a record belongs to (:func:`track`)."""


def track(record: CellRecord) -> str:
    """``trials`` for a trial-and-error cell, ``multi-task`` for a multi-task one, or ``paper``."""
    if trial_learner(record.cell.learner)[1] is not None:
        return "trials"
    return "multi-task" if record.cell.multi_task else "paper"


def mostly_unreachable(record: CellRecord) -> bool:
    """Whether more than :data:`UNREACHABLE_SHARE` of a cell's corrections were out of reach."""
    if record.setup is None:
        return False
    unreachable, total = record.setup.corrections_unreachable, record.setup.corrections_total
    return bool(unreachable is not None and total and unreachable > UNREACHABLE_SHARE * total)


def performance(record: CellRecord) -> float:
    """A record's normalized performance; a failed cell counts as 0."""
    return 0.0 if record.outcome is None else record.outcome.performance


def _ordered(values: Sequence[str], preferred: Sequence[str]) -> list[str]:
    return [v for v in preferred if v in values] + sorted(set(values) - set(preferred))


def generated(record: CellRecord) -> bool:
    """Whether the record's replacement tool is a generated family member (extended protocol)."""
    return Member.parse(record.cell.replacement_tool) is not None


def interval(values: Sequence[float], clusters: Sequence[str] | None = None) -> Interval:
    """The report's bootstrap interval of a mean (its own seeded generator: order-free)."""
    return bootstrap_mean(values, np.random.default_rng(intervals.SEED), clusters)


def interval_table(records: list[CellRecord], subset: str) -> dict[str, dict[str, Interval]]:
    """``{replacement: {learner: Interval}}`` over a subset's records, resampling cells."""
    keep = SUBSETS[subset][1]
    return mean_table([record for record in unique_cells(records)[0] if keep(record)])


def family_table(records: list[CellRecord], within: bool) -> dict[str, dict[str, Interval]]:
    """``{family or "all": {learner: Interval}}`` over generated tools, resampling the tools."""
    groups: dict[tuple[str, str], list[tuple[float, str]]] = defaultdict(list)
    for record in unique_cells(records)[0]:
        if generated(record) and record.within == within:
            tool = record.cell.replacement_tool
            for family in (family_of(tool), "all"):
                groups[(family, record.cell.learner)].append((performance(record), tool))
    table: dict[str, dict[str, Interval]] = defaultdict(dict)
    for (family, learner), pairs in groups.items():
        values, tools = zip(*pairs, strict=True)
        table[family][learner] = interval(values, tools)
    return table


def threshold_shares(records: list[CellRecord]) -> dict[str, list[float]]:
    """Per learner, the share of within-task cells at or above each threshold (Fig. 8)."""
    by_learner: dict[str, list[float]] = defaultdict(list)
    for record in unique_cells(records)[0]:
        if record.within:
            by_learner[record.cell.learner].append(performance(record))
    return {
        learner: [float(np.mean(np.asarray(v) >= t - 1e-9)) for t in figures.THRESHOLDS]
        for learner, v in by_learner.items()
    }


def _fmt(value: float | None) -> str:
    return "–" if value is None else f"{value:.3f}"


def extended_markdown(records: list[CellRecord]) -> list[str]:
    """The extended protocol's section: per family and learner, mean and interval."""
    chosen = [r for r in records if generated(r)]
    if not chosen:
        return []
    learners = _ordered({r.cell.learner for r in chosen}, [*figures.LEARNERS, "rigid-offset"])
    tools_of: dict[str, set[str]] = defaultdict(set)
    for record in chosen:
        tools_of[family_of(record.cell.replacement_tool)].add(record.cell.replacement_tool)
    lines = [
        "## Extended protocol: built-in sources to generated tools",
        "",
        f"Mean performance [bootstrap {intervals.LEVEL:.0%} interval, resampling the generated "
        f"tools, each with all its cells; {intervals.RESAMPLES} draws, seed {intervals.SEED}].",
        "",
    ]
    for within in (True, False):
        table = family_table(chosen, within)
        if not table:
            continue
        lines += [
            f"### {'Within' if within else 'Across'}-task",
            "",
            "| Family | " + " | ".join(learners) + " |",
            "|---" * (len(learners) + 1) + "|",
        ]
        for family in [*sorted(tools_of), "all"]:
            row = table.get(family, {})
            count = max((i.n for i in row.values()), default=0)
            tools = (
                sum(len(t) for t in tools_of.values()) if family == "all" else len(tools_of[family])
            )
            cells = [str(row[learner]) if learner in row else "–" for learner in learners]
            plural = "tool" if tools == 1 else "tools"
            lines.append(f"| {family} ({tools} {plural}, n={count}) | " + " | ".join(cells) + " |")
        lines.append("")
    return lines


def paired_lines(records: list[CellRecord], reference: str) -> list[str]:
    """Each learner's mean per-cell difference from ``reference``, interval over seeds."""
    if reference not in {r.cell.learner for r in records}:
        return []
    learners = _ordered({r.cell.learner for r in records}, [*figures.LEARNERS, "rigid-offset"])
    lines = [
        f"## Paired difference from {reference}",
        "",
        f"Per cell, the learner's performance minus {reference}'s on the same cell, averaged "
        f"[bootstrap {intervals.LEVEL:.0%} interval, resampling seeds; with one seed, cells].",
        "",
        "| Learner | within-task | across-task |",
        "|---|---|---|",
    ]
    seeds = {r.cell.seed for r in records}
    for learner in learners:
        if learner == reference:
            continue
        shown = []
        for within in (True, False):
            resample = "seeds" if len(seeds) > 1 else "cells"
            difference = paired_difference(records, learner, reference, within, resample)
            shown.append("–" if difference is None else str(difference))
        lines.append(f"| {learner} | " + " | ".join(shown) + " |")
    return [*lines, ""]


def mean_table(records: list[CellRecord]) -> dict[str, dict[str, Interval]]:
    """``{replacement: {learner: Interval}}`` over all of ``records``, resampling cells."""
    groups: dict[tuple[str, str], list[float]] = defaultdict(list)
    for record in records:
        groups[(record.cell.replacement_tool, record.cell.learner)].append(performance(record))
    return _by_tool(groups)


def _by_tool(groups: dict[tuple[str, str], list[float]]) -> dict[str, dict[str, Interval]]:
    """``{(replacement, column): performances}`` as ``{replacement: {column: Interval}}``."""
    table: dict[str, dict[str, Interval]] = defaultdict(dict)
    for (tool, column), values in groups.items():
        table[tool][column] = interval(values)
    return table


def _tool_table(
    heading: str, note: str, table: dict[str, dict[str, Interval]], columns: Sequence[str]
) -> list[str]:
    """A section of one row per replacement tool and one column each of ``columns``."""
    lines = [
        f"## {heading}",
        "",
        note,
        "",
        "| Replacement | " + " | ".join(columns) + " |",
        "|---" * (len(columns) + 1) + "|",
    ]
    for tool in _ordered(list(table), list(figures.TOOLS)):
        row = [str(table[tool][c]) if c in table[tool] else "–" for c in columns]
        count = max(entry.n for entry in table[tool].values())
        lines.append(f"| {tool} (n={count}) | " + " | ".join(row) + " |")
    return [*lines, ""]


def multi_task_markdown(records: list[CellRecord]) -> list[str]:
    """The multi-task protocol's table: per replacement and learner, mean and interval."""
    chosen = [r for r in records if track(r) == "multi-task"]
    if not chosen:
        return []
    learners = _ordered({r.cell.learner for r in chosen}, [*figures.LEARNERS, "rigid-offset"])
    return _tool_table(
        "Multi-task: corrections on two tasks, transferred to the third",
        "Learners with `fit_tasks` get the two matrices; every other learner their rows pooled.",
        mean_table(chosen),
        learners,
    )


def trials_table(records: list[CellRecord]) -> dict[str, dict[str, Interval]]:
    """``{replacement: {column: Interval}}``: trial learners per budget, and ground-truth.

    A column is ``NAME, B=b`` or ``ground-truth``, over the same cells as the trial learners.
    """
    chosen = [r for r in records if track(r) == "trials"]
    places = {(r.cell.demo_task, r.cell.source_tool, r.cell.correction_task,
               r.cell.replacement_tool, r.cell.seed) for r in chosen}  # fmt: skip
    groups: dict[tuple[str, str], list[float]] = defaultdict(list)
    for record in chosen:
        name, budget = trial_learner(record.cell.learner)
        groups[(record.cell.replacement_tool, f"{name}, B={budget}")].append(performance(record))
    for record in records:
        cell = record.cell
        place = (cell.demo_task, cell.source_tool, cell.correction_task, cell.replacement_tool)
        if cell.learner == GROUND_TRUTH and (*place, cell.seed) in places:
            groups[(cell.replacement_tool, GROUND_TRUTH)].append(performance(record))
    return _by_tool(groups)


def _budget_order(column: str) -> tuple[str, int]:
    name, _, budget = column.partition(", B=")
    return (name, int(budget)) if budget else ("~", 0)  # ground-truth last


def trials_markdown(records: list[CellRecord]) -> list[str]:
    """The trial-and-error track's table: score against the budget B, beside ground-truth."""
    table = trials_table(records)
    if not table:
        return []
    columns = sorted({c for row in table.values() for c in row}, key=_budget_order)
    return _tool_table(
        "Trial and error: B practice rollouts on the target task",
        "Not comparable with the tables above: these learners practised with the replacement "
        "tool on the target task (in episodes of their own), which the paper's protocol rules "
        "out.",
        table,
        columns,
    )


def markdown_report(
    records: list[CellRecord],
    title: str = "Benchmark report",
    config: dict[str, Any] | None = None,
    reference: str = DEFAULT_REFERENCE,
) -> str:
    """The report as Markdown: Fig. 10 a/b/c mean tables and the Fig. 8 threshold table.

    Generated replacement tools get the extended protocol's family tables instead.  With the
    run's ``config`` (its ``config.json``), the report opens with the command, the versions
    and the commit that computed it.
    """
    everything, duplicates = unique_cells(records)
    failed = [r for r in everything if not r.ok]
    records = [r for r in everything if track(r) == "paper"]
    extended = extended_markdown(records)
    builtin = [r for r in records if not generated(r)]
    learners = _ordered({r.cell.learner for r in records}, [*figures.LEARNERS, "rigid-offset"])
    tools = _ordered({r.cell.replacement_tool for r in builtin}, list(figures.TOOLS))
    lines = [
        f"# {title}",
        "",
        *(header(config["command"], config["versions"], config["commit"]) if config else []),
    ]
    lines += [
        f"Each cell: ours [bootstrap {intervals.LEVEL:.0%} interval, resampling the entry's cells; "
        f"{intervals.RESAMPLES} draws, seed {intervals.SEED}] (paper). Performance is "
        "normalized to 0..1.",
        "",
    ]
    setups = [r.setup for r in records if r.setup is not None]
    teachers = sorted({setup.teacher for setup in setups if setup.teacher})
    if teachers:
        lines += [f"Corrections by the teacher {', '.join(f'`{t}`' for t in teachers)}.", ""]
    levels = sorted({setup.learner_inputs for setup in setups if setup.learner_inputs})
    if levels:
        lines += [
            f"Learners saw the corrections at input level {', '.join(f'`{v}`' for v in levels)} "
            "(`tooltransfer-bench --help`: `--learner-inputs`).",
            "",
        ]
    if duplicates:
        lines += [
            f"**{duplicates} duplicate record(s) ignored**: cells.jsonl held {duplicates} "
            "record(s) of cells already recorded (same key); each cell counts once, its "
            "first record.",
            "",
        ]
    for subset, (heading, _) in SUBSETS.items():
        table = interval_table(builtin, subset)
        if not table:
            continue
        lines += [f"## {heading}", "", "| Replacement | " + " | ".join(learners) + " |"]
        lines.append("|---" * (len(learners) + 1) + "|")
        for tool in tools:
            row = []
            for learner in learners:
                entry = table.get(tool, {}).get(learner)
                paper = figures.MEANS[subset].get(tool, {}).get(learner)
                text = ("–" if entry is None else str(entry)) + (
                    f" ({paper:.3f})" if paper is not None else ""
                )
                row.append(text)
            count = max((i.n for i in table.get(tool, {}).values()), default=0)
            lines.append(f"| {tool} (n={count}) | " + " | ".join(row) + " |")
        lines.append("")
    shares = threshold_shares(builtin)
    if shares:
        lines += ["## Fig. 8: share of within-task cells at ≥ threshold of max performance", ""]
        lines.append("| Learner | " + " | ".join(f"{t:.0%}" for t in figures.THRESHOLDS) + " |")
        lines.append("|---" * (len(figures.THRESHOLDS) + 1) + "|")
        for learner in learners:
            if learner not in shares:
                continue
            paper = figures.THRESHOLD_SHARES.get(learner)
            cells = [
                f"{ours:.0%}" + (f" ({paper[i]:.0%})" if paper else "")
                for i, ours in enumerate(shares[learner])
            ]
            lines.append(f"| {learner} | " + " | ".join(cells) + " |")
        lines.append("")
    lines += paired_lines(builtin, reference)
    lines += extended
    lines += multi_task_markdown(everything)
    lines += trials_markdown(everything)
    if failed:
        lines += [f"## Failed cells ({len(failed)})", ""]
        lines += [f"- `{r.key}`: {r.error}" for r in failed]
        lines.append("")
    unreachable = [r for r in everything if mostly_unreachable(r)]
    if unreachable:
        lines += [
            f"## Cells with mostly unreachable corrections ({len(unreachable)})",
            "",
            "More than half of these cells' corrections were poses the arm could not reach (the "
            "oracle confirmed the nearest reachable pose instead); check the teacher.",
            "",
        ]
        lines += [
            f"- `{r.key}`: {r.setup.corrections_unreachable} of {r.setup.corrections_total} "
            "unreachable"
            for r in unreachable
            if r.setup is not None
        ]
        lines.append("")
    scored = [r for r in records if r.outcome is not None]
    if scored:
        lines += ["## Learned vs true transform error (median over cells)", ""]
        lines += [
            "| Learner | within mm | within ° | across mm | across ° |",
            "|---|---|---|---|---|",
        ]
        for learner in learners:
            row = []
            for within in (True, False):
                chosen = [
                    r.outcome for r in scored if r.cell.learner == learner and r.within == within
                ]
                mm = np.median([o.transform_error_mm for o in chosen]) if chosen else None
                deg = np.median([o.transform_error_deg for o in chosen]) if chosen else None
                row += [_fmt(mm), _fmt(deg)]
            lines.append(f"| {learner} | " + " | ".join(row) + " |")
        lines.append("")
    return "\n".join(lines)


CSV_COLUMNS = (
    "subset",
    "replacement_tool",
    "learner",
    "mean_performance",
    "ci_low",
    "ci_high",
    "n",
    "resampled",
    "paper",
)
PROVENANCE_COLUMNS = ("tooltransfer_env", "mujoco", "numpy", "commit")
"""Columns that close every row of ``report.csv`` when the run's configuration is known."""


def write_csv(records: list[CellRecord], path: Path, config: dict[str, Any] | None = None) -> None:
    """Mean tables in long form: subset, replacement (or family), learner, mean, interval, n.

    The extended protocol's rows have subset ``extended-within`` / ``extended-across`` and a
    family (or ``all``) in the replacement column.  With the run's ``config``, every row also
    says which package, MuJoCo and NumPy versions and which commit computed it.
    """
    provenance = []
    if config:
        provenance = [config["versions"][name] for name in PROVENANCE_COLUMNS[:-1]]
        provenance.append(config["commit"])
    paper = [r for r in records if track(r) == "paper"]
    builtin = [r for r in paper if not generated(r)]
    with open(path, "w", newline="") as handle:
        writer = csv.writer(handle)
        writer.writerow(CSV_COLUMNS + (PROVENANCE_COLUMNS if config else ()))
        tables = [(subset, interval_table(builtin, subset), "cells") for subset in SUBSETS]
        tables += [
            (f"extended-{'within' if within else 'across'}", family_table(paper, within), "tools")
            for within in (True, False)
        ]
        multi = mean_table([r for r in records if track(r) == "multi-task"])
        tables += [("multi-task", multi, "cells"), ("trials", trials_table(records), "cells")]
        for subset, table, resampled in tables:
            for tool, row in sorted(table.items()):
                for learner, entry in sorted(row.items()):
                    paper = figures.MEANS.get(subset, {}).get(tool, {}).get(learner)
                    numbers = (f"{entry.mean:.4f}", f"{entry.low:.4f}", f"{entry.high:.4f}")
                    writer.writerow(
                        [
                            subset,
                            tool,
                            learner,
                            *numbers,
                            entry.n,
                            resampled,
                            paper or "",
                            *provenance,
                        ]
                    )


def plot_family_distributions(records: list[CellRecord], path: Path) -> None:
    """Extended protocol: per family, each learner's performance over the generated tools.

    One box per learner (cells), with each tool's mean as a dot: the spread within a family.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = [r for r in records if generated(r)]
    learners = _ordered({r.cell.learner for r in chosen}, [*figures.LEARNERS, "rigid-offset"])
    family_names = sorted({family_of(r.cell.replacement_tool) for r in chosen})
    figure, axes = plt.subplots(
        2, len(family_names), figsize=(3.6 * len(family_names), 6.4), squeeze=False
    )
    for row, within in enumerate((True, False)):
        for ax, family in zip(axes[row], family_names, strict=True):
            cells = [
                r
                for r in chosen
                if r.within == within and family_of(r.cell.replacement_tool) == family
            ]
            data = [[performance(r) for r in cells if r.cell.learner == lr] for lr in learners]
            ax.boxplot(data, widths=0.6)
            for position, learner in enumerate(learners, start=1):
                per_tool: dict[str, list[float]] = defaultdict(list)
                for r in cells:
                    if r.cell.learner == learner:
                        per_tool[r.cell.replacement_tool].append(performance(r))
                means = [np.mean(v) for v in per_tool.values()]
                ax.plot([position] * len(means), means, "o", ms=4, alpha=0.7, color="C1")
            ax.set_xticks(range(1, len(learners) + 1), learners, rotation=45, fontsize=7)
            ax.set_ylim(-0.05, 1.05)
            ax.set_title(f"{family}: {'within' if within else 'across'}-task", fontsize=9)
    axes[0][0].set_ylabel("normalized performance")
    axes[1][0].set_ylabel("normalized performance")
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_distributions(records: list[CellRecord], path: Path, within: bool) -> None:
    """Per replacement tool, each learner's performance distribution (like Figs. 7 and 9)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = [r for r in records if r.within == within]
    learners = _ordered({r.cell.learner for r in chosen}, [*figures.LEARNERS, "rigid-offset"])
    tools = _ordered({r.cell.replacement_tool for r in chosen}, list(figures.TOOLS))
    figure, axes = plt.subplots(
        1, max(len(tools), 1), figsize=(5 * max(len(tools), 1), 3.6), squeeze=False
    )
    bins = np.linspace(0, 1, 11)
    for ax, tool in zip(axes[0], tools, strict=False):
        data = [
            [
                performance(r)
                for r in chosen
                if r.cell.replacement_tool == tool and r.cell.learner == learner
            ]
            for learner in learners
        ]
        ax.hist(data, bins=bins, label=learners)
        ax.set_title(f"{'within' if within else 'across'}-task, replacement: {tool}")
        ax.set_xlabel("normalized performance")
        ax.set_ylabel("executions")
        ax.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def plot_transform_error(records: list[CellRecord], path: Path) -> None:
    """Learned-vs-true transform error (translation vs rotation) per learner."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    chosen = [r for r in records if r.outcome is not None]
    learners = _ordered({r.cell.learner for r in chosen}, [*figures.LEARNERS, "rigid-offset"])
    figure, axes = plt.subplots(1, 2, figsize=(10, 3.8))
    for ax, within in zip(axes, (True, False), strict=True):
        for learner in learners:
            points = [
                (r.outcome.transform_error_mm, r.outcome.transform_error_deg)
                for r in chosen
                if r.cell.learner == learner and r.within == within
            ]
            if points:
                mm, deg = np.asarray(points).T
                ax.scatter(mm, deg, s=14, alpha=0.7, label=learner)
        ax.set_xscale("symlog", linthresh=1.0)
        ax.set_xlabel("translation error (mm)")
        ax.set_ylabel("rotation error (°)")
        ax.set_title(("within" if within else "across") + "-task: learned vs true transform")
        if ax.get_legend_handles_labels()[0]:
            ax.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)


def write_report(
    records: list[CellRecord],
    directory: Path,
    config: dict[str, Any] | None = None,
    reference: str = DEFAULT_REFERENCE,
) -> Path:
    """Write ``report.md``, ``report.csv`` and the PNG plots; return the Markdown path.

    ``config``, the run's ``config.json``, puts the command, versions and commit in both;
    paired differences are taken from learner ``reference``.
    """
    directory = Path(directory)
    markdown = directory / "report.md"
    markdown.write_text(markdown_report(records, config=config, reference=reference))
    records, _ = unique_cells(records)
    write_csv(records, directory / "report.csv", config)
    records = [r for r in records if track(r) == "paper"]
    builtin = [r for r in records if not generated(r)]
    for within, name in ((True, "within_distribution.png"), (False, "across_distribution.png")):
        if any(r.within == within for r in builtin):
            plot_distributions(builtin, directory / name, within)
    if len(builtin) < len(records):
        plot_family_distributions(records, directory / "family_distribution.png")
    if any(r.ok for r in records):
        plot_transform_error(records, directory / "transform_error.png")
    return markdown
