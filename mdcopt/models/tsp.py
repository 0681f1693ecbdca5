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

import numpy as np
import pyomo.environ as pyo

from mdcopt.feasibility import longest_leg_m
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeBudget, TimeUp
from mdcopt.models.context import Outcome, SolveContext
from mdcopt.models.highs import BoundStop, exact_highs, solve_appsi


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


def tour_length_m(xy: np.ndarray, order: list[int]) -> float:
    """The length of the closed tour through ``xy`` from node 0 in ``order``, m."""
    points = xy[[0, *order, 0]]
    return float(np.hypot(*np.diff(points, axis=0).T).sum())


def solve_tsp(xy: np.ndarray, budget: TimeBudget, enough_m: float = math.inf
              ) -> tuple[list[int] | None, float, bool]:
    """Shortest tour through ``xy`` from node 0, within ``budget``.

    Parameters
    ----------
    xy
        The points, node 0 first.
    budget
        The time the loop may take.
    enough_m
        Stop once the bound reaches this length, m (for a caller that only asks
        whether every tour is longer; inf: never).

    Returns
    -------
    (tour, bound_m, optimal)
        The tour as nodes 1..n in order (``None`` if time ran out, or the bound
        reached ``enough_m``, before one was found), a proven lower bound on its
        length, and whether it is proven optimal.
    """
    n_nodes = len(xy)
    if n_nodes <= 3:  # one tour only (or none to make)
        tour = list(range(1, n_nodes))
        return tour, tour_length_m(xy, tour), True
    from pyomo.contrib.appsi.base import TerminationCondition

    model = build_tsp_model(xy)
    opt = exact_highs()
    bound, stop = 0.0, None
    while True:
        try:
            res = solve_appsi(opt, model, budget, mip=True)
        except TimeUp:
            return None, bound, False
        if res.best_objective_bound is not None and math.isfinite(res.best_objective_bound):
            bound = max(bound, float(res.best_objective_bound))
        if res.termination_condition != TerminationCondition.optimal:
            return None, bound, False  # the time limit, or the stop at enough_m
        res.solution_loader.load_vars()
        comps = _components(model)
        if len(comps) == 1:
            return _tour(model), bound, True
        if bound >= enough_m:
            return None, bound, False
        for comp in comps:
            inside = set(comp)
            model.subtour_cuts.add(
                sum(model.x[e] for e in model.E if e[0] in inside and e[1] in inside)
                <= len(comp) - 1)
        if stop is None and math.isfinite(enough_m):  # HiGHS's object exists from now on
            stop = BoundStop(opt)
            stop.at_least = enough_m


def is_plain_tsp(instance: Instance) -> bool:
    """One UAV, every task covered, no deadlines and no link limit that binds."""
    tasks = np.arange(instance.n)
    if instance.m != 1 or not np.isinf(instance.deadline_s).all() \
            or not instance.covers(0, tasks).all():
        return False
    link = instance.link_radius_m(0, tasks)
    return bool((np.asarray(link) >= longest_leg_m(instance)).all())


def solve_tsp_model(ctx: SolveContext) -> Outcome:
    """Solve a one-UAV instance without deadlines or link limits as a TSP. The tour
    that minimises distance also minimises energy (hover energy is fixed), so a
    battery the optimal tour exceeds proves the instance infeasible."""
    instance = ctx.instance
    xy = np.vstack([instance.depot_xy[0], instance.task_xy])
    tour, bound_m, optimal = solve_tsp(xy, ctx.budget)
    ctx.stats["bound_m"] = bound_m
    ctx.raise_bound(bound_m / instance.speed_mps[0] + float(instance.transmission_s.sum()),
                    "TSP")  # m = 1: avg = makespan
    if tour is None:
        return Outcome()
    kept = ctx.offer([[v - 1 for v in tour]], "TSP")
    if optimal and not kept and ctx.routes is None:
        # The optimal tour is not a plan: only the battery can be what it breaks.
        return Outcome(closed=True, infeasible="the shortest tour needs more energy than "
                       "the battery")
    return Outcome(closed=optimal)
