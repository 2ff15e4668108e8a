"""Argument checks shared by the package, with errors that say how to fix the call."""

from __future__ import annotations

import importlib
import os
import tempfile
from collections.abc import Iterable
from pathlib import Path


def check_choice(kind: str, value: str, options: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``options``; otherwise raise a ``ValueError``.

    The message names the kind of thing and lists every valid option, e.g.
    ``unknown tool 'spoon'; valid tools: hammer, mug, ...``.
    """
    options = sorted(options)
    if value not in options:
        raise ValueError(f"unknown {kind} {value!r}; valid {kind}s: {', '.join(options)}")
    return value


def load_class_instance(spec: str, kind: str, valid: str) -> object:
    """Instantiate the class named ``"module:Class"`` without arguments, for a user plug-in.

    ``kind`` names what is loaded (``"learner"``, ``"teacher"``) and ``valid`` lists the
    built-in options; both go into every error message.

    Raises:
        ValueError: not of the form ``module:Class``, unimportable module, missing class, or a
            class that cannot be built without arguments.
    """
    module_name, colon, class_name = spec.partition(":")
    if not colon or not module_name or not class_name:
        raise ValueError(f"unknown {kind} {spec!r}; {valid}")
    try:
        module = importlib.import_module(module_name)
    except ImportError as error:
        raise ValueError(
            f"cannot import {module_name!r} for {kind} {spec!r}: {error}; {valid}"
        ) from error
    if not hasattr(module, class_name):
        raise ValueError(f"module {module_name!r} has no {class_name!r}; {valid}")
    try:
        return getattr(module, class_name)()
    except TypeError as error:
        raise ValueError(f"cannot build {spec!r} without arguments: {error}; {valid}") from error


def _probe(folder: Path, option: str, path: Path) -> None:
    """Write and remove a file in ``folder``: the only test of writability that holds for root."""
    try:
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        raise ValueError(
            f"cannot write into {folder} ({option} {path}): {error.strerror or error}; give a "
            "place you can write"
        ) from None


def _below_a_file(path: Path, option: str) -> None:
    for parent in path.parents:
        if parent.exists():
            if not parent.is_dir():
                raise ValueError(f"{option} {path} lies below {parent}, which is a file")
            return


def check_output_dir(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Make sure folder ``path`` can be written into before any work; create it if missing.

    Raises:
        ValueError: ``path`` is a file, lies below a file, or cannot be created or written.
    """
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise ValueError(f"{option} {path} is a file; give a folder (created if missing)")
    _below_a_file(path, option)
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        raise ValueError(
            f"cannot create {option} {path}: {error.strerror or error}; give a place you can write"
        ) from None
    _probe(path, option, path)
    return path


def check_output_file(path: str | os.PathLike[str], option: str = "--out") -> Path:
    """Make sure file ``path`` can be written before any work (its folder must exist).

    Raises:
        ValueError: ``path`` is a folder, its folder is missing or is a file, or it cannot be
            written there.
    """
    path = Path(path)
    folder = path.parent
    if path.is_dir():
        raise ValueError(f"{option} {path} is a folder; give a file name")
    _below_a_file(path, option)
    if not folder.is_dir():
        raise ValueError(
            f"{option} {path}: folder {folder} does not exist; create it first or give another path"
        )
    _probe(folder, option, path)
    return path


def check_seed(seed: int, option: str = "--seed") -> int:
    """``seed`` if it is an integer >= 0 (what NumPy's generators and ``reset`` take)."""
    if isinstance(seed, bool) or not isinstance(seed, int) or seed < 0:
        raise ValueError(f"{option} must be an integer >= 0; got {seed!r}")
    return seed
