"""OR-Tools routing: the incumbent plan for the exact solver, and a method of its own;
and OR-Tools' max-flow, for the arc model's cut separation (:class:`MaxFlow`).

This is the only module of mdcopt that imports ortools (its API moves between
versions). The instance maps onto the routing model as follows:

* nodes 0..n-1 are the tasks, node n+i the depot of UAV i (start and end of vehicle i);
* the arc cost of vehicle i is the flight time of the leg plus the transmission at its
  tail, so a route's cost is its completion time (objective ``avg``); ``makespan``
  adds a global span cost on the time dimension;
* coverage: ``VehicleVar(task).SetValues([-1] + allowed)`` (``SetAllowedVehiclesForIndex``
  raises a TypeError from Python in ortools 9.15);
* deadlines: the cumul of the time dimension at a task is its arrival; its maximum is
  the deadline minus the transmission time;
* battery: an energy dimension with per-vehicle capacity;
* link radius: arcs removed with ``NextVar(i).RemoveValue(j)`` (for every vehicle) or
  forbidden per vehicle by a constraint where UAV altitudes differ.

All floats become integers in :func:`mdcopt.models.scaling.scaled` alone: transit times
and energies are rounded up, limits down, so OR-Tools' plans are feasible in the real
numbers too. The plan is re-scored by the evaluator; OR-Tools' own objective is never
reported.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
from numpy.typing import NDArray
from ortools.constraint_solver import pywrapcp, routing_enums_pb2
from ortools.graph.python import max_flow

from mdcopt.evaluator import evaluate, no_plan_result
from mdcopt.feasibility import plan_cap_s
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeBudget, unlimited
from mdcopt.models.scaling import ENERGY_SCALE, TIME_SCALE, scaled
from mdcopt.plan import Plan
from mdcopt.result import Objective, Result
from mdcopt.tolerances import within


def incumbent_budget_s(n: int, time_limit_s: float, objective: Objective = "avg") -> float:
    """The plans' share of an exact solve: for ``avg`` OR-Tools', 0.5 s + 4 ms x n^2
    (0.7 s for 7 tasks, 2.1 s for 20, 10 s for 50), at most a tenth of the limit and
    10 s. Its plan
    is the upper bound the exact models prove against; on the n = 50 centre scenario,
    with Python callbacks, 3 s gave 132.89 and 10 s 130.78, the optimum; with the C++
    tables (:func:`_register`) 2 s give 132.00 and 6 s the optimum.

    For ``makespan`` six times that, at most a tenth of the limit and 60 s, of which
    OR-Tools gets half and PyVRP's descending caps the other
    (:data:`mdcopt.models.exact.MAKESPAN_CAPS_SHARE`): the span cost's search improves
    for longer, and its plan is also the cap of the route-time cuts
    (:mod:`mdcopt.models.arcs.makespan_cuts`). Measured before the caps (n = 50, seed 0,
    the even halves of :func:`ortools_searches`, better plan of the two): 3 UAVs from the
    centre 189.59 in 10 s, 184.08 in 30 s, 183.71 in 60 s; edge take-off 169.63,
    168.68, 168.13. End to end (the nine n = 50 cells, seed 0, 600 s, before the cap
    covers), the mean's 10 s share against this one left the 2-UAV cell at 1.73 %
    against 1.52 %, clustered at 4.08 % against 2.93 %, 3 UAVs at 7.72 % against
    5.08 %, hover 10-30 at 2.88 % against 2.04 %, and proved three cells either way."""
    factor, most_s = (6.0, 60.0) if objective == "makespan" else (1.0, 10.0)
    return min(most_s, 0.5 + factor * 0.004 * n * n, max(0.5, 0.1 * time_limit_s))


SOLUTIONS_PER_S_N15 = 45_000.0
"""Solutions a counted search (:func:`search_solution_limit`) may find per second of
its share, times n^-1.5. Measured here (OR-Tools 9.15, one core, guided local search,
both starts, the centre, edge and corner take-offs): about 1,060 solutions/s at
n = 20, 200-250 at n = 50 and 56-93 at n = 100. At n = 50 a 3 s share allows 381
solutions; with 466 (55,000 here), the 60 s solves' two searches of the centre cell
(seeds 0-19, two processes at a time) took 4.1-6.0 s of their 6 s, some of them the
whole share. A slower machine reaches the share first, and then its plans depend on
the time as before."""


def search_solution_limit(n: int, share_s: float) -> int:
    """How many solutions a counted OR-Tools search of ``share_s`` seconds may find
    at n tasks (:data:`SOLUTIONS_PER_S_N15`)."""
    return max(1, int(SOLUTIONS_PER_S_N15 * share_s / max(n, 1) ** 1.5))


def _register(routing: pywrapcp.RoutingModel, manager: pywrapcp.RoutingIndexManager,
              table: np.ndarray) -> int:
    """A transit callback of a node-by-node integer table: a matrix OR-Tools reads in
    C++ where this version has ``RegisterTransitMatrix``, else a Python callback.
    Measured (n = 50, 5 s, 10 seeds each, one run each): % above the best bound,
    centre take-off 2.92 -> 1.79 on average, corners 0.89 -> 0.70."""
    if hasattr(routing, "RegisterTransitMatrix"):
        return int(routing.RegisterTransitMatrix(table.tolist()))

    def callback(a: int, b: int) -> int:
        return int(table[manager.IndexToNode(a), manager.IndexToNode(b)])

    return int(routing.RegisterTransitCallback(callback))


def heuristic_start(instance: Instance) -> list[list[int]] | None:
    """SC-MDC-TA-strict's plan, if it serves every task: a first solution for OR-Tools,
    whose own construction heuristics can fail under tight deadlines."""
    from mdcopt.heuristics.sc_mdc_ta import solve_sc_mdc_ta

    seed = solve_sc_mdc_ta(instance, strict=True)
    if not seed.feasible:
        return None
    return [[instance.task_index[t] for t in seed.routes[u.id]] for u in instance.uavs]


def ortools_routes(instance: Instance, objective: Objective = "avg", time_limit_s: float = 5.0,
                   allow_drop: bool = False, initial: list[list[int]] | None = None,
                   budget: TimeBudget | None = None, solution_limit: int | None = None
                   ) -> list[list[int]] | None:
    """Routes (task indices per UAV) found by OR-Tools, or ``None`` if it found none.

    With ``budget``, the search gets at most what is left of it (instead of
    ``time_limit_s``) and stops when the budget is interrupted (Ctrl-C). With
    ``solution_limit``, it also stops after that many solutions: a search that stops
    there, not at the time limit, gives the same plan on every run."""
    n, m = instance.n, instance.m
    if n == 0:
        return [[] for _ in range(m)]
    xy = np.vstack([instance.task_xy, instance.depot_xy])
    dist = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    tran = np.concatenate([instance.transmission_s, np.zeros(m)])
    depots = [n + i for i in range(m)]
    manager = pywrapcp.RoutingIndexManager(n + m, m, depots, depots)
    routing = pywrapcp.RoutingModel(manager)
    solver = routing.solver()

    time_cb, energy_cb = [], []
    for i in range(m):
        leg_time = scaled(dist / instance.speed_mps[i] + tran[:, None], TIME_SCALE, up=True)
        leg_energy = scaled(dist * instance.fly_energy_per_m_j[i]
                            + instance.hover_power_w * tran[:, None], ENERGY_SCALE, up=True)

        time_cb.append(_register(routing, manager, leg_time))
        energy_cb.append(_register(routing, manager, leg_energy))
        routing.SetArcCostEvaluatorOfVehicle(time_cb[i], i)

    horizon = int(scaled(plan_cap_s(instance) + 1.0, TIME_SCALE, True))
    routing.AddDimensionWithVehicleTransits(time_cb, 0, horizon, True, "time")
    time_dim = routing.GetDimensionOrDie("time")
    if objective == "makespan":
        time_dim.SetGlobalSpanCostCoefficient(100)
    for j in range(n):
        if math.isfinite(instance.deadline_s[j]):
            latest = scaled(instance.deadline_s[j] - instance.transmission_s[j], TIME_SCALE, False)
            time_dim.CumulVar(manager.NodeToIndex(j)).SetMax(max(int(latest), 0))
    if np.isfinite(instance.battery_j).any():
        capacity = [int(c) for c in scaled(instance.battery_j, ENERGY_SCALE, up=False)]
        routing.AddDimensionWithVehicleTransitAndCapacity(energy_cb, 0, capacity, True, "energy")

    ii, jj = np.arange(m)[:, None], np.arange(n)[None, :]
    covered = instance.covers(ii, jj)
    link = instance.link_radius_m(ii, jj)  # (m, n): the longest leg into task j for UAV i
    for j in range(n):
        index = manager.NodeToIndex(j)
        allowed = [int(i) for i in np.flatnonzero(covered[:, j])]
        routing.VehicleVar(index).SetValues([-1, *allowed])
        if allow_drop:
            routing.AddDisjunction([index], int(horizon) * 10)
    for i in range(m):
        start = routing.Start(i)
        for j in np.flatnonzero(~within(dist[n + i, :n], link[i])).tolist():
            routing.NextVar(start).RemoveValue(manager.NodeToIndex(j))
    for a in range(n):
        too_long = ~within(dist[a, :n][None, :], link)  # (m, n)
        for b in np.flatnonzero(too_long.all(axis=0)).tolist():
            if b != a:
                routing.NextVar(manager.NodeToIndex(a)).RemoveValue(manager.NodeToIndex(b))
        for b in np.flatnonzero(too_long.any(axis=0) & ~too_long.all(axis=0)).tolist():
            is_arc = solver.IsEqualCstVar(routing.NextVar(manager.NodeToIndex(a)),
                                          manager.NodeToIndex(b))
            for i in np.flatnonzero(too_long[:, b]).tolist():
                on_uav = solver.IsEqualCstVar(routing.VehicleVar(manager.NodeToIndex(a)), i)
                solver.Add(is_arc + on_uav <= 1)

    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    params.local_search_metaheuristic = (
        routing_enums_pb2.LocalSearchMetaheuristic.GUIDED_LOCAL_SEARCH)
    if budget is not None:
        time_limit_s = budget.left_s()
    params.time_limit.FromMilliseconds(max(1, int(time_limit_s * 1000)))
    if solution_limit is not None:
        params.solution_limit = solution_limit
    # The transit tables are read in C++; Python (and so the budget's Ctrl-C handler,
    # which calls CancelSearch: the search ends with its best solution) runs at each
    # solution the search finds.
    routing.AddAtSolutionCallback(lambda: None)
    with (budget or unlimited()).on_interrupt(routing.CancelSearch):
        if initial is not None:
            routing.CloseModelWithParameters(params)
            assignment = routing.ReadAssignmentFromRoutes(initial, True)
            solution = routing.SolveFromAssignmentWithParameters(assignment, params)
        else:
            solution = routing.SolveWithParameters(params)
    if solution is None:
        return None
    routes: list[list[int]] = []
    for i in range(m):
        index = solution.Value(routing.NextVar(routing.Start(i)))
        route = []
        while not routing.IsEnd(index):
            route.append(manager.IndexToNode(index))
            index = solution.Value(routing.NextVar(index))
        routes.append(route)
    return routes


def ortools_searches(instance: Instance, objective: Objective, budget: TimeBudget,
                     start: list[list[int]] | None, allow_drop: bool = False,
                     counted: bool = False) -> list[tuple[str, list[list[int]]]]:
    """OR-Tools' plans within ``budget``, as (where its search started, routes): half of
    the time from ``start`` (SC-MDC-TA-strict's plan, :func:`heuristic_start`), half
    from OR-Tools' own first solution; without ``start``, all of it from OR-Tools' own
    first solution with every task droppable (only plans that serve every task are
    returned unless ``allow_drop``). Neither start is the better one
    everywhere: n = 50, 3 s each, the centre take-off scenarios of
    ``benchmarks/exact.py`` seeds 0 and 2 give 130.775 and 128.635 from SC-MDC-TA-strict's
    plan, 132.003 and 124.390 (the optimum) from OR-Tools' own.

    With ``counted``, each search with no task droppable also stops after
    :func:`search_solution_limit` solutions for its share: where that comes first, the
    plans are the same on every run (the exact solver's incumbents). A search with
    droppable tasks stays timed: putting the tasks back in takes solutions of its own
    (with ``--deadline-slack 0.1-0.4``, edge seed 0, 6 s: 172.166 counted against
    166.406 timed)."""
    if start is not None:
        starts: list[tuple[str, list[list[int]] | None, bool]] = [
            ("SC-MDC-TA-strict's plan", start, allow_drop),
            ("its own first solution", None, allow_drop)]
    else:
        # Where SC-MDC-TA-strict finds no plan the limits are tight, and there OR-Tools'
        # first-solution heuristic can fail outright (it then searches its whole share
        # for nothing); with every task droppable at a high price it always has a first
        # solution, and its local search puts the tasks back in (paper/exact.md, §5).
        starts = [("its own first solution, tasks droppable", None, True)]
    plans = []
    # From the even split at the start, not from the time left: a search that stopped
    # at its count would otherwise change the next one's.
    limit = search_solution_limit(instance.n, budget.limit_s / len(starts)) if counted else None
    for i, (name, initial, droppable) in enumerate(starts):
        share = budget.share(budget.left_s() / (len(starts) - i))  # an even part of what is left
        if share.expired:
            break
        routes = ortools_routes(instance, objective, allow_drop=droppable, initial=initial,
                                budget=share, solution_limit=None if droppable else limit)
        if routes is not None and (allow_drop or sum(map(len, routes)) == instance.n):
            plans.append((name, routes))
    return plans


def solve_ortools(instance: Instance, objective: Objective = "avg", time_limit_s: float = 5.0,
                  allow_drop: bool = False) -> Result:
    """OR-Tools routing alone (guided local search for ``time_limit_s``, in two halves:
    :func:`ortools_searches`), the better plan by the evaluator. Its plans carry no
    bound: the status is at best ``feasible``."""
    budget = TimeBudget(time_limit_s)
    results = [evaluate(instance, Plan.from_indices(instance, routes), objective=objective,
                        method="ortools", allow_drop=allow_drop)
               for _, routes in ortools_searches(instance, objective, budget,
                                                 heuristic_start(instance), allow_drop)]
    runtime = budget.elapsed_s()
    if not results:
        return no_plan_result(instance, objective=objective, method="ortools",
                              status="no_solution", allow_drop=allow_drop, runtime_s=runtime,
                              message="OR-Tools found no plan in the time limit")
    best = min(results, key=_rank)
    return dataclasses.replace(best, runtime_s=runtime)


def _rank(result: Result) -> tuple[int, int, float]:
    """Fewer unserved tasks, then fewer violations, then the lower objective."""
    objective = math.inf if result.objective_s is None else result.objective_s
    return (len(result.unserved), len(result.violations), objective)


class MaxFlow:
    """Maximum flows on one directed graph of integer capacities, one sink at a time
    (OR-Tools' push-relabel ``SimpleMaxFlow``).

    The arc model's separation solves one per task on each LP solution: with scipy's
    ``maximum_flow`` each took 0.3-0.7 ms at n = 50, almost all of it in building its
    sparse matrices, 5.2 s of a 60 s solve (edge take-off, seed 5); here 15 us.

    Parameters
    ----------
    capacity
        (nodes, nodes) integer capacities; capacity[a, b] > 0 is an arc a -> b.
    """

    def __init__(self, capacity: NDArray[np.int64]):
        self._flow = max_flow.SimpleMaxFlow()
        tails, heads = np.nonzero(capacity > 0)
        if len(tails):
            self._flow.add_arcs_with_capacity(tails, heads, capacity[tails, heads])
        if len(capacity) > 1:
            # OR-Tools' graph holds the nodes up to the largest one an arc touches: with
            # a sink beyond it, its solve did not run and its cut was the source alone
            # (found by the property test). An arc of no capacity makes every node one.
            self._flow.add_arc_with_capacity(0, len(capacity) - 1, 0)

    def value(self, source: int, sink: int) -> int:
        """The maximum flow from ``source`` to ``sink`` (0 if no arc touches them)."""
        if source == sink:
            raise ValueError("the source is the sink")
        status = self._flow.solve(source, sink)
        if status != max_flow.SimpleMaxFlow.OPTIMAL:
            raise RuntimeError(f"OR-Tools max-flow ended with status {status}")
        return int(self._flow.optimal_flow())

    def source_side(self) -> set[int]:
        """After :meth:`value`: the nodes the source reaches in the residual graph of
        that maximum flow (the source side of the minimum cut nearest the source, the
        same for every maximum flow)."""
        return {int(v) for v in self._flow.get_source_side_min_cut()}


TOUR_SCALE = 1000.0
"""Distances become integers for :func:`short_tour` at this many units per metre."""


def short_tour(xy: NDArray[np.float64]) -> list[int]:
    """A short tour through the points ``xy`` from node 0, as the nodes 1.. in order:
    OR-Tools' cheapest-arc tour improved by its local search to a local optimum (no
    metaheuristic, so the same tour on every run). Not proven shortest: a quick
    witness that a tour this short exists (the rounded battery cuts' check,
    :mod:`mdcopt.models.arcs.battery_count_cuts`)."""
    nodes = len(xy)
    if nodes <= 3:
        return list(range(1, nodes))
    dist = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    manager = pywrapcp.RoutingIndexManager(nodes, 1, 0)
    routing = pywrapcp.RoutingModel(manager)
    routing.SetArcCostEvaluatorOfAllVehicles(
        _register(routing, manager, np.rint(dist * TOUR_SCALE).astype(np.int64)))
    params = pywrapcp.DefaultRoutingSearchParameters()
    params.first_solution_strategy = routing_enums_pb2.FirstSolutionStrategy.PATH_CHEAPEST_ARC
    solution = routing.SolveWithParameters(params)
    order, index = [], solution.Value(routing.NextVar(routing.Start(0)))
    while not routing.IsEnd(index):
        order.append(manager.IndexToNode(index))
        index = solution.Value(routing.NextVar(index))
    return order
