"""Argument checks shared by the package, with errors that say how to fix the call."""

from __future__ import annotations

from collections.abc import Iterable


def check_choice(kind: str, value: str, options: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``options``; otherwise raise a ``ValueError``.

    The message names the kind of thing and lists every valid option, e.g.
    ``unknown tool 'spoon'; valid tools: hammer, mug, ...``.
    """
    options = sorted(options)
    if value not in options:
        raise ValueError(f"unknown {kind} {value!r}; valid {kind}s: {', '.join(options)}")
    return value
