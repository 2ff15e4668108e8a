"""Argument checks shared by the package, with errors that say how to fix the call."""

from __future__ import annotations

import argparse
import importlib
from collections.abc import Callable, Iterable


def check_choice(kind: str, value: str, options: Iterable[str]) -> str:
    """Return ``value`` if it is one of ``options``; otherwise raise a ``ValueError``.

    The message names the kind of thing and lists every valid option, e.g.
    ``unknown tool 'spoon'; valid tools: hammer, mug, ...``.
    """
    options = sorted(options)
    if value not in options:
        raise ValueError(f"unknown {kind} {value!r}; valid {kind}s: {', '.join(options)}")
    return value


def choice_list(kind: str, options: Iterable[str]) -> Callable[[str], tuple[str, ...]]:
    """An argparse ``type``: a comma-separated list, each one of ``options``.

    An unknown name fails with :func:`check_choice`'s message, which lists the valid ones.
    """
    options = tuple(options)

    def parse(text: str) -> tuple[str, ...]:
        try:
            return tuple(check_choice(kind, name, options) for name in text.split(","))
        except ValueError as error:
            raise argparse.ArgumentTypeError(str(error)) from None

    return parse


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
