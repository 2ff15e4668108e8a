"""A results directory: ``config.json`` once, then one JSON line per finished cell.

``cells.jsonl`` is appended and flushed (and fsynced) as each cell finishes, so a killed
run loses at most the cells in flight; a rerun reads the finished keys and skips them.  A
line cut short by a kill is ignored on reading and the file is repaired before appending.
A directory made for a different configuration is refused before any work starts.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

CONFIG_FILE = "config.json"
CELLS_FILE = "cells.jsonl"
CORRECTIONS_DIR = "corrections"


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
        self._repair_tail()

    @property
    def cells_path(self) -> Path:
        """The JSON-lines file of finished cells."""
        return self.path / CELLS_FILE

    def corrections_path(self, unit_name: str) -> Path:
        """Where the correction matrix of a unit is saved."""
        return self.path / CORRECTIONS_DIR / f"{unit_name}.npz"

    def _check_config(self) -> None:
        config_path = self.path / CONFIG_FILE
        if config_path.exists():
            stored = json.loads(config_path.read_text())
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

    def records(self) -> list[dict[str, Any]]:
        """Every finished cell's record, in file order (unreadable lines skipped)."""
        if not self.cells_path.exists():
            return []
        records = []
        for line in self.cells_path.read_text().splitlines():
            try:
                records.append(json.loads(line))
            except json.JSONDecodeError:
                continue
        return records

    def finished_keys(self) -> set[str]:
        """Keys of the cells already in ``cells.jsonl``."""
        return {record["key"] for record in self.records() if "key" in record}

    def append(self, records: Iterable[dict[str, Any]]) -> None:
        """Append records as JSON lines, flushed and fsynced before returning."""
        lines = "".join(json.dumps(record, sort_keys=True) + "\n" for record in records)
        if not lines:
            return
        with open(self.cells_path, "a", encoding="utf-8") as handle:
            handle.write(lines)
            handle.flush()
            os.fsync(handle.fileno())
