"""The optimality tolerance: the bound that proves a value and the test of a proof agree."""

from __future__ import annotations

from hypothesis import given
from hypothesis import strategies as st

from mdcopt.tolerances import OPTIMALITY_RTOL, proves, proving_bound


@given(value=st.floats(-1e6, 1e6, allow_nan=False))
def test_the_proving_bound_is_the_least_that_proves(value):
    bound = proving_bound(value)
    assert proves(bound, value)
    assert not proves(bound - 1e-6 * max(1.0, abs(value)), value)
    assert value - bound <= OPTIMALITY_RTOL * max(1.0, abs(value)) * (1 + 1e-6)
