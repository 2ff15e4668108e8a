"""A grid cell's record: one line of ``cells.jsonl``, with its one writer and its one reader.

A record is its :class:`~tooltransfer_env.benchmarks.grid.cells.Cell` and what the cell got
to:

* :class:`CellSetup` - how it was run: the teacher, what the learner saw, the size and
  structure of the corrections, the seconds spent collecting and fitting (None when the
  worker was lost before the unit's corrections came back);
* :class:`Outcome` - the scored execution of the transformed plan (status ``ok``), or else
  the ``error`` that failed the cell (status ``failed``);
* ``video`` - where the execution was recorded (``--videos``), if it was.

On disk a record is one flat JSON object with sorted keys (:meth:`CellRecord.to_json`): the
cell's fields with its ``key`` and ``within``, ``status``, ``error`` or the outcome's fields,
the setup's fields (the correction structure as ``structure_<constraint>_<field>`` columns)
and ``video``.  A field added to :class:`CellSetup` or :class:`Outcome` is written and read
with no further code; with a default it is optional, so files written before it existed
still read (:meth:`CellRecord.from_json`).  A value of the wrong type, an unknown field or a
missing required one is an error naming the field.
"""

from __future__ import annotations

import functools
import json
import math
import types
import typing
from collections.abc import Mapping
from dataclasses import MISSING, dataclass, field, fields
from typing import Any

import numpy as np

from tooltransfer_env.benchmarks.grid.cells import Cell
from tooltransfer_env.corrections.structure import ConstraintStructure
from tooltransfer_env.tasks.base import CONSTRAINTS

STATUSES = ("ok", "failed")
"""A record's ``status``: the cell was executed and scored, or it failed (see ``error``)."""
STRUCTURE_PREFIX = "structure_"
"""Columns ``structure_<constraint>_<field>`` hold :attr:`CellSetup.structure`."""


@dataclass(frozen=True)
class Diagnostics:
    """A learner's diagnostics (a JSON object), with accessors for what the studies read."""

    values: Mapping[str, Any] = field(default_factory=dict)
    """The diagnostics as the learner's transform gave them (plain JSON types)."""

    @property
    def model(self) -> str:
        """The model the learner chose; ``"identity"`` when it names none (or fell back)."""
        return str(self.values.get("model", "identity"))

    @property
    def fallback_reason(self) -> str | None:
        """Why the learner fell back to the identity; None if it did not."""
        return self.values.get("reason") if "fallback" in self.values else None

    @property
    def inliers(self) -> int:
        """How many correction rows the chosen model kept as inliers (0: none said)."""
        return len(self.values.get("inliers") or [])

    def delta(self, model: str) -> float | None:
        """Δ of ``model``'s fit (``linear``: Eq. 27, m; ``rotation``: Eq. 28); None if unknown."""
        return self.values.get(f"delta_{model}")

    def failure(self, model: str) -> str | None:
        """Why ``model`` could not be fitted; None if it was, or the learner fits no such model."""
        return ((self.values.get("models") or {}).get(model) or {}).get("failure")

    @property
    def chosen_point(self) -> np.ndarray | None:
        """The working point a tool-aware learner chose (TCP frame, m); None if it names none."""
        point = self.values.get("chosen_point")
        return None if point is None else np.asarray(point, dtype=np.float64)


@dataclass(frozen=True)
class CellSetup:
    """How a cell was run: its teacher, what its learner saw and the fit's inputs."""

    teacher: str
    """The teacher that corrected the unit (a profile or ``module:Class``)."""
    tooltip_similar: bool
    """Whether the source and replacement relate their two tasks' tooltips alike (Fig. 10c)."""
    fit_s: float
    """Seconds the learner's ``fit`` took."""
    corrections_s: float
    """Seconds spent collecting the unit's corrections (0 when a saved matrix was reused)."""
    learner_inputs: str | None = None
    """What the learner was shown of the corrections (a level of ``--learner-inputs``)."""
    corrections_total: int | None = None
    """Rows of the correction matrix."""
    corrections_unreachable: int | None = None
    """Rows whose teacher pose the arm could not reach (None: the matrix does not say)."""
    structure: tuple[ConstraintStructure, ...] = ()
    """The corrected rows' structure per constraint type present (NaN where too few rows)."""


@dataclass(frozen=True)
class Outcome:
    """A cell's execution of the transformed plan, scored in the simulated world."""

    score: float
    """The task's raw score (its unit is the task's)."""
    performance: float
    """The score normalized to 0..1."""
    success: bool
    """Whether the execution counts as a success of the environment."""
    steps: int
    """Environment steps executed."""
    diagnostics: Diagnostics
    """What the learner's transform says about its fit."""
    transform_error_mm: float
    """Mean translation error (mm) of the transformed poses against the true transform."""
    transform_error_deg: float
    """Mean rotation error (°) of the transformed poses against the true transform."""
    tooltip_error_keyframes_mm: float | None
    """Largest tooltip distance (mm) at the plan's constrained keyframes (None if none)."""
    tooltip_error_max_mm: float
    """Largest tooltip distance (mm) over the whole plan."""
    tooltip_error_max_at_s: float
    """Plan time (s) of that largest distance."""
    execute_s: float
    """Seconds spent applying the transform and executing the plan."""
    tool_contact_share: float | None = None
    """Share of the contact on the task's objects made by the tool (None: no contact)."""


@dataclass(frozen=True)
class CellRecord:
    """One finished cell: what ``cells.jsonl`` holds per line.

    Exactly one of ``outcome`` (the cell was scored) and ``error`` (it failed) is given.
    """

    cell: Cell
    error: str | None = None
    """Why the cell failed (a traceback, a timeout, a lost worker); None if it was scored."""
    setup: CellSetup | None = None
    """How the cell was run; None when its worker was lost before it got that far."""
    outcome: Outcome | None = None
    """The scored execution; None if the cell failed."""
    video: str | None = None
    """Path of the mp4 its execution was recorded to, if it was."""

    def __post_init__(self) -> None:
        if (self.error is None) == (self.outcome is None):
            raise ValueError("a cell record has either an outcome or an error, not both or none")

    @property
    def key(self) -> str:
        """The cell's key (:attr:`Cell.key`)."""
        return self.cell.key

    @property
    def within(self) -> bool:
        """Whether the corrections came from the demonstrated task itself."""
        return self.cell.within

    @property
    def ok(self) -> bool:
        """Whether the cell was executed and scored."""
        return self.outcome is not None

    @property
    def status(self) -> str:
        """``"ok"`` or ``"failed"`` (:data:`STATUSES`)."""
        return STATUSES[0] if self.ok else STATUSES[1]

    def to_json(self) -> str:
        """The record as one line of ``cells.jsonl`` (no newline): flat, keys sorted."""
        data: dict[str, Any] = {
            "key": self.key,
            **{f.name: getattr(self.cell, f.name) for f in fields(Cell)},
            "within": self.within,
            "status": self.status,
        }
        if self.error is not None:
            data["error"] = self.error
        for part in (self.setup, self.outcome):
            if part is not None:
                data.update(_flat(part))
        if self.video is not None:
            data["video"] = self.video
        return json.dumps(data, sort_keys=True, allow_nan=False)

    @classmethod
    def from_json(cls, line: str | bytes) -> CellRecord:
        """The record on one line of ``cells.jsonl``.

        Raises:
            ValueError: the line is not UTF-8 or JSON, or not a cell record; the message says
                which field is missing, unknown or of the wrong type.
        """
        try:
            data = json.loads(line.decode("utf-8") if isinstance(line, bytes) else line)
        except (UnicodeDecodeError, json.JSONDecodeError) as error:
            raise ValueError(json_error(error)) from error
        if not isinstance(data, dict) or not isinstance(data.get("key"), str):
            raise ValueError("not a JSON object with a string 'key'")
        data = dict(data)
        key, within, status = data.pop("key"), data.pop("within", None), data.pop("status", None)
        cell = Cell(
            **{name: _typed(name, data.pop(name, None), hint) for name, hint in _hints(Cell)}
        )
        if key != cell.key:
            raise ValueError(f"key {key!r} is not the key of its cell's fields ({cell.key!r})")
        if within != cell.within:
            raise ValueError(f"within must be {str(cell.within).lower()} for cell {cell.key!r}")
        if status not in STATUSES:
            raise ValueError(f"status must be one of {', '.join(STATUSES)}; got {status!r}")
        failed = status == "failed"
        error = _typed("error", data.pop("error", None), str if failed else None)
        outcome = _part(Outcome, data, required=not failed)
        if failed and outcome is not None:
            raise ValueError("a failed record has no outcome fields (score, performance, ...)")
        setup = _part(CellSetup, data, required=False)
        video = _typed("video", data.pop("video", None), str | None)
        if data:
            raise ValueError(f"unknown field(s): {', '.join(sorted(data))}")
        return cls(cell, error, setup, outcome, video)


def json_error(error: ValueError) -> str:
    """What is wrong with text that did not decode or parse, with where."""
    if isinstance(error, json.JSONDecodeError):
        return f"invalid JSON at line {error.lineno} column {error.colno}: {error.msg}"
    if isinstance(error, UnicodeDecodeError):
        return f"invalid UTF-8 at byte {error.start}"
    return str(error)


@functools.cache
def _hints(cls: type) -> tuple[tuple[str, Any], ...]:
    """``cls``'s fields and their types, in order."""
    hints = typing.get_type_hints(cls)
    return tuple((f.name, hints[f.name]) for f in fields(cls))


def _flat(part: CellSetup | Outcome) -> dict[str, Any]:
    """A part's fields as JSON columns."""
    data: dict[str, Any] = {}
    for name, _ in _hints(type(part)):
        value = getattr(part, name)
        if isinstance(value, Diagnostics):
            data[name] = dict(value.values)
        elif name == "structure":
            for entry in value:
                for column in fields(entry)[1:]:
                    number = getattr(entry, column.name)
                    missing = isinstance(number, float) and math.isnan(number)
                    data[f"{STRUCTURE_PREFIX}{entry.constraint}_{column.name}"] = (
                        None if missing else number
                    )
        else:
            data[name] = value
    return data


def _part(cls: type, data: dict[str, Any], required: bool) -> Any:
    """Pop ``cls``'s fields from ``data`` and build it; None if it has none and is optional."""
    names = [name for name, _ in _hints(cls)]
    structure = (
        sorted(k for k in data if k.startswith(STRUCTURE_PREFIX)) if "structure" in names else []
    )
    if not required and not structure and not any(name in data for name in names):
        return None
    values = {}
    for f, (name, hint) in zip(fields(cls), _hints(cls), strict=True):
        if name == "structure":
            values[name] = _structure({k: data.pop(k) for k in structure})
        elif name in data:
            value = data.pop(name)
            if hint is Diagnostics:
                if not isinstance(value, dict):
                    raise ValueError(f"diagnostics must be a JSON object; got {value!r}")
                values[name] = Diagnostics(value)
            else:
                values[name] = _typed(name, value, hint)
        elif f.default is MISSING and f.default_factory is MISSING:
            raise ValueError(f"{name} is missing")
    return cls(**values)


def _structure(columns: dict[str, Any]) -> tuple[ConstraintStructure, ...]:
    """``structure_<constraint>_<field>`` columns as the structure per constraint type."""
    measures = _hints(ConstraintStructure)[1:]
    by_constraint: dict[str, dict[str, Any]] = {}
    for column, value in columns.items():
        constraint, _, name = column[len(STRUCTURE_PREFIX) :].partition("_")
        if constraint not in CONSTRAINTS or name not in dict(measures):
            raise ValueError(f"unknown field {column!r}")
        by_constraint.setdefault(constraint, {})[name] = value
    result = []
    for constraint in (c for c in CONSTRAINTS if c in by_constraint):
        given = by_constraint[constraint]
        values = {}
        for name, hint in measures:
            column = f"{STRUCTURE_PREFIX}{constraint}_{name}"
            if name not in given:
                raise ValueError(f"{column} is missing")
            value = _typed(column, given[name], hint | None if hint is float else hint)
            values[name] = float("nan") if value is None else value
        result.append(ConstraintStructure(constraint, **values))
    return tuple(result)


_KINDS = {float: "a finite number", int: "an integer", bool: "true or false", str: "a string"}


def _typed(name: str, value: Any, hint: Any) -> Any:
    """``value`` if it has the type ``hint`` (``T`` or ``T | None``; None: must be null)."""
    options = typing.get_args(hint) if isinstance(hint, types.UnionType) else (hint,)
    if value is None:
        if type(None) in options or hint is None:
            return None
        raise ValueError(f"{name} is missing")
    for option in options:
        if option is float and isinstance(value, (int, float)) and not isinstance(value, bool):
            if math.isfinite(value):
                return float(value)
        elif option is int and isinstance(value, int) and not isinstance(value, bool):
            return value
        elif option in (bool, str) and isinstance(value, option):
            return value
    kinds = " or ".join(_KINDS.get(option, "null") for option in options if option is not None)
    raise ValueError(f"{name} must be {kinds or 'absent'}; got {value!r}")
