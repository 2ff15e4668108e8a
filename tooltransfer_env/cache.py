"""The user cache: where results that are pure functions of their inputs are kept on disk.

CoACD decompositions of user meshes (``meshes/``), generated family tools (``families/``)
and DMP plans (``plans/``) are each stored under a sha256 of everything that makes them,
so a second process, run or test asks for the same thing and reads it instead of redoing it.
The directory is ``$TOOLTRANSFER_CACHE``, else ``$XDG_CACHE_HOME/tooltransfer_env``, else
``~/.cache/tooltransfer_env``; deleting it at any time only costs the recomputation.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

CACHE_ENV = "TOOLTRANSFER_CACHE"


def cache_dir() -> Path:
    """The user cache directory (not created here)."""
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(base) / "tooltransfer_env"


@contextlib.contextmanager
def cache_at(path: Path) -> Iterator[None]:
    """Point this process, and the processes it starts, at the user cache ``path`` for a while."""
    before = os.environ.get(CACHE_ENV)
    os.environ[CACHE_ENV] = str(path)
    try:
        yield
    finally:
        if before is None:
            del os.environ[CACHE_ENV]
        else:
            os.environ[CACHE_ENV] = before
