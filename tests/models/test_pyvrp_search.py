"""PyVRP: the limits as the adapter maps them, the evaluator's word, and the warm start."""

import pytest

from mdcopt.errors import OptionError
from mdcopt.evaluator import evaluate
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.instance import Task, Uav
from mdcopt.models.budget import TimeBudget
from mdcopt.models.pyvrp_search import pyvrp_routes, solve_pyvrp
from mdcopt.models.routing import heuristic_start
from mdcopt.plan import Plan
from mdcopt.registry import solve

from ..conftest import make_instance
from .brute_force import brute_force
from .test_exact import tiny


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
    # No battery: the legs left out must still be out of reach (PyVRP's own missing
    # value overflowed its penalties, and its search never ended).
    uavs = [Uav("U1", 0, 0, speed_mps=10.0, coverage_radius_m=60.0),
            Uav("U2", 200, 0, speed_mps=10.0)]
    tasks = [Task("T1", 50, 0, 0), Task("T2", 150, 0, 0), Task("T3", 40, 10, 0)]
    instance = make_instance(uavs, tasks, comm_radius_m=120.0)
    result = solve_pyvrp(instance, "avg", time_limit_s=0.5)
    # T2 is 150 m from U1's depot, outside its 60 m coverage: only U2 may serve it.
    assert result.status == "feasible" and result.violations == []
    assert "T2" in result.routes["U2"]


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


@pytest.mark.parametrize("options", [{"objective": "makespan"}, {"allow_drop": True}])
def test_pyvrp_refuses_what_it_cannot_honour(options):
    instance = tiny(0)
    with pytest.raises(OptionError):
        solve(instance, "pyvrp", options.pop("objective", "avg"), **options)
