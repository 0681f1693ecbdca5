"""PyVRP's search from the arc model's integer solutions that break a limit
(``ArcLoop._repair`` in ``mdcopt.models.arcs.driver``)."""

from __future__ import annotations

import pytest

from mdcopt.evaluator import evaluate
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.models import pyvrp_search
from mdcopt.models.arcs import driver
from mdcopt.models.arcs.model import plan_cost_s
from mdcopt.models.context import SolveContext
from mdcopt.models.routing import heuristic_start, ortools_routes
from mdcopt.plan import Plan


def _late_case():
    """An instance, a plan that is poor (SC-MDC-TA-strict's), and one that costs less
    in the arc model but is late (OR-Tools' plan with a route flown backwards: the
    same legs' times, the tasks in the other order)."""
    for seed in range(20):
        instance = generate(seed, ScenarioConfig(tasks=12, uavs=2, deadline_slack="0.5-1"))
        poor, good = heuristic_start(instance), ortools_routes(instance, time_limit_s=1.0)
        if poor is None or good is None:
            continue
        for i, route in enumerate(good):
            late = [list(r) for r in good]
            late[i] = route[::-1]
            scored = evaluate(instance, Plan.from_indices(instance, late), objective="avg")
            if not scored.feasible:
                return instance, poor, late
    raise AssertionError("no late case among the seeds")


@pytest.fixture
def spied(monkeypatch):
    """Calls of PyVRP's search (the real one, counted)."""
    calls = []
    real = pyvrp_search.pyvrp_routes

    def spy(*args, **kwargs):
        calls.append(kwargs.get("initial"))
        return real(*args, **kwargs)

    monkeypatch.setattr(pyvrp_search, "pyvrp_routes", spy)
    return calls


def _loop(instance, incumbent, objective="avg"):
    ctx = SolveContext.create(instance, objective, 30.0)
    assert ctx.offer(incumbent, "test")
    return driver.ArcLoop(ctx)


def test_a_late_solution_cheaper_than_the_best_plan_is_repaired(spied):
    instance, poor, late = _late_case()
    loop = _loop(instance, poor)
    before = loop.ctx.value_s
    assert plan_cost_s(loop.data, "avg", late) < before
    loop._repair(late)
    assert spied == [late]
    # PyVRP's plan, scored by the evaluator, is the new best plan.
    assert loop.ctx.value_s < before
    assert loop.ctx.plan_source == "PyVRP from the arc model's solution"
    scored = evaluate(instance, Plan.from_indices(instance, loop.ctx.routes), objective="avg")
    assert scored.feasible and scored.objective_s == pytest.approx(loop.ctx.value_s, rel=1e-12)


def test_no_repair_where_the_solution_costs_no_less_or_for_the_makespan(spied):
    instance, poor, late = _late_case()
    _loop(instance, poor)._repair(poor)  # the best plan's own cost: no less
    _loop(instance, poor, "makespan")._repair(late)
    assert spied == []


def test_repairs_stop_after_failures_in_a_row(monkeypatch):
    instance, poor, late = _late_case()
    calls = []
    monkeypatch.setattr(pyvrp_search, "pyvrp_routes",
                        lambda *args, **kwargs: calls.append(1))  # finds nothing
    loop = _loop(instance, poor)
    for _ in range(driver.REPAIR_FAILURES + 2):
        loop._repair(late)
    assert len(calls) == driver.REPAIR_FAILURES == loop.repairs
