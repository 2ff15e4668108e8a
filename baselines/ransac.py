"""RANSAC as the paper uses it (Sec. 4.1 and 4.2.1; Fischler & Bolles 1981, its ref. 11).

Each of ``k`` iterations (Eq. 5) fits a model to ``n`` randomly sampled corrections, takes
as inliers the sample plus every other correction whose error is below ``ε``, keeps the
iteration if the inliers are at least a fraction ``d`` of all corrections, and refits the
model on the inliers.  The refit whose median error over *all* corrections is lowest wins
(least median of squares, Rousseeuw 1984; with d = 0.5 it is the error of the worst of the
best half).  Finally the winner is re-estimated on all corrections within ε of it, until
its inlier set stops changing (at most :data:`FINAL_REFITS` times).

Choices where the paper is ambiguous:

* Sec. 4.1 says the inliers must be a ratio "> d" of the dataset and Sec. 4.2.1 calls d a
  ratio "between inlier and outlier data points"; we use *inliers / K ≥ d*.
* Which iteration wins is not stated ("each iteration calculates the total error over all
  data points fitting that iteration's model").  Measured on 100 synthetic matrices each
  (K = 10, 1 mm / 0.5° noise): scoring by the inliers' mean error (as the SciPy Cookbook's
  RANSAC does) lets a tight cluster with a wrong line win - the linear model's mean
  translation was up to 43 mm off on clean data; scoring by inlier count, or by MSAC's
  ``Σ min(error, ε)``, lets the loose rotational ε = 0.25 admit outliers by biasing the
  centre - up to 70 mm off with 30 % outliers.  The median score gave at most 1.3 mm and
  7 mm on the same matrices.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass
from typing import Generic, Protocol, TypeVar

import numpy as np
from numpy.typing import NDArray

CONFIDENCE = 0.99
"""p in Eq. 5: the probability that at least one sample is free of outliers."""
INLIER_RATIO = 0.5
"""w in Eq. 5: the assumed fraction of inliers."""
MIN_INLIER_FRACTION = 0.5
"""d (Sec. 4.2.1): the fraction of corrections a model's inliers must reach."""
FINAL_REFITS = 5
"""Most re-estimations of the winner on all its inliers (the set usually settles in 1-2)."""

Parameters = TypeVar("Parameters")


def iterations(sample_size: int, confidence: float = CONFIDENCE, w: float = INLIER_RATIO) -> int:
    """Eq. 5, ``k = log(1 − p) / log(1 − wⁿ)``, rounded up (17 for n = 2, 35 for n = 3)."""
    return math.ceil(math.log(1.0 - confidence) / math.log(1.0 - w**sample_size))


class DegenerateSampleError(Exception):
    """Raised by a model's ``fit`` when the sampled corrections do not determine it."""


class RansacModel(Protocol[Parameters]):
    """What RANSAC needs from a tool transform model."""

    sample_size: int
    """n: corrections per sample."""
    threshold: float
    """ε: an inlier's error is below it."""

    def fit(self, indices: NDArray[np.intp]) -> Parameters:
        """Fit parameters to the corrections ``indices``; raise DegenerateSampleError."""
        ...

    def errors(self, parameters: Parameters) -> NDArray[np.float64]:
        """The error of every correction (``(K,)``) under ``parameters``."""
        ...


@dataclass(frozen=True)
class RansacResult(Generic[Parameters]):
    """The winning model, its inliers and how the search went."""

    parameters: Parameters
    inliers: NDArray[np.intp]
    mean_error: float
    """Mean error of the inliers under ``parameters``."""
    iterations: int
    consensus_iterations: int
    """Iterations whose inliers reached the fraction d and refitted."""


@dataclass(frozen=True)
class RansacFailure:
    """Why no model was found."""

    reason: str
    iterations: int


def _summary(reasons: Counter[str]) -> str:
    return "; ".join(f"{reason} ({times}×)" for reason, times in reasons.most_common())


@dataclass(frozen=True)
class _Fit(Generic[Parameters]):
    parameters: Parameters
    inliers: NDArray[np.intp]
    errors: NDArray[np.float64]
    """Errors of all corrections under ``parameters``."""
    median_error: float
    """Their median: the score that picks the winner (computed once per inlier set)."""


def _refit(model: RansacModel[Parameters], inliers: NDArray[np.intp]) -> _Fit[Parameters] | str:
    """Fit ``inliers`` again, or say why that failed."""
    try:
        parameters = model.fit(inliers)
    except DegenerateSampleError as error:
        return f"refit: {error}"
    errors = model.errors(parameters)
    if not np.all(np.isfinite(errors[inliers])):
        return "refit does not fit its own inliers"
    return _Fit(parameters, inliers, errors, float(np.median(errors)))


def ransac(
    model: RansacModel[Parameters],
    count: int,
    rng: np.random.Generator,
    min_inlier_fraction: float = MIN_INLIER_FRACTION,
) -> RansacResult[Parameters] | RansacFailure:
    """Run RANSAC over ``count`` corrections; degenerate data give a RansacFailure."""
    n = model.sample_size
    if count < n:
        return RansacFailure(f"{count} corrections, fewer than the sample size n = {n}", 0)
    k = iterations(n)
    enough = min_inlier_fraction * count
    best: _Fit[Parameters] | None = None
    refits: dict[bytes, _Fit[Parameters] | str] = {}  # iterations often share an inlier set
    degenerate: Counter[str] = Counter()
    rejected: Counter[str] = Counter()
    consensus = 0
    largest = 0
    for _ in range(k):
        sample = np.sort(rng.choice(count, size=n, replace=False))
        try:
            parameters = model.fit(sample)
        except DegenerateSampleError as error:
            degenerate[str(error)] += 1
            continue
        close = model.errors(parameters) < model.threshold
        close[sample] = True
        inliers = np.flatnonzero(close)
        largest = max(largest, inliers.size)
        if inliers.size < enough:
            continue
        key = inliers.tobytes()
        if key not in refits:
            refits[key] = _refit(model, inliers)
        refit = refits[key]
        if isinstance(refit, str):
            rejected[refit] += 1
            continue
        consensus += 1
        if best is None or refit.median_error < best.median_error:
            best = refit
    if best is None:
        if sum(degenerate.values()) == k:
            return RansacFailure(f"every sample was degenerate: {_summary(degenerate)}", k)
        reason = (
            f"no model reached the inlier fraction d = {min_inlier_fraction} "
            f"(largest inlier set {largest} of {count})"
        )
        if rejected or degenerate:
            reason += f"; rejected: {_summary(rejected + degenerate)}"
        return RansacFailure(reason, k)
    for _ in range(FINAL_REFITS):
        within = np.flatnonzero(best.errors < model.threshold)
        if within.size < enough or np.array_equal(within, best.inliers):
            break
        refit = _refit(model, within)
        if isinstance(refit, str):
            break
        best = refit
    mean_error = float(np.mean(best.errors[best.inliers]))
    return RansacResult(best.parameters, best.inliers, mean_error, k, consensus)
