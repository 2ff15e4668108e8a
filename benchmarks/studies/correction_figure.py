"""The 18 within-task correction matrices of one seed as one Fig. 4-style figure.

``python -m tooltransfer_env.benchmarks.studies.correction_figure DIR
docs/corrections_minimal_effort.png``
reads the matrices :mod:`tooltransfer_env.benchmarks.studies.competence` saved
(``<task>_<source>_<replacement>_seed<seed>.npz``) and draws one correction field per cell
(:func:`tooltransfer_env.corrections.plot.draw_corrections`): a row per task, a column per
(source, replacement) pair.
"""

from __future__ import annotations

import argparse
import itertools
from pathlib import Path

import matplotlib

matplotlib.use("Agg")  # files only; never a window

import matplotlib.pyplot as plt

from tooltransfer_env import tools
from tooltransfer_env.corrections import CorrectionMatrix, matrix_file_name
from tooltransfer_env.corrections.plot import draw_corrections
from tooltransfer_env.tasks import TASKS


def main(argv: list[str] | None = None) -> None:
    """Draw the figure from the saved matrices of ``--seed``."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("matrices", type=Path, help="directory of saved matrices")
    parser.add_argument("out", type=Path, help="PNG file to write")
    parser.add_argument("--seed", type=int, default=0, help="which seed's matrices (default 0)")
    args = parser.parse_args(argv)
    pairs = list(itertools.product(tools.SOURCE_TOOLS, tools.REPLACEMENT_TOOLS))
    figure, axes = plt.subplots(
        len(TASKS), len(pairs), figsize=(3.6 * len(pairs), 3.6 * len(TASKS))
    )
    for row, task in enumerate(TASKS):
        for column, (source, replacement) in enumerate(pairs):
            path = args.matrices / matrix_file_name(task, source, replacement, args.seed)
            draw_corrections(axes[row, column], CorrectionMatrix.load(path), legend=column == 0)
    figure.tight_layout()
    args.out.parent.mkdir(parents=True, exist_ok=True)
    figure.savefig(args.out, dpi=70)
    plt.close(figure)
    print(f"saved {args.out}")


if __name__ == "__main__":
    main()
