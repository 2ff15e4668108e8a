"""A results directory: ``config.json`` once, then one JSON line per finished cell.

``cells.jsonl`` is appended and flushed (and fsynced) as each cell finishes, so a killed
run loses at most the cells in flight; a rerun reads the finished keys and skips them.  A
line cut short by a kill is ignored on reading and the file is repaired before appending.
A directory made for a different configuration, an unwritable ``cells.jsonl`` and a
directory another run is writing into (:func:`exclusive`) are refused before any work
starts; a corrupt ``config.json`` or ``cells.jsonl`` line is an error naming file and line.
"""

from __future__ import annotations

import contextlib
import fcntl
import json
import os
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

from tooltransfer_env.benchmarks.grid.records import CellRecord, json_error

CONFIG_FILE = "config.json"
CELLS_FILE = "cells.jsonl"
CORRECTIONS_DIR = "corrections"
LOCK_FILE = "run.lock"
"""Held (``flock``) by the run writing into the directory; holds that run's PID."""


@contextlib.contextmanager
def exclusive(path: str | os.PathLike[str]) -> Iterator[None]:
    """Hold the lock of results directory ``path`` (created if missing) for one run.

    A second run into the same directory is refused, naming the first one's PID.  The kernel
    releases the lock when its process dies, however it dies, so a killed run never blocks
    the rerun.

    Raises:
        ValueError: another process holds the lock, or the directory cannot be created.
    """
    path = Path(path)
    try:
        path.mkdir(parents=True, exist_ok=True)
        handle = open(path / LOCK_FILE, "a+")  # held open (and locked) for the whole run
    except OSError as error:
        raise ValueError(f"cannot create results directory {path}: {error}") from error
    with handle:
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            holder = handle.read().strip() or "unknown"
            raise ValueError(
                f"another tooltransfer-bench run (PID {holder}) is writing into {path}; "
                "wait for it to finish or use another --out directory"
            ) from None
        handle.truncate(0)
        handle.write(f"{os.getpid()}\n")
        handle.flush()
        try:
            yield
        finally:
            handle.truncate(0)


class ResultsDir:
    """The files of one benchmark run.

    Args:
        path: the directory (created if missing).
        config: the run's configuration (JSON-serializable); must equal the stored one.
    """

    def __init__(self, path: str | os.PathLike[str], config: dict[str, Any]) -> None:
        self.path = Path(path)
        self.config = json.loads(json.dumps(config))
        try:
            self.path.mkdir(parents=True, exist_ok=True)
            (self.path / CORRECTIONS_DIR).mkdir(exist_ok=True)
        except OSError as error:
            raise ValueError(f"cannot create results directory {self.path}: {error}") from error
        if not os.access(self.path, os.W_OK):
            raise ValueError(f"results directory {self.path} is not writable")
        self._check_config()
        try:  # before any work: a cell finished but not savable would be lost
            if self.cells_path.exists() or self.cells_path.is_symlink():
                with open(self.cells_path, "a", encoding="utf-8"):
                    pass
        except OSError as error:
            raise ValueError(
                f"cannot write {self.cells_path}: {error}; fix its permissions or use "
                "another --out directory"
            ) from error
        self._repair_tail()

    @property
    def cells_path(self) -> Path:
        """The JSON-lines file of finished cells."""
        return self.path / CELLS_FILE

    def corrections_path(self, matrix_file: str) -> Path:
        """Where the correction matrix named ``matrix_file`` is saved (``Unit.matrix_file``)."""
        return corrections_file(self.path, matrix_file)

    def _check_config(self) -> None:
        config_path = self.path / CONFIG_FILE
        if config_path.exists():
            try:
                stored = json.loads(config_path.read_bytes().decode("utf-8"))
            except (UnicodeDecodeError, json.JSONDecodeError) as error:
                raise ValueError(
                    f"{config_path} is corrupt ({json_error(error)}); delete the directory "
                    "or use another --out"
                ) from error
            if not isinstance(stored, dict):
                raise ValueError(f"{config_path} is not a configuration (a JSON object)")
            if stored != self.config:
                changed = sorted(
                    key
                    for key in set(stored) | set(self.config)
                    if stored.get(key) != self.config.get(key)
                )
                raise ValueError(
                    f"{self.path} holds results of a different configuration (differs in: "
                    f"{', '.join(changed)}); use another --out directory or delete it"
                )
        else:
            temporary = config_path.with_suffix(".tmp")
            temporary.write_text(json.dumps(self.config, indent=2, sort_keys=True) + "\n")
            os.replace(temporary, config_path)

    def _repair_tail(self) -> None:
        """Drop a last line that a kill cut short, so appends start on a fresh line."""
        if not self.cells_path.exists():
            return
        data = self.cells_path.read_bytes()
        if data and not data.endswith(b"\n"):
            keep = data[: data.rfind(b"\n") + 1]
            with open(self.cells_path, "wb") as handle:
                handle.write(keep)
                handle.flush()
                os.fsync(handle.fileno())

    def records(self) -> list[CellRecord]:
        """Every finished cell's record, in file order (see :func:`read_cells`)."""
        return read_cells(self.path)

    def finished_keys(self) -> set[str]:
        """Keys of the cells already in ``cells.jsonl``."""
        return {record.key for record in self.records()}

    def append(self, records: Iterable[CellRecord]) -> None:
        """Append records as JSON lines, flushed and fsynced before returning."""
        lines = "".join(record.to_json() + "\n" for record in records)
        if not lines:
            return
        with open(self.cells_path, "a", encoding="utf-8") as handle:
            handle.write(lines)
            handle.flush()
            os.fsync(handle.fileno())


def corrections_file(directory: str | os.PathLike[str], matrix_file: str) -> Path:
    """Where a grid with ``--out directory`` saves the correction matrix named ``matrix_file``."""
    return Path(directory) / CORRECTIONS_DIR / matrix_file


def read_cells(directory: str | os.PathLike[str]) -> list[CellRecord]:
    """The records in ``directory``'s ``cells.jsonl``, in file order (none if it is missing).

    Raises:
        ValueError: a line that is not a cell record (not UTF-8, not JSON, a field missing,
            unknown or of the wrong type); the message names file and line.
    """
    path = Path(directory) / CELLS_FILE
    if not path.exists():
        return []
    records = []
    for number, line in enumerate(path.read_bytes().splitlines(), start=1):
        if not line.strip():
            continue
        try:
            records.append(CellRecord.from_json(line))
        except ValueError as error:
            raise ValueError(
                f"{path} line {number} is not a cell record: {error}; fix or delete that line "
                "(a rerun then runs the cell again)"
            ) from error
    return records


def unique_cells(records: Sequence[CellRecord]) -> tuple[list[CellRecord], int]:
    """The first record of each cell key, sorted by key, and how many duplicates were dropped.

    Sorted, so that every table and interval is the same whatever order the cells finished in.
    """
    first: dict[str, CellRecord] = {}
    for record in records:
        first.setdefault(record.key, record)
    return sorted(first.values(), key=lambda r: r.key), len(records) - len(first)


def read_run(path: str | os.PathLike[str]) -> tuple[dict[str, Any], list[CellRecord]]:
    """A finished run's configuration and its records, in file order (see :func:`unique_cells`).

    Raises:
        FileNotFoundError: ``path`` holds no ``config.json``.
        ValueError: a corrupt configuration or record (the message names file and line).
    """
    config = json.loads((Path(path) / CONFIG_FILE).read_text())
    return config, ResultsDir(path, config).records()
