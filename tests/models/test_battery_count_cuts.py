"""Rounded battery cuts: a task set no single route serves within the battery is
entered twice (``mdcopt.models.arcs.battery_count_cuts``)."""

from __future__ import annotations

import itertools

import numpy as np
import pyomo.environ as pyo
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.models.arcs import battery_count_cuts
from mdcopt.models.arcs.battery_count_cuts import BatteryCountSeparator
from mdcopt.models.arcs.model import arc_values, build_arc_model
from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import route_energy_j

from .test_arc_cuts import _fly, cuts_added_on_shared_depots, shared_depot


def _separator(seed: int):
    instance = shared_depot(seed)
    model, data = build_arc_model(instance, "avg")
    return model, data, BatteryCountSeparator(model, data, instance, TimeBudget(60.0))


def _random_case(seed: int):
    """A random generator from ``seed``, and the model, separator and class of a
    shared-depot instance it picks."""
    rng = np.random.default_rng(seed)
    model, data, separator = _separator(int(rng.integers(0, 8)))
    return rng, model, separator, data.datas[0]


def _least_route_j(cd, tasks: frozenset[int]) -> float:
    """The least energy of a route of the class over exactly ``tasks`` (instance
    indices), by trying every order."""
    local = cd.local_of()
    return min(route_energy_j(cd, [local[j] for j in order])
               for order in itertools.permutations(sorted(tasks)))


def _random_set(seed: int):
    """The separator and class of a random shared-depot instance, a random set of at
    least two of its tasks, and the least energy of a route over exactly that set."""
    rng, _, separator, cd = _random_case(seed)
    tasks = frozenset(int(t) for t in cd.tasks if rng.random() < 0.7)
    if len(tasks) < 2:
        tasks = frozenset(int(t) for t in cd.tasks[:2])
    return separator, cd, tasks, _least_route_j(cd, tasks)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_no_single_route_exactly_when_every_order_is_over_the_battery(seed):
    # The tour bound is exact on these small sets: the claim holds exactly when every
    # order of the set flies over the battery (with a hair of tolerance). It fails if
    # the bound left out the hover energy or the depot (too low: claims too few) or
    # took the legs' real energy for less than it is (too high: claims wrongly).
    separator, cd, tasks, least = _random_set(seed)
    claimed = separator.no_single_route(tasks)
    if abs(least - cd.battery_cap_j) > 1e-5 * cd.battery_cap_j:
        assert claimed == (least > cd.battery_cap_j)


@settings(max_examples=25, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_the_quick_tour_only_spares_the_exact_bound(seed):
    # The quick tour settles a set only where it fits the battery; elsewhere the exact
    # bound decides. With the quick tour replaced by the worst order (every set goes
    # to the exact bound) and with the exact bound replaced by one that claims every
    # set (a set the quick tour fits must never reach it), the answers stay the ones
    # of every order tried.
    separator, cd, tasks, least = _random_set(seed)
    if abs(least - cd.battery_cap_j) <= 1e-5 * cd.battery_cap_j:
        return
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(battery_count_cuts, "short_tour", lambda xy: list(range(1, len(xy))))
        separator.needs_two.clear()
        assert separator.no_single_route(tasks) == (least > cd.battery_cap_j)
    local, order = cd.local_of(), sorted(tasks)
    quick = [local[order[v - 1]] for v in battery_count_cuts.short_tour(
        np.vstack([separator.instance.depot_xy[cd.uavs[0]][None, :],
                   separator.instance.task_xy[order]]))]
    if route_energy_j(cd, quick) * (1 - 1e-6) <= cd.battery_cap_j:
        with pytest.MonkeyPatch.context() as patch:
            patch.setattr(battery_count_cuts, "solve_tsp",
                          lambda xy, budget, enough_m: (None, np.inf, False))
            separator.needs_two.clear()
            assert not separator.no_single_route(tasks)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_battery_count_cut_holds_for_plans_within_the_battery(seed):
    # Random plans of routes within the battery, random task sets: every set the
    # separator says no single route serves is entered at least twice, so its cut
    # holds on the plan.
    rng, model, separator, cd = _random_case(seed)
    data = separator.data
    routes, route = [], []
    for b in (rng.permutation(cd.size) + 1).tolist():
        if route and route_energy_j(cd, [v - 1 for v in [*route, b]]) > cd.battery_cap_j:
            routes.append(route)
            route = []
        route.append(b)
    routes.append(route)
    _fly(model, data, 0, routes)
    tasks = frozenset(int(cd.tasks[b]) for b in range(cd.size) if rng.random() < 0.6)
    if len(tasks) >= 2 and separator.no_single_route(tasks):
        battery_count_cuts.battery_count_cut(model, tasks)
        cut = model.battery_15c_count_cuts[len(model.battery_15c_count_cuts)]
        assert pyo.value(cut.body) >= 2 - 1e-9


def test_some_sets_need_two_routes():
    # Not vacuous: on these instances some task sets cannot be one route's.
    claims = 0
    for seed in range(8):
        _, data, separator = _separator(seed)
        tasks = [int(t) for t in data.datas[0].tasks]
        claims += sum(separator.no_single_route(frozenset(s))
                      for r in range(2, len(tasks) + 1) for s in itertools.combinations(tasks, r))
    assert claims >= 8


def test_separator_cuts_off_one_route_over_the_battery():
    # One route through every task, over the battery, enters the set of all tasks
    # once: the separator cuts it off; a plan of single-task routes breaks no cut.
    model, data, separator = _separator(0)
    cd = data.datas[0]
    route = list(range(1, cd.size + 1))
    assert route_energy_j(cd, [b - 1 for b in route]) > cd.battery_cap_j
    _fly(model, data, 0, [route])
    assert separator.separate(arc_values(model)) == 1
    cut = model.battery_15c_count_cuts[1]
    assert pyo.value(cut.body) < 2
    _fly(model, data, 0, [[b] for b in route])
    assert pyo.value(cut.body) >= 2
    assert separator.separate(arc_values(model)) == 0


def test_the_arc_solve_separates_battery_count_cuts_on_its_lps(monkeypatch):
    # The brute-force comparisons (test_arc_cuts) run with these cuts: they are
    # really added on the shared-depot instances.
    assert cuts_added_on_shared_depots(monkeypatch, BatteryCountSeparator) > 0


def test_grown_sets_cut_one_route_of_a_class_of_several_uavs():
    # In a class of several UAVs every task is served wholly by the class, so the
    # served shares give only the set of all tasks, entered once per route. The sets
    # grown along the LP's flow find the one route over the battery.
    cases = 0
    for seed in range(8):
        model, data, separator = _separator(seed)
        cd = data.datas[0]
        long_route = list(range(1, cd.size))
        if route_energy_j(cd, [b - 1 for b in long_route]) <= cd.battery_cap_j:
            continue
        cases += 1
        _fly(model, data, 0, [long_route, [cd.size]])
        assert separator.separate(arc_values(model)) >= 1
        assert all(pyo.value(cut.body) < 2 for cut in model.battery_15c_count_cuts.values())
    assert cases >= 2
