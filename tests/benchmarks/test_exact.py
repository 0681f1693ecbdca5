"""benchmarks/exact.py: the seed lists its ``--seeds`` takes."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize(
    ("text", "seeds"),
    [("0-29", list(range(30))), ("5", [5]), ("0,4,6", [0, 4, 6]), ("9,0-2,21", [9, 0, 1, 2, 21])],
)
def test_seeds_of_ranges_and_lists(exact, text, seeds):
    assert exact.seeds_of(text) == seeds


def test_seeds_of_refuses_what_is_not_a_seed(exact):
    with pytest.raises(ValueError):
        exact.seeds_of("0-x")
