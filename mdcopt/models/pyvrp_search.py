"""PyVRP: plans for the mean (eq. 15) and the makespan, as the exact solver's incumbent
and as a method.

This is the only module of mdcopt that imports pyvrp. PyVRP's hybrid genetic search
minimises a sum of route costs, which is the objective ``avg`` (the sum of the UAVs'
completion times over m); the makespan it serves by descending caps
(:func:`pyvrp_makespan_routes`: the sum again, with every route ending by a cap below
the best plan's makespan). The instance maps onto its model:

* one depot per UAV class (:func:`mdcopt.models.classes.uav_classes`), at the class's
  take-off point, and one vehicle type per class with ``|c|`` vehicles starting and
  ending there;
* the tasks are the clients: the service duration is the transmission time and the
  latest start ``tw_late`` is the deadline minus it;
* each class has a profile with the legs it may fly (coverage and link radius, as
  :func:`mdcopt.models.classes.class_data` has them): the duration is the flight
  time, the distance the energy with the hover at the leg's head, and the vehicle
  type's ``max_distance`` is the battery. A leg a class may not fly is left out: it
  costs PyVRP's missing value, set to :func:`_ceiling`, more energy than any route of
  the instance uses and than any battery (the ``max_distance`` of a class without a
  battery limit is just below it). PyVRP's own missing value (2^44) overflows its
  penalties: its search then never ends;
* the cost of a route is its duration (``unit_duration_cost = 1``, distance free),
  which is its completion time: no task has an earliest time, so no UAV waits;
* a makespan cap is each vehicle type's latest return (``tw_late``).

Every float becomes an integer in :func:`mdcopt.models.scaling.scaled` alone (costs
rounded up, limits down), so PyVRP's feasible plans are feasible in the real numbers
too. The plan is re-scored by the evaluator; PyVRP's own cost is never reported.
"""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pyvrp
from pyvrp import Location, Profile
from pyvrp.exceptions import PenaltyBoundWarning
from pyvrp.stop import MaxIterations, MultipleCriteria

from mdcopt.errors import OptionError
from mdcopt.evaluator import evaluate, no_plan_result
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import ClassData, class_data, uav_classes
from mdcopt.models.scaling import ENERGY_SCALE, TIME_SCALE, scaled
from mdcopt.plan import Plan
from mdcopt.result import Objective, Result


@dataclasses.dataclass(frozen=True)
class PyvrpData:
    """The PyVRP problem of an instance, and which UAVs each vehicle type stands for."""

    data: pyvrp.ProblemData
    classes: list[list[int]]


def pyvrp_data(instance: Instance) -> PyvrpData:
    """The instance as a PyVRP problem (see the module)."""
    model = pyvrp.Model()
    classes = uav_classes(instance)
    datas = [class_data(instance, c) for c in classes]
    ceiling = _ceiling(datas)
    # PyVRP takes the legs edge by edge: its coordinates only shape its neighbourhoods.
    homes = [model.add_location(instance.uavs[c[0]].x, instance.uavs[c[0]].y) for c in classes]
    depots = [model.add_depot(home) for home in homes]
    places = [model.add_location(x, y) for x, y in instance.task_xy.tolist()]
    latest = scaled(instance.deadline_s - instance.transmission_s, TIME_SCALE, up=False)
    service = scaled(instance.transmission_s, TIME_SCALE, up=True)
    for j, place in enumerate(places):
        model.add_client(place, service_duration=int(service[j]), tw_late=int(max(latest[j], 0)))
    for uavs, data, home, depot in zip(classes, datas, homes, depots, strict=True):
        profile = model.add_profile()
        battery = int(scaled(data.battery_j, ENERGY_SCALE, up=False))  # no limit: 2^52
        model.add_vehicle_type(len(uavs), start_depot=depot, end_depot=depot,
                               max_distance=min(battery, ceiling - 1), unit_distance_cost=0,
                               unit_duration_cost=1, profile=profile)
        _add_legs(model, profile, data, home, places)
    return PyvrpData(model.data(missing_value=ceiling), classes)


def capped(problem: PyvrpData, cap_s: float) -> PyvrpData:
    """``problem`` with every route ending by ``cap_s`` (each vehicle type's latest
    return, rounded down as every limit is)."""
    cap = int(scaled(cap_s, TIME_SCALE, up=False))
    # The latest start defaults to the latest return (as Model.add_vehicle_type sets it).
    types = [vt.replace(tw_late=cap, start_late=cap) for vt in problem.data.vehicle_types()]
    return dataclasses.replace(problem, data=problem.data.replace(vehicle_types=types))


def _ceiling(datas: list[ClassData]) -> int:
    """More (scaled) energy than any route uses: the dearest way into every task and
    the dearest way home, summed, of the dearest class; at least 2."""
    most = 1
    for data in datas:
        if data.size:
            into = np.maximum(data.out_j, np.max(data.leg_j, axis=0, initial=0.0))
            route_j = float(into.sum() + data.back_j.max())
            most = max(most, int(scaled(route_j, ENERGY_SCALE, up=True)) + data.size + 1)
    return most + 1


def _add_legs(model: pyvrp.Model, profile: Profile, data: ClassData, home: Location,
              places: list[Location]) -> None:
    """The legs class ``data`` may fly, in its profile."""
    own = [places[int(t)] for t in data.tasks]
    out_s = scaled(data.out_s, TIME_SCALE, up=True)
    out_j = scaled(data.out_j, ENERGY_SCALE, up=True)
    back_s = scaled(data.back_s, TIME_SCALE, up=True)
    back_j = scaled(data.back_j, ENERGY_SCALE, up=True)
    leg_s = scaled(data.leg_s, TIME_SCALE, up=True)
    leg_j = scaled(data.leg_j, ENERGY_SCALE, up=True)
    model.add_edge(home, home, 0, 0, profile=profile)
    for b, place in enumerate(own):
        if data.out_ok[b]:
            model.add_edge(home, place, int(out_j[b]), int(out_s[b]), profile=profile)
        model.add_edge(place, home, int(back_j[b]), int(back_s[b]), profile=profile)
    for a, b in zip(*np.nonzero(data.leg_ok), strict=True):
        model.add_edge(own[a], own[b], int(leg_j[a, b]), int(leg_s[a, b]), profile=profile)


def pyvrp_budget_s(n: int, time_limit_s: float) -> float:
    """PyVRP's share of an exact solve for the mean: what OR-Tools' share
    (:func:`mdcopt.models.routing.incumbent_budget_s`) leaves of a tenth of the limit,
    at most as much as that share. None at n = 50 with a 60 s limit (OR-Tools' 6 s are
    the tenth), 10 s from 200 s on. Measured (n = 50, 10 s each, seed 0 of the nine
    cells with ``--deadline-slack 0.1-0.4``, and seeds 1-2 of 2 UAVs from the centre):
    the same plan on seven cells, PyVRP's 0.03 % better on clustered, OR-Tools' 0.25 %
    better on edge; on 2 UAVs seeds 1 and 2 PyVRP's 260.199 and 254.598 against
    OR-Tools' 266.979 and 258.776 (``benchmarks/incumbents.py``). At 60 s the proofs
    keep their time: the plans there were measured first against the 60 s exact
    solves' (centre seeds 0, 4-6, 9-11, 14, 15, 18; PyVRP's 6 s nowhere better).
    Against OR-Tools' 6 s alone, PyVRP and OR-Tools 3 s each do better (centre and edge
    seeds 0-9: 0.048 % and 0 % above the best of the three splits on average, OR-Tools
    alone 0.293 % and 0.113 %), but end to end at 60 s that split proved the same
    seeds (centre and edge seeds 0-9, ``paper/exact.md``, section 5)."""
    from mdcopt.models.routing import incumbent_budget_s

    ortools_s = incumbent_budget_s(n, time_limit_s, "avg")
    return min(ortools_s, max(0.0, 0.1 * time_limit_s - ortools_s))


@dataclasses.dataclass
class _BudgetStop:
    """PyVRP's stopping criterion: the budget is used up, or the user interrupted."""

    budget: TimeBudget

    def __call__(self, best_cost: float) -> bool:
        del best_cost
        return self.budget.expired


ITERATIONS_PER_S = 600.0
"""Iterations a counted search (:func:`pyvrp_routes`) may make per second of its share.
Measured here (PyVRP 0.14, one core, 3 s, the centre, edge and corner take-offs):
1,900-3,800 iterations/s at n = 20, 750-1,650 at n = 50 and 800-1,020 at n = 100, so
that counted searches there stop at the count, after 35-80 % of their share (PyVRP's
plans at n = 50 were the same after 3 s and 12 s on five centre and edge seeds)."""


def pyvrp_routes(instance: Instance, budget: TimeBudget, initial: list[list[int]] | None = None,
                 seed: int = 0, counted: bool = False) -> list[list[int]] | None:
    """Routes (task indices per UAV) of PyVRP's best feasible plan within ``budget``
    (warm-started from ``initial``, a plan that serves every task), or ``None``.

    With ``counted``, the search also stops after :data:`ITERATIONS_PER_S` iterations
    per second of the budget: where that comes first, the plan is the same on every
    run. The objective is ``avg`` (see the module)."""
    if instance.n == 0:
        return [[] for _ in range(instance.m)]
    return _search(pyvrp_data(instance), instance, budget, initial, seed, counted)


def _search(problem: PyvrpData, instance: Instance, budget: TimeBudget,
            initial: list[list[int]] | None, seed: int, counted: bool
            ) -> list[list[int]] | None:
    """PyVRP's best feasible plan of ``problem`` (as :func:`pyvrp_routes`), or None."""
    start = None if initial is None else _solution(problem, instance, initial)
    with warnings.catch_warnings():
        # Its penalties at their cap only say that no feasible plan was found yet: the
        # result below says so too.
        warnings.simplefilter("ignore", PenaltyBoundWarning)
        stop: _BudgetStop | MultipleCriteria = _BudgetStop(budget)
        if counted:
            iterations = max(1, int(ITERATIONS_PER_S * budget.limit_s))
            stop = MultipleCriteria([stop, MaxIterations(iterations)])
        result = pyvrp.solve(problem.data, stop, seed=seed, collect_stats=False,
                             initial_solution=start)
    if not result.is_feasible():
        return None
    routes: list[list[int]] = [[] for _ in range(instance.m)]
    free = [list(c) for c in problem.classes]  # the UAVs of each vehicle type not yet flown
    for route in result.best.routes():
        routes[free[route.vehicle_type()].pop(0)] = [a.idx for a in route if a.is_client()]
    return routes


CAP_STEP_RTOL = 4e-3
"""The first cap of :func:`pyvrp_makespan_routes` lies this share of the best makespan
below it; after a probe that finds a plan under its cap, the step is doubled, after one
that finds none, halved..."""

CAP_STEP_MIN_RTOL = 2.5e-4
"""... and the search ends once it is less than this share of the best makespan (the
fifth halving of the first step, with no plan between)."""

CAP_PROBES = 8
"""Probes the budget of :func:`pyvrp_makespan_routes` is split into (each gets an equal
part of what is left)."""


def pyvrp_makespan_routes(instance: Instance, budget: TimeBudget,
                          initial: list[list[int]] | None = None, seed: int = 0,
                          counted: bool = False) -> list[list[int]] | None:
    """Routes of the best plan for the makespan PyVRP finds within ``budget``, by
    descending caps; ``None`` if it finds none.

    Each probe is a search for the mean (:func:`pyvrp_routes`) with every route ending
    by a cap, warm-started from the best plan so far (``initial``, else the mean's
    plan with no cap): the first cap is :data:`CAP_STEP_RTOL` of the best makespan
    below it; a probe's plan, scored by the evaluator, is the new best, and the next
    cap lies twice the step below its makespan (from a poor start the caps come down
    fast); a probe that finds none halves the step, down to :data:`CAP_STEP_MIN_RTOL`.
    ``counted`` counts each probe's iterations (:func:`pyvrp_routes`)."""
    if instance.n == 0:
        return [[] for _ in range(instance.m)]
    problem = pyvrp_data(instance)
    best, best_s = initial, _makespan_s(instance, initial)
    if not math.isfinite(best_s):  # no start, or one that is not a plan
        best = _search(problem, instance, budget.share(budget.left_s() / CAP_PROBES),
                       initial, seed, counted)
        best_s = _makespan_s(instance, best)
        if not math.isfinite(best_s):
            return None
    step_s = CAP_STEP_RTOL * best_s
    for probes_left in range(CAP_PROBES, 0, -1):
        if budget.expired or step_s < CAP_STEP_MIN_RTOL * best_s:
            break
        probe = budget.share(budget.left_s() / probes_left)
        routes = _search(capped(problem, best_s - step_s), instance, probe, best, seed,
                         counted)
        value_s = _makespan_s(instance, routes)
        if value_s < best_s:
            best, best_s, step_s = routes, value_s, 2 * step_s
        else:
            step_s /= 2
    return best


def _makespan_s(instance: Instance, routes: list[list[int]] | None) -> float:
    """The evaluator's makespan of a plan that serves every task (inf otherwise)."""
    if routes is None:
        return math.inf
    scored = evaluate(instance, Plan.from_indices(instance, routes), objective="makespan")
    if not scored.feasible or scored.unserved or scored.objective_s is None:
        return math.inf
    return scored.objective_s


def _solution(problem: PyvrpData, instance: Instance, plan: list[list[int]]
              ) -> pyvrp.Solution | None:
    """A plan (task indices per UAV) as PyVRP's solution; None if it leaves a task out."""
    if sum(map(len, plan)) != instance.n:
        return None
    routes = [pyvrp.Route(problem.data, plan[i], k)
              for k, uavs in enumerate(problem.classes) for i in uavs if plan[i]]
    return pyvrp.Solution(problem.data, routes)


def solve_pyvrp(instance: Instance, objective: Objective = "avg", time_limit_s: float = 5.0,
                allow_drop: bool = False, seed: int = 0) -> Result:
    """PyVRP's hybrid genetic search alone for ``time_limit_s``, from SC-MDC-TA-strict's
    plan where it serves every task (for ``makespan`` by descending caps,
    :func:`pyvrp_makespan_routes`); its plan scored by the evaluator. Its plans carry
    no bound: the status is at best ``feasible``.

    Raises
    ------
    OptionError
        For ``allow_drop``: PyVRP serves every task here.
    """
    if allow_drop:
        raise OptionError("the PyVRP method serves every task; use 'ortools' or 'exact' "
                          "to drop tasks", "allow_drop")
    from mdcopt.models.routing import heuristic_start

    budget = TimeBudget(time_limit_s)
    search = pyvrp_makespan_routes if objective == "makespan" else pyvrp_routes
    routes = search(instance, budget, heuristic_start(instance), seed)
    runtime = budget.elapsed_s()
    if routes is None:
        return no_plan_result(instance, objective=objective, method="pyvrp",
                              status="no_solution", runtime_s=runtime,
                              message="PyVRP found no feasible plan in the time limit")
    result = evaluate(instance, Plan.from_indices(instance, routes), objective=objective,
                      method="pyvrp")
    return dataclasses.replace(result, runtime_s=runtime)
