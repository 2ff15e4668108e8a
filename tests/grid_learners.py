"""Learners that tests pass to the benchmark grid by ``module:Class``."""

from tooltransfer_env.learners import RigidOffsetTransform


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
