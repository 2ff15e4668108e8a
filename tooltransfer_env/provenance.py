"""What computed a result: the package's version, the physics and numerics, and the commit.

Every results file (the grid's ``config.json``, ``report.md`` and ``report.csv``, the perf
module's JSON) carries these, because they are what make its figures reproduce: a new MuJoCo
release can move a contact, and with it a cell's score.
"""

from __future__ import annotations

import platform
import shlex
import subprocess
import sys
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import mujoco
import numpy as np
import scipy

import tooltransfer_env

SOURCE = Path(tooltransfer_env.__file__).resolve().parent
"""The package's source folder (a git checkout's, or site-packages' for a wheel)."""


@dataclass(frozen=True)
class Versions:
    """The versions that change a result's figures."""

    tooltransfer_env: str
    mujoco: str
    numpy: str
    scipy: str
    python: str

    def as_dict(self) -> dict[str, str]:
        """The versions as a JSON-ready mapping."""
        return asdict(self)

    def describe(self) -> str:
        """One line for a report: ``tooltransfer_env 0.2.0, mujoco 4.2.0, ...``."""
        return describe(asdict(self))


def describe(recorded: Mapping[str, str]) -> str:
    """Recorded versions (e.g. a ``config.json``'s) as one line, in :class:`Versions` order."""
    order = [field.name for field in fields(Versions)]
    names = sorted(recorded, key=lambda name: (order.index(name) if name in order else 99, name))
    return ", ".join(f"{name} {recorded[name]}" for name in names)


def versions() -> Versions:
    """The versions installed in this process."""
    return Versions(
        tooltransfer_env=tooltransfer_env.__version__,
        mujoco=mujoco.__version__,
        numpy=np.__version__,
        scipy=scipy.__version__,
        python=platform.python_version(),
    )


def commit() -> str:
    """The git commit of the package's source (``+dirty`` with uncommitted changes to it).

    ``"unknown"`` when the package is not in a git checkout (an installed wheel).
    """
    try:
        head = subprocess.run(
            ["git", "-C", str(SOURCE), "rev-parse", "--short=12", "HEAD"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
        changes = subprocess.run(
            ["git", "-C", str(SOURCE.parent), "status", "--porcelain", "--untracked-files=no"],
            capture_output=True,
            text=True,
            timeout=10,
            check=True,
        ).stdout.strip()
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return f"{head}+dirty" if changes else head


def header(command: str, recorded: Mapping[str, str], commit: str) -> list[str]:
    """The Markdown lines that open a results page: its command, versions and commit."""
    return [
        f"Command: `{command}`",
        "",
        f"Computed with {describe(recorded)}; commit `{commit}`.",
        "",
    ]


def command_line(module: str, argv: Sequence[str] | None) -> str:
    """The shell command that runs ``module`` with ``argv`` (``None``: this process's)."""
    arguments = sys.argv[1:] if argv is None else list(argv)
    return " ".join(["python -m", module, *(shlex.quote(a) for a in arguments)])


def current_header(command: str) -> list[str]:
    """:func:`header` for a result computed now, by this process's versions and commit."""
    return header(command, versions().as_dict(), commit())
