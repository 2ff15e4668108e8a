"""The correction matrix (paper Eq. 2): K pairs of original and corrected EE poses.

Row ``i`` pairs the EE pose the arm attempted at keyframe ``i`` with the replacement tool
(``original``, C_a^i) and the pose the teacher confirmed (``corrected``, C_b^i).  Poses are
``[x, y, z, qw, qx, qy, qz]`` in the world frame.  The metadata says where the matrix came
from and what each keyframe constrains, so that learners and reports can use it.

A matrix is immutable, validated on construction, and saved as one ``.npz`` file (the
arrays plus a JSON metadata string); :func:`CorrectionMatrix.load` returns a bit-exact
copy and validates the file like the constructor does.
"""

from __future__ import annotations

import copy
import json
import os
import tempfile
import zipfile
from collections.abc import Mapping
from dataclasses import KW_ONLY, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike

from tooltransfer_env import geometry as geo
from tooltransfer_env.geometry import Array
from tooltransfer_env.tasks.base import CONSTRAINTS
from tooltransfer_env.validation import check_choice

FILE_FORMAT = "tooltransfer_env.CorrectionMatrix"
FILE_VERSION = 1
UNCHANGED = 1e-12
"""A pose difference below this (m; quaternion vector part) is no correction."""
_ARRAY_FIELDS = ("original", "corrected", "keyframe_times", "corrected_mask", "reachable")


def matrix_file_name(task: str, source_tool: str, replacement_tool: str, seed: int) -> str:
    """The file name of the correction matrix of one (task, source, replacement, seed).

    ``<task>_<source>_<replacement>_seed<seed>.npz``: what the grid saves in ``corrections/``,
    ``tooltransfer-teach`` writes by default and the competence study saves under ``--out``.
    """
    return f"{task}_{source_tool}_{replacement_tool}_seed{seed}.npz"


def _frozen(array: np.ndarray) -> np.ndarray:
    array.setflags(write=False)
    return array


def _poses(value: ArrayLike, what: str) -> Array:
    poses = np.array(value, dtype=np.float64)  # a copy: the matrix owns its arrays
    if poses.ndim != 2 or poses.shape[1] != geo.POSE_SIZE or poses.shape[0] < 1:
        raise ValueError(f"{what} poses must have shape (K, 7) with K >= 1; got {poses.shape}")
    bad_rows = np.flatnonzero(~np.all(np.isfinite(poses), axis=1))
    if bad_rows.size:
        raise ValueError(f"{what} poses contain NaN or inf in rows {bad_rows.tolist()}")
    geo.as_unit_quat(poses[:, 3:], f"{what} quaternions")
    return _frozen(poses)


def _per_keyframe(value: ArrayLike | None, count: int, dtype: type, what: str) -> Array | None:
    if value is None:
        return None
    raw = np.asarray(value)
    if raw.shape != (count,):
        raise ValueError(f"{what} must have shape ({count},), one per keyframe; got {raw.shape}")
    if dtype is bool and raw.dtype != np.bool_:
        raise ValueError(f"{what} must be booleans; got dtype {raw.dtype}")
    return _frozen(np.array(raw, dtype=dtype))


def _canonical_json(value: Any, what: str) -> Any:
    """Round-trip ``value`` through JSON, so that a saved and loaded copy compares equal."""
    try:
        return json.loads(json.dumps(value, allow_nan=False))
    except (TypeError, ValueError) as error:
        raise ValueError(f"{what} must be JSON-serializable: {error}") from error


@dataclass(frozen=True, eq=False)
class CorrectionMatrix:
    """K corrections: original and corrected EE poses plus where they came from.

    Args:
        original: ``(K, 7)`` attempted EE poses C_a (unit quaternions within 1e-6).
        corrected: ``(K, 7)`` confirmed EE poses C_b.
        task: the task the corrections were given on.
        source_tool: the tool the task was demonstrated with.
        replacement_tool: the tool the arm held while being corrected.
        keyframe_times: ``(K,)`` non-decreasing keyframe times (s), or None if unknown.
        corrected_mask: ``(K,)`` bool, True where the teacher moved the arm; None if unknown.
        constraints: K labels from :data:`CONSTRAINTS`, or None if unknown.
        reachable: ``(K,)`` bool, False where the teacher's ideal pose was out of reach and
            the nearest reachable pose was confirmed instead; None if unknown.
        teacher: the teacher's settings (JSON-serializable).
        seed: the seed the corrections were collected with, or None.

    Raises:
        ValueError: on wrong shapes, NaN/inf, non-unit quaternions, K = 0, metadata whose
            length is not K, unknown constraint labels, or non-JSON teacher settings.
    """

    original: Array
    corrected: Array
    _: KW_ONLY
    task: str = ""
    source_tool: str = ""
    replacement_tool: str = ""
    keyframe_times: Array | None = None
    corrected_mask: Array | None = None
    constraints: tuple[str, ...] | None = None
    reachable: Array | None = None
    teacher: dict[str, Any] = field(default_factory=dict)
    seed: int | None = None

    def __post_init__(self) -> None:
        original = _poses(self.original, "original")
        corrected = _poses(self.corrected, "corrected")
        if original.shape != corrected.shape:
            raise ValueError(
                f"original and corrected must have the same number of keyframes; "
                f"got {original.shape[0]} and {corrected.shape[0]}"
            )
        count = original.shape[0]
        times = _per_keyframe(self.keyframe_times, count, float, "keyframe_times")
        if times is not None and not (np.all(np.isfinite(times)) and np.all(np.diff(times) >= 0)):
            raise ValueError(f"keyframe_times must be finite and non-decreasing; got {times}")
        constraints = self.constraints
        if constraints is not None:
            if (
                isinstance(constraints, str)
                or np.ndim(constraints) != 1
                or len(constraints) != count
            ):
                raise ValueError(f"constraints must be a sequence of {count} labels")
            constraints = tuple(
                check_choice("constraint label", str(label), CONSTRAINTS) for label in constraints
            )
        for name in ("task", "source_tool", "replacement_tool"):
            if not isinstance(getattr(self, name), str):
                raise ValueError(f"{name} must be a string; got {getattr(self, name)!r}")
        seed = self.seed
        if seed is not None:
            if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
                raise ValueError(f"seed must be an int or None; got {seed!r}")
            seed = int(seed)
        if not isinstance(self.teacher, Mapping):
            raise ValueError(f"teacher settings must be a dict; got {type(self.teacher).__name__}")
        teacher = _canonical_json(dict(self.teacher), "teacher settings")
        values = {
            "original": original,
            "corrected": corrected,
            "keyframe_times": times,
            "corrected_mask": _per_keyframe(self.corrected_mask, count, bool, "corrected_mask"),
            "constraints": constraints,
            "reachable": _per_keyframe(self.reachable, count, bool, "reachable"),
            "teacher": teacher,
            "seed": seed,
        }
        for name, value in values.items():
            object.__setattr__(self, name, value)

    def __len__(self) -> int:
        """The number of corrections K."""
        return self.original.shape[0]

    def changed_rows(self) -> Array:
        """``(K,)`` bool: True where the confirmed pose differs from the attempted one.

        A difference below :data:`UNCHANGED` (m on the translation, on the quaternion vector
        part of the relative rotation) is no change.
        """
        translation = self.corrected[:, :3] - self.original[:, :3]
        rotation = geo.multiply(geo.conjugate(self.original[:, 3:]), self.corrected[:, 3:])
        return np.any(np.abs(translation) >= UNCHANGED, axis=1) | np.any(
            np.abs(rotation[:, 1:]) >= UNCHANGED, axis=1
        )

    def corrected_rows(self) -> Array:
        """``(K,)`` bool: the keyframes the teacher corrected.

        ``corrected_mask`` where the matrix has it; otherwise the rows whose pose changed
        (:meth:`changed_rows`), e.g. for a matrix made by hand.
        """
        return self.changed_rows() if self.corrected_mask is None else self.corrected_mask

    def metadata(self) -> dict[str, Any]:
        """Everything except the arrays, as a JSON-serializable dict."""
        return {
            "task": self.task,
            "source_tool": self.source_tool,
            "replacement_tool": self.replacement_tool,
            "constraints": None if self.constraints is None else list(self.constraints),
            "teacher": copy.deepcopy(self.teacher),
            "seed": self.seed,
        }

    def equals(self, other: object) -> bool:
        """Bit-exact equality: same arrays (dtype, shape, bytes) and same metadata."""
        if not isinstance(other, CorrectionMatrix):
            return False
        for name in _ARRAY_FIELDS:
            mine, theirs = getattr(self, name), getattr(other, name)
            if (mine is None) != (theirs is None):
                return False
            if mine is not None and (
                mine.dtype != theirs.dtype
                or mine.shape != theirs.shape
                or mine.tobytes() != theirs.tobytes()
            ):
                return False
        return self.metadata() == other.metadata()

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, CorrectionMatrix):
            return NotImplemented
        return self.equals(other)

    def save(self, path: str | os.PathLike[str]) -> Path:
        """Write the matrix to ``path`` (one ``.npz`` file) atomically; return the path.

        The file is written to a temporary file in the same directory and moved into place
        with ``os.replace``, so a failed save leaves neither a partial file nor a damaged
        previous version.  The file gets the mode ``open`` gives a new file under the user's
        umask (``mkstemp`` alone would leave it 0600).
        """
        path = Path(path)
        arrays = {
            name: getattr(self, name) for name in _ARRAY_FIELDS if getattr(self, name) is not None
        }
        header = {"format": FILE_FORMAT, "version": FILE_VERSION, **self.metadata()}
        arrays["metadata"] = np.array(json.dumps(header, sort_keys=True))
        handle, temporary = tempfile.mkstemp(
            prefix=f".{path.name}.", suffix=".tmp", dir=path.parent
        )
        try:
            with os.fdopen(handle, "wb") as stream:
                np.savez(stream, **arrays)
                stream.flush()
                os.fsync(stream.fileno())
            os.chmod(temporary, 0o666 & ~_umask())
            os.replace(temporary, path)
        except BaseException:
            Path(temporary).unlink(missing_ok=True)
            raise
        return path

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> CorrectionMatrix:
        """Read a matrix written by :meth:`save`, validating it like the constructor.

        Raises:
            FileNotFoundError: if ``path`` does not exist.
            ValueError: if the file is truncated, corrupt, not a correction-matrix file, or
                holds invalid values (e.g. non-unit quaternions).
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"no correction-matrix file at {path}")
        unreadable = f"{path} is not a readable correction-matrix file (truncated or corrupt?)"
        try:
            loaded = np.load(path, allow_pickle=False)
        except (zipfile.BadZipFile, EOFError, OSError, ValueError) as error:
            raise ValueError(f"{unreadable}: {error}") from error
        if not isinstance(loaded, np.lib.npyio.NpzFile):
            raise ValueError(
                f"{path} holds one array of shape {np.shape(loaded)} (a .npy file), not a "
                "correction matrix, which is the .npz that CorrectionMatrix.save writes; for "
                "(K, 7) arrays of poses, build CorrectionMatrix(original, corrected, ...)"
            )
        try:
            with loaded as archive:
                arrays = {name: archive[name] for name in archive.files}
        except (zipfile.BadZipFile, EOFError, OSError, ValueError, KeyError) as error:
            raise ValueError(f"{unreadable}: {error}") from error
        try:
            header = json.loads(str(arrays.pop("metadata")))
            if header.pop("format") != FILE_FORMAT or header.pop("version") != FILE_VERSION:
                raise ValueError(f"expected format {FILE_FORMAT!r} version {FILE_VERSION}")
            if set(arrays) - set(_ARRAY_FIELDS):
                raise ValueError(f"unexpected arrays {sorted(set(arrays) - set(_ARRAY_FIELDS))}")
            constraints = header.pop("constraints")
            return cls(
                **arrays,
                **header,
                constraints=None if constraints is None else tuple(constraints),
            )
        except (KeyError, TypeError, ValueError, AttributeError) as error:
            raise ValueError(f"{path} is not a valid correction-matrix file: {error}") from error


def _umask() -> int:
    """The process's umask, read without changing it where Linux tells it (``/proc``).

    ``os.umask`` can only be read by setting it, which for a moment would give files that
    other threads create (the teaching app's server) the wrong mode.
    """
    try:
        for line in Path("/proc/self/status").read_text().splitlines():
            if line.startswith("Umask:"):
                return int(line.split()[1], 8)
    except (OSError, ValueError, IndexError):
        pass
    mask = os.umask(0o022)
    os.umask(mask)
    return mask
