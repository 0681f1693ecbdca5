"""The set growth of the resource cuts' separation (mdcopt.models.arcs.resource_separation)."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.models.arcs.resource_separation import ClassLegs, _CutTerms


def _legs(rng: np.random.Generator, size: int) -> ClassLegs:
    spent = rng.uniform(0.0, 10.0, (size + 1, size + 1))
    np.fill_diagonal(spent, 0.0)
    reach, home = rng.uniform(0.0, 5.0, size + 1), rng.uniform(0.0, 5.0, size + 1)
    reach[0] = home[0] = 0.0
    rows, cols = np.nonzero(spent)
    return ClassLegs(np.arange(rows.size), rows, cols, spent, reach, home)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), size=st.integers(2, 12))
def test_the_growth_step_adds_what_the_violation_gains(seed, size):
    # violated_resource_sets grows a set one node at a time and adds gain() to the
    # violation: after every step it must equal the violation computed from scratch.
    rng = np.random.default_rng(seed)
    legs = _legs(rng, size)
    values = rng.uniform(0.0, 1.0, legs.spent.shape) * (rng.random(legs.spent.shape) < 0.5)
    np.fill_diagonal(values, 0.0)
    terms = _CutTerms(legs, values, cap=float(rng.uniform(1.0, 50.0)))
    order = rng.permutation(np.arange(1, size + 1))
    inside = np.zeros(size + 1, dtype=bool)
    inside[order[0]] = True
    violation = terms.violation(inside)
    for v in order[1:].tolist():
        violation += terms.gain(inside, v)
        inside[v] = True
        assert violation == pytest.approx(terms.violation(inside), rel=1e-9, abs=1e-9)
