"""The trial-and-error track: a learner may practise on the target task, B rollouts at most.

The paper's premise is that the robot gets no practice with the new tool on the target task:
it transfers from corrections alone.  The trial-and-error track lifts that premise, under a
stated budget, so learners that search can be compared with each other, apart from the main
tables.  A *trial learner* has

``fit_with_trials(corrections, context, sandbox) -> ToolTransform``

(:func:`takes_trials`).  :meth:`Sandbox.try_transform` executes a candidate transform on the
target task with the replacement tool and reports how it did (:class:`Trial`), at most
:attr:`Sandbox.budget` times.  Each practice rollout is a fresh episode: its own seed, drawn
apart from the scored episode's (:func:`practice_seeds`), so the objects lie elsewhere, and the
source's plan is demonstrated for that layout before the transform is applied.  The scored
execution comes after ``fit_with_trials`` returns, on the cell's own episode, which the
sandbox never runs.

Example, with a stand-in rollout (the benchmark grid's executes in MuJoCo)::

    >>> from tooltransfer_env.learners import IdentityTransform
    >>> from tooltransfer_env.learners.sandbox import Sandbox, Trial
    >>> sandbox = Sandbox(2, lambda transform, seed: Trial(0.5, False), seeds=(11, 12))
    >>> sandbox.try_transform(IdentityTransform()).performance
    0.5
    >>> sandbox.remaining
    1
"""

from __future__ import annotations

import inspect
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from tooltransfer_env.learners import ToolTransform

SANDBOX_STREAM = 0x5A4D
"""Mixed into the practice episodes' seeds, so they are independent of every scored one."""


@dataclass(frozen=True)
class Trial:
    """How a practice rollout went, read from the simulated world at its end."""

    performance: float
    """The task's metric normalized to 0..1 (the paper's)."""
    success: bool
    """The env's ``info["success"]``: the task done, mostly by the tool."""


def practice_seeds(seed: int, budget: int) -> tuple[int, ...]:
    """The episode seeds of a cell's ``budget`` practice rollouts (none is a scored seed's).

    Drawn from ``(seed, SANDBOX_STREAM)`` as 63-bit integers, so they do not collide with
    the small seeds the grid scores on.
    """
    state = np.random.SeedSequence((seed, SANDBOX_STREAM)).generate_state(budget, np.uint64)
    return tuple(int(value >> np.uint64(1)) for value in state)


class BudgetSpent(RuntimeError):
    """A trial learner asked for more rollouts than its budget."""


class Sandbox:
    """Practice rollouts of candidate transforms on the target task, counted.

    Args:
        budget: most rollouts ``try_transform`` runs (B >= 1).
        rollout: executes a transform in the episode of the given seed and reports it.
        seeds: one episode seed per rollout (``len(seeds) >= budget``).
    """

    def __init__(
        self, budget: int, rollout: Callable[[ToolTransform, int], Trial], seeds: Sequence[int]
    ) -> None:
        if isinstance(budget, bool) or not isinstance(budget, int) or budget < 1:
            raise ValueError(f"a sandbox budget is an integer >= 1; got {budget!r}")
        if len(seeds) < budget:
            raise ValueError(f"{budget} rollouts need {budget} seeds; got {len(seeds)}")
        self.budget = budget
        self._rollout = rollout
        self._seeds = tuple(seeds)
        self.trials: list[Trial] = []
        """Every rollout's outcome so far, in order."""

    @property
    def remaining(self) -> int:
        """Rollouts left."""
        return self.budget - len(self.trials)

    def try_transform(self, transform: ToolTransform) -> Trial:
        """Execute ``transform`` in the next practice episode.

        Raises:
            BudgetSpent: the budget is used up.
        """
        if self.remaining <= 0:
            raise BudgetSpent(f"the sandbox's budget of {self.budget} rollouts is spent")
        trial = self._rollout(transform, self._seeds[len(self.trials)])
        self.trials.append(trial)
        return trial


def takes_trials(learner: object) -> bool:
    """Whether ``learner`` has ``fit_with_trials(corrections, context, sandbox)``."""
    method = getattr(learner, "fit_with_trials", None)
    if not callable(method):
        return False
    try:
        inspect.signature(method).bind(None, None, None)
    except (TypeError, ValueError):
        return False
    return True
