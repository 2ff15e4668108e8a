"""The trial-and-error sandbox: a counted budget, practice episodes apart from scored ones."""

import pytest

from tooltransfer_env.baselines import SurfaceSearch, ToolAwareTransfer
from tooltransfer_env.learners import IdentityTransform
from tooltransfer_env.learners.sandbox import (
    BudgetSpent,
    Sandbox,
    Trial,
    practice_seeds,
    takes_trials,
)


def test_the_sandbox_runs_at_most_its_budget_of_rollouts_each_in_its_own_episode():
    seen = []

    def rollout(transform, seed):
        seen.append(seed)
        return Trial(0.25 * len(seen), False)

    sandbox = Sandbox(3, rollout, practice_seeds(7, 3))
    outcomes = [sandbox.try_transform(IdentityTransform()).performance for _ in range(3)]
    assert outcomes == [0.25, 0.5, 0.75]
    assert sandbox.remaining == 0
    assert seen == list(practice_seeds(7, 3))
    with pytest.raises(BudgetSpent, match="budget of 3 rollouts is spent"):
        sandbox.try_transform(IdentityTransform())
    assert len(seen) == 3  # the refused rollout never ran


def test_practice_seeds_are_reproducible_distinct_and_never_a_scored_seed():
    seeds = practice_seeds(0, 10)
    assert seeds == practice_seeds(0, 10)
    assert practice_seeds(0, 3) == seeds[:3]  # a larger budget extends the same episodes
    assert len(set(seeds)) == 10
    assert set(seeds).isdisjoint(practice_seeds(1, 10))
    assert min(seeds) > 10_000  # far from the grid's scored seeds 0, 1, 2, ...


@pytest.mark.parametrize("budget", [0, -1, 1.5, True, "3"])
def test_a_sandbox_budget_is_a_positive_integer(budget):
    with pytest.raises(ValueError, match="integer >= 1"):
        Sandbox(budget, lambda transform, seed: Trial(0.0, False), practice_seeds(0, 5))


def test_takes_trials_reads_fit_with_trials():
    class TwoArguments:
        def fit_with_trials(self, corrections, context):
            return None

    assert takes_trials(SurfaceSearch())
    assert not takes_trials(ToolAwareTransfer())
    assert not takes_trials(TwoArguments())  # no sandbox parameter
