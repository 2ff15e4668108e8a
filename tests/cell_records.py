"""Cell records for tests of the readers: any cell, scored or failed, with chosen fields."""

from pathlib import Path

from tooltransfer_env.benchmarks.grid.cells import Cell
from tooltransfer_env.benchmarks.grid.records import CellRecord, CellSetup, Diagnostics, Outcome
from tooltransfer_env.benchmarks.grid.storage import CELLS_FILE


def cell(key: str) -> Cell:
    """The cell of ``key`` (``demo/source/correction/replacement/learner/seed``)."""
    *names, seed = key.split("/")
    return Cell(*names, int(seed))


def setup(**fields) -> CellSetup:
    """A cell's setup: the default teacher, not tooltip-similar, unless ``fields`` say."""
    values = {"teacher": "minimal-effort", "tooltip_similar": False, "fit_s": 0.0}
    return CellSetup(**{**values, "corrections_s": 0.0, **fields})


def scored(key: str, performance: float, diagnostics=None, setup_fields=None, **fields):
    """A scored record of the cell ``key``; ``fields`` set the outcome's other fields."""
    values = {
        "score": performance,
        "performance": performance,
        "success": performance >= 0.85,
        "steps": 100,
        "diagnostics": Diagnostics(diagnostics or {}),
        "transform_error_mm": 0.0,
        "transform_error_deg": 0.0,
        "tooltip_error_keyframes_mm": 0.0,
        "tooltip_error_max_mm": 0.0,
        "tooltip_error_max_at_s": 0.0,
        "execute_s": 0.0,
    }
    outcome = Outcome(**{**values, **fields})
    return CellRecord(cell(key), setup=setup(**(setup_fields or {})), outcome=outcome)


def failed(key: str, error: str = "boom", **setup_fields) -> CellRecord:
    """A failed record of the cell ``key``."""
    return CellRecord(cell(key), error=error, setup=setup(**setup_fields))


def write_cells(directory: Path, records) -> Path:
    """``records`` as the grid's ``cells.jsonl`` in ``directory``; its path."""
    path = Path(directory) / CELLS_FILE
    path.write_text("".join(record.to_json() + "\n" for record in records))
    return path
