"""Every numerical tolerance of mdcopt, in one place, with the reason for its size.

Limits (deadline, battery, radii) are checked with a *relative* tolerance
(:func:`limit_cap`), the same in the evaluator, the generator and every model, so that
a model never rejects a route the evaluator accepts, nor the reverse.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

LIMIT_RTOL = 1e-9
"""A value within this relative distance of its limit (absolute below 1) passes."""

OPTIMALITY_RTOL = 1e-9
"""A bound proves optimality when it is within this relative distance of the objective
(absolute below 1)."""

BOUND_SLACK_RTOL = 1e-6
"""A solver's bound above the evaluated objective by more than this is a bug, not noise."""

REDUCED_COST_TOL = 1e-7
"""Pricing adds a route only if its reduced cost is below minus this (LP duals carry
HiGHS's 1e-9 dual feasibility tolerance, times a few dozen rows)."""

COMPARE_ATOL = 1e-9
"""Absolute slack of label dominance and backtracking comparisons (times in seconds,
energies in joules: far below anything physical)."""

FRACTIONAL_TOL = 1e-6
"""LP values below this count as zero when separating cuts."""

MAXFLOW_TOL = 1e-4
"""A max-flow short of its target by less than this is not a violated cut (the integer
scaling of the flow loses at most 1e-6 per leg)."""


def limit_cap(limit: float | NDArray[np.float64]) -> NDArray[np.float64]:
    """The largest value that still meets ``limit`` (an infinite limit stays as it is)."""
    limit = np.asarray(limit, dtype=float)
    with np.errstate(invalid="ignore"):
        return np.where(np.isfinite(limit), limit + LIMIT_RTOL * np.maximum(1.0, np.abs(limit)),
                        limit)


def within(value: float | NDArray[np.float64], limit: float | NDArray[np.float64]):
    """``value <= limit`` up to :data:`LIMIT_RTOL` (relative, and absolute near zero)."""
    return value <= limit_cap(limit)


def proving_bound(value: float) -> float:
    """The least bound that proves a finite ``value`` optimal (:func:`proves`)."""
    return value - OPTIMALITY_RTOL * max(1.0, abs(value))


def proves(bound: float, value: float) -> bool:
    """Whether ``bound`` meets ``value`` within :data:`OPTIMALITY_RTOL`: for a finite
    ``value``, ``bound >= proving_bound(value)``, the threshold a solve may stop at."""
    if not math.isfinite(value):
        return value - bound <= OPTIMALITY_RTOL * max(1.0, abs(value))
    return bound >= proving_bound(value)
