"""PyVRP: the limits as the adapter maps them, the evaluator's word, and the warm start."""

import subprocess
import sys

import pytest

from mdcopt.errors import OptionError
from mdcopt.evaluator import evaluate
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.models.budget import TimeBudget
from mdcopt.models.pyvrp_search import (
    ITERATIONS_PER_S,
    _search,
    capped,
    pyvrp_data,
    pyvrp_makespan_routes,
    pyvrp_routes,
    solve_pyvrp,
)
from mdcopt.models.routing import heuristic_start
from mdcopt.plan import Plan
from mdcopt.registry import solve

from .brute_force import brute_force
from .test_exact import tiny
from .test_routing import coverage_instance


def test_pyvrp_finds_the_exhaustive_optimum_and_breaks_nothing():
    # tiny() makes coverage, link, deadlines and battery all bite; the edges PyVRP
    # searches on must be the problem's, so on instances this small it reaches the
    # exhaustive optimum, and where there is no plan it returns none.
    hits = solved = 0
    for seed in range(8):
        instance = tiny(seed)
        truth = brute_force(instance, "avg")
        result = solve_pyvrp(instance, "avg", time_limit_s=0.3)
        assert result.violations == [] and result.bound_s is None
        if truth is None:
            assert result.status == "no_solution"
            continue
        solved += 1
        assert result.status == "feasible"
        assert result.objective_s >= truth[0] - 1e-9
        hits += abs(result.objective_s - truth[0]) <= 1e-6 * truth[0]
    assert solved >= 5 and hits >= solved - 1


def test_pyvrp_respects_coverage_and_link_without_a_battery():
    # Without a battery the legs left out must still be out of reach: the missing
    # value is above the max_distance of a class without a battery.
    result = solve_pyvrp(coverage_instance(), "avg", time_limit_s=0.5)
    assert result.status == "feasible" and result.violations == []
    assert "T2" in result.routes["U2"]


def test_pyvrp_ends_on_time_where_most_legs_are_left_out():
    # Four take-off points on the edges, each UAV class with its own legs: with PyVRP's
    # own missing value (2^44) for the legs left out, its penalties overflowed and this
    # search did not end (in a subprocess, so that such a hang fails the test).
    code = ("from mdcopt.generator import ScenarioConfig, generate\n"
            "from mdcopt.models.budget import TimeBudget\n"
            "from mdcopt.models.pyvrp_search import pyvrp_routes\n"
            "instance = generate(0, ScenarioConfig(tasks=10, takeoff='edge'))\n"
            "assert pyvrp_routes(instance, TimeBudget(1.0)) is not None\n")
    done = subprocess.run([sys.executable, "-c", code], timeout=60, capture_output=True)
    assert done.returncode == 0, done.stderr.decode()


def test_pyvrp_meets_deadlines_where_the_heuristics_find_no_plan():
    # Deadlines this tight defeat SC-MDC-TA-strict (and OR-Tools' own first solution,
    # test_routing.py); PyVRP's search starts from nothing and ends on time.
    instance = generate(1, ScenarioConfig(tasks=50, deadline_slack="0.1-0.4"))
    assert heuristic_start(instance) is None
    routes = pyvrp_routes(instance, TimeBudget(3.0))
    assert routes is not None
    scored = evaluate(instance, Plan.from_indices(instance, routes), objective="avg")
    assert scored.feasible and not scored.unserved


def test_pyvrp_from_a_start_is_never_worse_than_it():
    instance = generate(3, ScenarioConfig(tasks=20, uavs=3))
    start = heuristic_start(instance)
    assert start is not None
    before = evaluate(instance, Plan.from_indices(instance, start), objective="avg")
    routes = pyvrp_routes(instance, TimeBudget(0.2), start)
    assert routes is not None
    after = evaluate(instance, Plan.from_indices(instance, routes), objective="avg")
    assert after.feasible and after.objective_s <= before.objective_s + 1e-9


def test_pyvrp_stops_at_an_interrupt():
    instance = generate(0, ScenarioConfig(tasks=30))
    budget = TimeBudget(60.0)
    budget.interrupt()
    routes = pyvrp_routes(instance, budget, heuristic_start(instance))
    assert budget.elapsed_s() < 5.0
    assert routes is not None  # the start, PyVRP's best at once


def test_pyvrp_refuses_to_drop_tasks():
    with pytest.raises(OptionError):
        solve(tiny(0), "pyvrp", "avg", allow_drop=True)


def test_a_makespan_cap_below_the_optimum_leaves_no_plan_and_one_at_it_does():
    # The cap is each route's latest return, rounded down where the legs are rounded
    # up: below the exhaustive optimum no plan fits, so PyVRP must report none; 20 ms
    # above it leaves room for the rounding (1 ms per leg at most).
    checked = 0
    for seed in range(8):
        instance = tiny(seed)
        truth = brute_force(instance, "makespan")
        if truth is None:
            continue
        checked += 1
        below = _search(capped(pyvrp_data(instance), truth[0] * (1 - 1e-6)), instance,
                        TimeBudget(0.2), None, 0, False)
        assert below is None
        at = _search(capped(pyvrp_data(instance), truth[0] + 0.02), instance, TimeBudget(0.3),
                     None, 0, False)
        assert at is not None
        scored = evaluate(instance, Plan.from_indices(instance, at), objective="makespan")
        assert scored.feasible and scored.objective_s <= truth[0] + 0.02
    assert checked >= 5


def test_pyvrp_by_descending_caps_improves_the_makespan_of_its_start():
    instance = generate(3, ScenarioConfig(tasks=30, uavs=3))
    start = heuristic_start(instance)
    assert start is not None
    before = evaluate(instance, Plan.from_indices(instance, start), objective="makespan")
    result = solve(instance, "pyvrp", "makespan", time_limit_s=2.0)
    assert result.status == "feasible" and result.violations == [] and not result.unserved
    assert result.objective_s < before.objective_s - 1e-6


def test_descending_caps_counted_give_the_same_plan():
    instance = generate(4, ScenarioConfig(tasks=20))
    start = heuristic_start(instance)
    plans = [pyvrp_makespan_routes(instance, TimeBudget(2.0), start, counted=True)
             for _ in range(2)]
    assert plans[0] is not None and plans[0] == plans[1]


def test_a_counted_search_stops_at_its_count_with_the_same_plan(monkeypatch):
    # 2 s of budget allow 1,200 iterations, which take about half a second at n = 20
    # (1,900-3,800 a second here): the count ends both runs, so they agree.
    import pyvrp

    solve, iterations = pyvrp.solve, []

    def counted_solve(*args, **kwargs):
        result = solve(*args, **kwargs)
        iterations.append(result.num_iterations)
        return result

    monkeypatch.setattr(pyvrp, "solve", counted_solve)
    instance = generate(4, ScenarioConfig(tasks=20))
    start = heuristic_start(instance)
    plans = [pyvrp_routes(instance, TimeBudget(2.0), start, counted=True) for _ in range(2)]
    # The count, not the budget, stopped both: read from PyVRP, not from the clock.
    assert iterations == [int(ITERATIONS_PER_S * 2.0)] * 2
    assert plans[0] is not None and plans[0] == plans[1]


def test_descending_caps_from_a_start_that_is_no_plan_still_find_one():
    instance = generate(5, ScenarioConfig(tasks=15))
    routes = pyvrp_makespan_routes(instance, TimeBudget(1.0), [[] for _ in instance.uavs])
    assert routes is not None
    scored = evaluate(instance, Plan.from_indices(instance, routes), objective="makespan")
    assert scored.feasible and not scored.unserved
