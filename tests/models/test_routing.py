"""OR-Tools routing: constraints as the adapter maps them, and the evaluator's word."""

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from mdcopt.evaluator import evaluate
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.instance import Task, Uav
from mdcopt.models.routing import MaxFlow, short_tour, solve_ortools
from mdcopt.plan import Plan

from ..conftest import make_instance
from .test_exact import tiny


def test_ortools_plan_breaks_nothing_where_it_finds_one():
    for seed in range(6):
        instance = tiny(seed)
        result = solve_ortools(instance, "avg", time_limit_s=0.5)
        assert result.status in ("feasible", "no_solution")
        assert result.violations == []
        assert result.bound_s is None  # OR-Tools proves nothing


def coverage_instance():
    """T2 is 150 m from U1's depot, outside its 60 m coverage: only U2 may serve it
    (no battery limit, and a link radius of 120 m)."""
    uavs = [Uav("U1", 0, 0, speed_mps=10.0, coverage_radius_m=60.0),
            Uav("U2", 200, 0, speed_mps=10.0)]
    tasks = [Task("T1", 50, 0, 0), Task("T2", 150, 0, 0)]
    return make_instance(uavs, tasks, comm_radius_m=120.0)


def test_ortools_respects_coverage_and_link():
    result = solve_ortools(coverage_instance(), "avg", time_limit_s=0.5)
    assert result.status == "feasible" and result.violations == []
    assert "T2" in result.routes["U2"]


def test_ortools_makespan_balances():
    inst = generate(0, ScenarioConfig(tasks=20, takeoff="center"))
    avg = solve_ortools(inst, "avg", time_limit_s=1.0)
    span = solve_ortools(inst, "makespan", time_limit_s=1.0)
    assert span.makespan_s <= avg.makespan_s + 1e-9


def test_ortools_finds_the_exhaustive_optimum_on_tiny_instances():
    # The leg tables OR-Tools searches on (C++ matrices by node) must be the problem's:
    # on instances this small its search reaches the optimum the exhaustive search finds.
    from .brute_force import brute_force

    hits = 0
    for seed in range(6):
        instance = tiny(seed)
        truth = brute_force(instance, "avg")
        result = solve_ortools(instance, "avg", time_limit_s=0.5)
        if truth is None:
            continue
        assert result.status == "feasible"
        hits += abs(result.objective_s - truth[0]) <= 1e-6 * truth[0]
    assert hits >= 4


def test_ortools_searches_from_both_starts():
    from mdcopt.models.budget import TimeBudget
    from mdcopt.models.routing import heuristic_start, ortools_searches

    instance = generate(3, ScenarioConfig(tasks=10, uavs=2))
    start = heuristic_start(instance)
    assert start is not None
    plans = ortools_searches(instance, "avg", TimeBudget(1.0), start)
    assert [name for name, _ in plans] == ["SC-MDC-TA-strict's plan", "its own first solution"]
    assert all(sorted(j for r in routes for j in r) == list(range(instance.n))
               for _, routes in plans)
    assert [name for name, _ in ortools_searches(instance, "avg", TimeBudget(0.5), None)] == [
        "its own first solution, tasks droppable"]


def test_ortools_finds_a_plan_under_tight_deadlines():
    # Deadlines this tight defeat SC-MDC-TA-strict and OR-Tools' own first-solution
    # heuristic (it searched its whole share for nothing); with droppable tasks the
    # search starts and serves them all. The generator's witness shows a plan exists.
    from mdcopt.models.budget import TimeBudget
    from mdcopt.models.routing import heuristic_start, ortools_routes, ortools_searches

    instance = generate(1, ScenarioConfig(tasks=50, deadline_slack="0.1-0.4"))
    assert heuristic_start(instance) is None
    assert ortools_routes(instance, "avg", 1.0) is None
    plans = ortools_searches(instance, "avg", TimeBudget(2.0), None)
    assert plans and all(sum(map(len, routes)) == instance.n for _, routes in plans)
    scored = evaluate(instance, Plan.from_indices(instance, plans[0][1]), objective="avg")
    assert scored.feasible


def test_a_counted_search_stops_at_its_count_with_the_same_plan():
    # The exact solver's incumbents: a search that stops at its count of solutions
    # gives the same plan whatever time it had left (here 5 s or 20 s; uncounted, the
    # 20 s search would go on improving).
    import time

    from mdcopt.models.routing import heuristic_start, ortools_routes

    instance = generate(2, ScenarioConfig(tasks=40))
    start = heuristic_start(instance)
    plans = []
    for limit_s in (5.0, 20.0):
        t0 = time.perf_counter()
        plans.append(ortools_routes(instance, "avg", limit_s, initial=start, solution_limit=150))
        assert time.perf_counter() - t0 < 0.8 * limit_s  # the count stopped it
    assert plans[0] is not None and plans[0] == plans[1]


def test_search_solution_limit_grows_with_the_share_and_falls_with_n():
    from mdcopt.models.routing import search_solution_limit

    assert abs(search_solution_limit(50, 6.0) - 2 * search_solution_limit(50, 3.0)) <= 1
    assert search_solution_limit(100, 3.0) < search_solution_limit(50, 3.0)
    assert search_solution_limit(50, 0.0) == 1


def test_counted_searches_count_only_where_no_task_is_droppable(monkeypatch):
    # Putting dropped tasks back in takes solutions of their own, so the droppable
    # search (no SC-MDC-TA-strict plan to start from) stays timed.
    from mdcopt.models import routing
    from mdcopt.models.budget import TimeBudget

    limits: list[tuple[bool, int | None]] = []

    def record(instance, objective, allow_drop=False, initial=None, budget=None,
               solution_limit=None):
        limits.append((allow_drop, solution_limit))
        return None

    monkeypatch.setattr(routing, "ortools_routes", record)
    instance = generate(3, ScenarioConfig(tasks=10, uavs=2))
    routing.ortools_searches(instance, "avg", TimeBudget(1.0), [[0], [1]], counted=True)
    routing.ortools_searches(instance, "avg", TimeBudget(1.0), None, counted=True)
    routing.ortools_searches(instance, "avg", TimeBudget(1.0), [[0], [1]], allow_drop=True,
                             counted=True)
    routing.ortools_searches(instance, "avg", TimeBudget(1.0), [[0], [1]])
    expected = routing.search_solution_limit(instance.n, 0.5)
    assert limits == [(False, expected), (False, expected), (True, None), (True, None),
                      (True, None), (False, None), (False, None)]


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), nodes=st.integers(2, 12), density=st.floats(0.1, 0.9))
@example(seed=136560, nodes=12, density=0.125)  # node 11 touches no arc (found here)
def test_max_flow_matches_scipy_and_its_cut(seed, nodes, density):
    # OR-Tools' max-flow against scipy's, and its source side against the nodes the
    # source reaches in scipy's residual graph (the same set for every maximum flow).
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import breadth_first_order, maximum_flow

    rng = np.random.default_rng(seed)
    capacity = (rng.integers(1, 100, (nodes, nodes))
                * (rng.random((nodes, nodes)) < density)).astype(np.int64)
    np.fill_diagonal(capacity, 0)
    flows = MaxFlow(capacity)
    graph = csr_matrix(capacity)
    for sink in range(1, nodes):
        expected = maximum_flow(graph, 0, sink, method="dinic")
        assert flows.value(0, sink) == expected.flow_value
        residual = graph - expected.flow
        residual.data = np.where(residual.data > 0, residual.data, 0)
        residual.eliminate_zeros()
        reach = breadth_first_order(residual, 0, directed=True, return_predecessors=False)
        assert flows.source_side() == set(reach.tolist())


@pytest.mark.parametrize("seed", range(3))
def test_short_tour_visits_every_point_once_and_is_no_shorter_than_the_optimum(seed):
    from mdcopt.models.budget import TimeBudget
    from mdcopt.models.tsp import solve_tsp

    xy = np.random.default_rng(seed).random((25, 2)) * 3000.0
    order = short_tour(xy)
    assert sorted(order) == list(range(1, 25))
    points = xy[[0, *order, 0]]
    length_m = float(np.hypot(*np.diff(points, axis=0).T).sum())
    _, bound_m, _ = solve_tsp(xy, TimeBudget(30.0))
    assert bound_m <= length_m * (1 + 1e-9)
    assert short_tour(xy) == order  # no metaheuristic, no clock: the same tour
