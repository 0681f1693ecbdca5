"""A single UAV without deadlines or link limits: the TSP, by a DFJ cutting-plane loop.

The symmetric 2-index model in Pyomo (``build_tsp_model``): a binary ``x[a, b]`` per
edge of the complete graph on the depot and the tasks, ``degree_2`` at every node, and
subtour elimination cuts ``sum_{a,b in S} x[a, b] <= |S| - 1`` (Dantzig, Fulkerson,
Johnson) added to ``subtour_cuts`` for each subtour of the last solution, after which
the persistent HiGHS model is re-solved. HiGHS has no lazy-constraint callback, so
separation means re-solving; the persistent interface keeps each re-solve cheap.

The tour that minimises distance also minimises energy (hover energy is fixed), so a
battery that the optimal tour exceeds proves the instance infeasible.
"""

from __future__ import annotations

import itertools
import math
import time

import numpy as np
import pyomo.environ as pyo

from mdcopt.evaluator import evaluate, with_status
from mdcopt.instance import Instance
from mdcopt.plan import Plan
from mdcopt.result import Objective, Result


def _degree_rule(model: pyo.ConcreteModel, v: int) -> pyo.Expression:
    return sum(model.x[e] for e in model.E if v in e) == 2


def _length_rule(model: pyo.ConcreteModel) -> pyo.Expression:
    return sum(model.length_m[e] * model.x[e] for e in model.E)


def build_tsp_model(xy: np.ndarray) -> pyo.ConcreteModel:
    """Symmetric TSP over the points ``xy`` (node 0 is the depot), without subtour cuts."""
    model = pyo.ConcreteModel(name="tsp_dfj")
    model.V = pyo.RangeSet(0, len(xy) - 1, doc="node 0: depot; 1..n: tasks")
    model.E = pyo.Set(initialize=list(itertools.combinations(range(len(xy)), 2)), dimen=2,
                      doc="edges {a, b}, a < b")
    model.length_m = pyo.Param(model.E, initialize={
        (a, b): float(math.hypot(*(xy[a] - xy[b]))) for a, b in itertools.combinations(
            range(len(xy)), 2)}, doc="edge length, m")
    model.x = pyo.Var(model.E, domain=pyo.Binary, doc="edge in the tour")
    model.degree_2 = pyo.Constraint(model.V, rule=_degree_rule, doc="two tour edges per node")
    model.subtour_cuts = pyo.ConstraintList(doc="DFJ subtour elimination, added lazily")
    model.tour_length = pyo.Objective(rule=_length_rule, sense=pyo.minimize, doc="m")
    return model


def _components(model: pyo.ConcreteModel) -> list[list[int]]:
    adjacent: dict[int, list[int]] = {v: [] for v in model.V}
    for a, b in model.E:
        if (model.x[a, b].value or 0.0) > 0.5:
            adjacent[a].append(b)
            adjacent[b].append(a)
    seen: set[int] = set()
    out = []
    for v in model.V:
        if v in seen:
            continue
        stack, comp = [v], []
        seen.add(v)
        while stack:
            u = stack.pop()
            comp.append(u)
            for w in adjacent[u]:
                if w not in seen:
                    seen.add(w)
                    stack.append(w)
        out.append(sorted(comp))
    return out


def _tour(model: pyo.ConcreteModel) -> list[int]:
    """The tour from the depot, as task nodes (1..n) in order."""
    adjacent: dict[int, list[int]] = {v: [] for v in model.V}
    for a, b in model.E:
        if (model.x[a, b].value or 0.0) > 0.5:
            adjacent[a].append(b)
            adjacent[b].append(a)
    order: list[int] = []
    prev, cur = -1, 0
    while True:
        nxt = next(w for w in adjacent[cur] if w != prev) if prev != -1 else adjacent[cur][0]
        if nxt == 0:
            return order
        order.append(nxt)
        prev, cur = cur, nxt


def solve_tsp(xy: np.ndarray, time_limit_s: float = 60.0) -> tuple[list[int] | None, float, bool]:
    """Shortest tour through ``xy`` from node 0.

    Returns
    -------
    (tour, bound_m, optimal)
        The tour as nodes 1..n in order (``None`` if time ran out before one was
        found), a proven lower bound on its length, and whether it is proven optimal.
    """
    n_nodes = len(xy)
    if n_nodes <= 3:  # one tour only (or none to make)
        tour = list(range(1, n_nodes))
        pts = xy[[0, *tour, 0]]
        return tour, float(np.hypot(*np.diff(pts, axis=0).T).sum()), True
    from pyomo.contrib.appsi.base import TerminationCondition

    from mdcopt.models.highs import exact_highs

    start = time.perf_counter()
    model = build_tsp_model(xy)
    opt = exact_highs()
    bound = 0.0
    while True:
        left = time_limit_s - (time.perf_counter() - start)
        if left <= 0:
            return None, bound, False
        opt.config.time_limit = left
        res = opt.solve(model)
        if res.best_objective_bound is not None and math.isfinite(res.best_objective_bound):
            bound = max(bound, float(res.best_objective_bound))
        if res.termination_condition != TerminationCondition.optimal:
            return None, bound, False
        res.solution_loader.load_vars()
        comps = _components(model)
        if len(comps) == 1:
            return _tour(model), bound, True
        for comp in comps:
            inside = set(comp)
            model.subtour_cuts.add(
                sum(model.x[e] for e in model.E if e[0] in inside and e[1] in inside)
                <= len(comp) - 1)


def solve_tsp_instance(instance: Instance, objective: Objective, time_limit_s: float,
                       solver: str = "appsi_highs") -> Result:
    """Solve a one-UAV instance without deadlines or link limits as a TSP."""
    start = time.perf_counter()
    xy = np.vstack([instance.depot_xy[0], instance.task_xy])
    tour, bound_m, optimal = solve_tsp(xy, time_limit_s)
    runtime = time.perf_counter() - start
    hover_s = float(instance.transmission_s.sum())
    bound_s = bound_m / instance.speed_mps[0] + hover_s  # m = 1: avg = makespan
    extra = {"exact": {"model": "tsp-dfj", "bound_m": bound_m}}
    if tour is None:
        from mdcopt.models.routing import ortools_routes

        routes = ortools_routes(instance, objective, max(1.0, time_limit_s * 0.1))
        if routes is None:
            empty = evaluate(instance, Plan.from_indices(instance, [[]]), objective=objective,
                             method="exact", runtime_s=runtime)
            return with_status(empty, "no_solution", "time limit before any tour")
        result = evaluate(instance, Plan.from_indices(instance, routes), objective=objective,
                          method="exact", bound_s=bound_s, runtime_s=time.perf_counter() - start)
    else:
        plan = Plan.from_indices(instance, [[v - 1 for v in tour]])
        result = evaluate(instance, plan, objective=objective, method="exact", bound_s=bound_s,
                          proven_optimal=optimal, runtime_s=runtime)
        if optimal and any(v.constraint == "energy" for v in result.violations):
            result = with_status(result, "infeasible",
                                 "infeasible: the shortest tour needs more energy than the battery")
    from dataclasses import replace

    return replace(result, extra=extra)
