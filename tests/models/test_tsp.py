"""The TSP cutting-plane loop (``mdcopt.models.tsp.solve_tsp``) and its early stop."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from mdcopt.models.budget import TimeBudget
from mdcopt.models.tsp import solve_tsp


def _length_m(xy: np.ndarray, order: list[int]) -> float:
    points = xy[[0, *order, 0]]
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def _shortest_m(xy: np.ndarray) -> float:
    return min(_length_m(xy, [*order]) for order in itertools.permutations(range(1, len(xy))))


@pytest.mark.parametrize("seed", range(4))
def test_solve_tsp_is_the_shortest_tour(seed):
    xy = np.random.default_rng(seed).random((8, 2)) * 1000.0
    tour, bound_m, optimal = solve_tsp(xy, TimeBudget(30.0))
    assert optimal and tour is not None
    assert sorted(tour) == list(range(1, 8))
    assert _length_m(xy, tour) == pytest.approx(_shortest_m(xy), rel=1e-9)
    assert bound_m == pytest.approx(_shortest_m(xy), rel=1e-6)


@pytest.mark.parametrize("seed", range(4))
def test_solve_tsp_stops_once_its_bound_is_enough(seed):
    # Asked only whether every tour is longer than 90 % of the shortest, the loop may
    # stop with a bound past that, and then it names no tour; the bound stays a
    # proven one (never above the shortest tour).
    xy = np.random.default_rng(seed).random((8, 2)) * 1000.0
    shortest = _shortest_m(xy)
    tour, bound_m, optimal = solve_tsp(xy, TimeBudget(30.0), enough_m=0.9 * shortest)
    assert 0.9 * shortest <= bound_m <= shortest * (1 + 1e-6)
    assert tour is None or (optimal and bound_m == pytest.approx(shortest, rel=1e-6))


def test_solve_tsp_with_enough_reached_at_once_solves_once(monkeypatch):
    # A bound of 1 m is reached by the first integer solve: the loop ends there, with
    # no tour where that solve flew subtours (some of these do), else with the tour.
    from mdcopt.models import tsp

    solves, stopped = [], 0
    real = tsp.solve_appsi

    def counted(*args, **kwargs):
        solves.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(tsp, "solve_appsi", counted)
    for seed in range(6):
        solves.clear()
        xy = np.random.default_rng(seed).random((12, 2)) * 1000.0
        tour, bound_m, optimal = solve_tsp(xy, TimeBudget(30.0), enough_m=1.0)
        assert len(solves) == 1
        assert bound_m >= 1.0 and (tour is None) != optimal
        stopped += tour is None
    assert stopped >= 1


def test_solve_tsp_with_enough_above_the_shortest_ends_optimal():
    xy = np.random.default_rng(7).random((9, 2)) * 1000.0
    tour, bound_m, optimal = solve_tsp(xy, TimeBudget(30.0), enough_m=2 * _shortest_m(xy))
    assert optimal and tour is not None
    assert bound_m == pytest.approx(_shortest_m(xy), rel=1e-6)
