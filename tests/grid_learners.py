"""Learners that tests pass to the benchmark grid by ``module:Class``."""

import os
import tempfile
import time
from pathlib import Path

from tooltransfer_env.learners import RigidOffsetTransform

GATE = "TOOLTRANSFER_TEST_GATE"
"""Names the folder whose token files let :class:`Gated` fits return."""


class LastCorrection:
    """A user's learner: the EE-frame offset of the last correction, C_a⁻¹ ∘ C_b."""

    def fit(self, corrections):
        return RigidOffsetTransform(RigidOffsetTransform.offsets(corrections)[-1])


class Broken:
    """A learner whose fit raises."""

    def fit(self, corrections):
        raise RuntimeError("this learner is broken on purpose")


class BareTransform:
    """A user's learner whose transform has ``apply`` only (no diagnostics)."""

    def fit(self, corrections):
        offset = RigidOffsetTransform.offsets(corrections)[-1]

        class Shift:
            def apply(self, poses):
                return RigidOffsetTransform(offset).apply(poses)

        return Shift()


class ForgotReturn:
    """A learner whose fit forgets its ``return`` (gives None)."""

    def fit(self, corrections):
        RigidOffsetTransform(RigidOffsetTransform.offsets(corrections)[-1])


class NotATransform:
    """A learner whose fit returns an array instead of a transform."""

    def fit(self, corrections):
        return RigidOffsetTransform.offsets(corrections)[-1]


class NaNPoses:
    """A learner whose transform's apply gives NaN poses."""

    def fit(self, corrections):
        class Broken:
            def apply(self, poses):
                return poses * float("nan")

        return Broken()


class Hangs:
    """A learner whose fit never returns (stands in for a deadlock)."""

    def fit(self, corrections):
        import time

        while True:
            time.sleep(1)


class KillsWorker:
    """A learner whose fit kills its process (stands in for a segfault in native code)."""

    def fit(self, corrections):
        import os

        os._exit(3)


class Gated:
    """A correct learner whose fit returns once the test hands it a token (see :func:`admit`).

    Each fit takes one file ``token-*`` from the folder ``$TOOLTRANSFER_TEST_GATE``, waiting
    until there is one, so the test decides when each unit's cells are done and a Ctrl-C or a
    kill lands on a busy worker.
    """

    def fit(self, corrections):
        gate = Path(os.environ[GATE])
        while True:
            for token in sorted(gate.glob("token-*")):
                try:
                    token.unlink()
                except FileNotFoundError:  # another worker took it
                    continue
                return RigidOffsetTransform(RigidOffsetTransform.offsets(corrections)[-1])
            time.sleep(0.05)


def admit(gate: Path, fits: int) -> None:
    """Let ``fits`` more :class:`Gated` fits return."""
    gate.mkdir(exist_ok=True)
    for _ in range(fits):
        handle, _ = tempfile.mkstemp(prefix="token-", dir=gate)
        os.close(handle)


class ContextBroken:
    """A context-taking learner whose fit raises."""

    def fit(self, corrections, context):
        raise RuntimeError(f"context learner broken on purpose (same task: {context.same_task})")


class ContextNaN:
    """A context-taking learner whose transform's apply gives NaN poses."""

    def fit(self, corrections, context):
        return NaNPoses().fit(corrections)


class ContextNotATransform:
    """A context-taking learner whose fit returns a string."""

    def fit(self, corrections, context):
        return "a string"


class ContextTargetTask:
    """A context-taking learner that records whether it was told the tasks are the same."""

    def fit(self, corrections, context):
        transform = LastCorrection().fit(corrections)
        transform.diagnostics["same_task"] = context.same_task
        transform.diagnostics["demonstration_s"] = float(context.demonstration.times[-1])
        transform.diagnostics["contacts"] = len(context.contacts.points)
        return transform


class Cheater:
    """A learner that looks for the answer in everything it is handed (see test_learner_view)."""

    def fit(self, corrections, context):
        from learner_inputs import names_found

        transform = LastCorrection().fit(corrections)
        transform.diagnostics["found"] = sorted(names_found(corrections) | names_found(context))
        transform.diagnostics["corrected_tasks"] = len(context.corrected_tasks)
        return transform


class Overspends:
    """A trial learner that keeps practising past its budget."""

    def fit(self, corrections):
        return LastCorrection().fit(corrections)

    def fit_with_trials(self, corrections, context, sandbox):
        transform = LastCorrection().fit(corrections)
        while True:  # stopped only by the sandbox's BudgetSpent
            sandbox.try_transform(transform)
