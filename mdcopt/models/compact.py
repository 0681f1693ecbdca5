"""The teaching model: a compact 3-index arc-flow MILP of the paper's problem (15).

Read it next to ``paper/formulation.md``. For each UAV k (depot node ``0``) and task
nodes j = 1..n:

* ``x[k, a, b]`` = 1 if UAV k flies the leg a -> b; ``y[k, j]`` = 1 if k serves j;
* ``t[k, j]`` the finish time of task j on k's route (arrival + transmission), s.

Constraints carry the paper's labels:

* ``every_task_once_15ef[j]``: each task served by exactly one UAV (15e-f);
* ``coverage_15a[k, j]``: only tasks within k's coverage radius (15a);
* ``link_15b[k, a, b]``: no leg into a task longer than its link radius (15b);
* ``energy_15c[k]``: fly power x flight time + hover power x hover time <= battery (15c);
* ``deadline_15d[k, j]``: finish time <= deadline (15d);
* ``flow_out``, ``flow_in``, ``depot_out``, ``depot_in``: each route is a path from the
  depot through the tasks it serves and back;
* ``time_first``, ``time_chain``: finish times along the route (Miller-Tucker-Zemlin
  style with big-M); they also exclude subtours.

Objective ``avg``: (1/m) sum_k [sum of k's leg times + sum of k's transmission times]
(eq. 15); ``makespan``: z >= each UAV's completion time. The model is fine for a
handful of tasks and teaches the problem; :mod:`mdcopt.models.exact` is the one that
scales.
"""

from __future__ import annotations

import itertools
import math

import numpy as np
import pyomo.environ as pyo

from mdcopt.feasibility import drop_cost_s, route_time_cap_s
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeUp
from mdcopt.models.context import Outcome, SolveContext
from mdcopt.models.mip import run_mip
from mdcopt.result import Objective
from mdcopt.tolerances import within

DEPOT = 0


def _node_xy(instance: Instance, k: int, a: int) -> np.ndarray:
    return instance.depot_xy[k - 1] if a == DEPOT else instance.task_xy[a - 1]


def _leg_m(model: pyo.ConcreteModel, k: int, a: int, b: int) -> float:
    return float(np.hypot(*(_node_xy(model.instance, k, a) - _node_xy(model.instance, k, b))))


# ----- rules ------------------------------------------------------------------------------
def every_task_once_rule(model: pyo.ConcreteModel, j: int) -> pyo.Expression:
    """(15e-f): every task is served by exactly one UAV (at most one with drops)."""
    served = sum(model.y[k, j] for k in model.K)
    return served <= 1 if model.allow_drop else served == 1


def coverage_rule(model: pyo.ConcreteModel, k: int, j: int) -> pyo.Expression:
    """(15a): d0_kj <= r_th, else y[k, j] = 0."""
    inst = model.instance
    if inst.covers(k - 1, j - 1):
        return pyo.Constraint.Skip
    return model.y[k, j] == 0


def link_rule(model: pyo.ConcreteModel, k: int, a: int, b: int) -> pyo.Expression:
    """(15b): a leg into task b no longer than b's link radius; the return is exempt."""
    if b == DEPOT:
        return pyo.Constraint.Skip
    radius = float(model.instance.link_radius_m(k - 1, b - 1))
    if within(_leg_m(model, k, a, b), radius):
        return pyo.Constraint.Skip
    return model.x[k, a, b] == 0


def flow_out_rule(model: pyo.ConcreteModel, k: int, j: int) -> pyo.Expression:
    """A served task is left exactly once."""
    return sum(model.x[k, j, b] for b in model.N if b != j) == model.y[k, j]


def flow_in_rule(model: pyo.ConcreteModel, k: int, j: int) -> pyo.Expression:
    """A served task is entered exactly once."""
    return sum(model.x[k, a, j] for a in model.N if a != j) == model.y[k, j]


def depot_out_rule(model: pyo.ConcreteModel, k: int) -> pyo.Expression:
    """Each UAV takes off at most once."""
    return sum(model.x[k, DEPOT, j] for j in model.J) <= 1


def depot_in_rule(model: pyo.ConcreteModel, k: int) -> pyo.Expression:
    """... and lands as often as it takes off."""
    return (sum(model.x[k, j, DEPOT] for j in model.J)
            == sum(model.x[k, DEPOT, j] for j in model.J))


def time_first_rule(model: pyo.ConcreteModel, k: int, j: int) -> pyo.Expression:
    """Finish time of a first task: flight from the depot plus transmission, s."""
    inst = model.instance
    start = _leg_m(model, k, DEPOT, j) / inst.speed_mps[k - 1] + inst.transmission_s[j - 1]
    return model.t[k, j] >= start - model.big_m[k] * (1 - model.x[k, DEPOT, j])


def time_chain_rule(model: pyo.ConcreteModel, k: int, a: int, b: int) -> pyo.Expression:
    """t[b] >= t[a] + leg time + transmission at b, if k flies a -> b (no subtours)."""
    if a == b or DEPOT in (a, b):
        return pyo.Constraint.Skip
    inst = model.instance
    step = _leg_m(model, k, a, b) / inst.speed_mps[k - 1] + inst.transmission_s[b - 1]
    return model.t[k, b] >= model.t[k, a] + step - model.big_m[k] * (1 - model.x[k, a, b])


def deadline_rule(model: pyo.ConcreteModel, k: int, j: int) -> pyo.Expression:
    """(15d): finish time <= deadline, s."""
    deadline = model.instance.deadline_s[j - 1]
    if not math.isfinite(deadline):
        return pyo.Constraint.Skip
    return model.t[k, j] <= deadline


def route_time_expr(model: pyo.ConcreteModel, k: int) -> pyo.Expression:
    """Completion time of UAV k: its leg times plus its transmission times, s."""
    inst = model.instance
    legs = sum(_leg_m(model, k, a, b) * model.x[k, a, b] for (kk, a, b) in model.A if kk == k)
    hover = sum(inst.transmission_s[j - 1] * model.y[k, j] for j in model.J)
    return legs / inst.speed_mps[k - 1] + hover


def energy_rule(model: pyo.ConcreteModel, k: int) -> pyo.Expression:
    """(15c): fly power x flight time + hover power x hover time <= battery, J."""
    inst = model.instance
    battery = inst.battery_j[k - 1]
    if not math.isfinite(battery):
        return pyo.Constraint.Skip
    flight_s = sum(_leg_m(model, k, a, b) * model.x[k, a, b]
                   for (kk, a, b) in model.A if kk == k) / inst.speed_mps[k - 1]
    hover_s = sum(inst.transmission_s[j - 1] * model.y[k, j] for j in model.J)
    return inst.fly_power_w[k - 1] * flight_s + inst.hover_power_w * hover_s <= battery


def avg_objective_rule(model: pyo.ConcreteModel) -> pyo.Expression:
    """(15): mean completion time over all m UAVs, s."""
    served = sum(model.y[k, j] for k in model.K for j in model.J)
    penalty = model.drop_cost * (len(model.J) - served) if model.allow_drop else 0.0
    return sum(model.completion_s[k] for k in model.K) / len(model.K) + penalty


def makespan_rule(model: pyo.ConcreteModel, k: int) -> pyo.Expression:
    """z >= completion time of each UAV, s."""
    return model.z >= model.completion_s[k]


def makespan_objective_rule(model: pyo.ConcreteModel) -> pyo.Expression:
    """The largest completion time, s."""
    served = sum(model.y[k, j] for k in model.K for j in model.J)
    penalty = model.drop_cost * (len(model.J) - served) if model.allow_drop else 0.0
    return model.z + penalty


def build_compact_model(instance: Instance, objective: Objective = "avg",
                        allow_drop: bool = False) -> pyo.ConcreteModel:
    """Build the compact arc-flow MILP of problem (15) as a Pyomo ``ConcreteModel``.

    Parameters
    ----------
    instance
        The problem.
    objective
        ``"avg"`` (eq. 15) or ``"makespan"``.
    allow_drop
        Tasks may stay unserved, each at a cost above any plan's objective (so the
        model serves as many as it can first).

    Returns
    -------
    pyomo.environ.ConcreteModel
        Indices are 1-based: UAV k is ``instance.uavs[k - 1]``, task j is
        ``instance.tasks[j - 1]``, node 0 is the UAV's own depot.
    """
    n, m = instance.n, instance.m
    model = pyo.ConcreteModel(name="mdc_compact")
    model.instance = instance
    model.allow_drop = allow_drop
    model.K = pyo.RangeSet(1, m, doc="UAVs")
    model.J = pyo.RangeSet(1, n, doc="tasks")
    model.N = pyo.RangeSet(0, n, doc="nodes: 0 = the UAV's depot, 1..n = tasks")
    model.A = pyo.Set(initialize=[(k, a, b) for k in range(1, m + 1) for a in range(n + 1)
                                  for b in range(n + 1) if a != b and not (a == b == DEPOT)],
                      dimen=3, doc="legs a -> b of UAV k")
    model.big_m = pyo.Param(model.K, initialize={
        k: route_time_cap_s(instance, k - 1) + 1.0 for k in range(1, m + 1)},
        doc="longest conceivable route time, s (big-M of the time rows)")
    model.drop_cost = pyo.Param(initialize=drop_cost_s(instance),
                                doc="cost of an unserved task, s")

    model.x = pyo.Var(model.A, domain=pyo.Binary, doc="UAV k flies leg a -> b")
    model.y = pyo.Var(model.K, model.J, domain=pyo.Binary, doc="UAV k serves task j")
    model.t = pyo.Var(model.K, model.J, domain=pyo.NonNegativeReals,
                      doc="finish time of task j on UAV k's route, s")

    model.every_task_once_15ef = pyo.Constraint(model.J, rule=every_task_once_rule,
                                                doc="each task served once (15e-f)")
    model.coverage_15a = pyo.Constraint(model.K, model.J, rule=coverage_rule,
                                        doc="d0_kj <= coverage radius (15a), m")
    model.link_15b = pyo.Constraint(model.A, rule=link_rule,
                                    doc="leg into a task <= its link radius (15b), m")
    model.flow_out = pyo.Constraint(model.K, model.J, rule=flow_out_rule, doc="leave once")
    model.flow_in = pyo.Constraint(model.K, model.J, rule=flow_in_rule, doc="enter once")
    model.depot_out = pyo.Constraint(model.K, rule=depot_out_rule, doc="take off at most once")
    model.depot_in = pyo.Constraint(model.K, rule=depot_in_rule, doc="land after take-off")
    model.time_first = pyo.Constraint(model.K, model.J, rule=time_first_rule,
                                      doc="finish time of a first task, s")
    model.time_chain = pyo.Constraint(model.A, rule=time_chain_rule,
                                      doc="finish times along the route, s")
    model.deadline_15d = pyo.Constraint(model.K, model.J, rule=deadline_rule,
                                        doc="finish time <= deadline (15d), s")
    model.completion_s = pyo.Expression(model.K, rule=route_time_expr,
                                        doc="completion time of UAV k, s")
    model.energy_15c = pyo.Constraint(model.K, rule=energy_rule,
                                      doc="route energy <= battery (15c), J")
    if objective == "makespan":
        model.z = pyo.Var(domain=pyo.NonNegativeReals, doc="makespan, s")
        model.makespan_def = pyo.Constraint(model.K, rule=makespan_rule, doc="z >= t_k, s")
        model.objective = pyo.Objective(rule=makespan_objective_rule, sense=pyo.minimize,
                                        doc="makespan, s")
    else:
        model.objective = pyo.Objective(rule=avg_objective_rule, sense=pyo.minimize,
                                        doc="mean completion time over all UAVs (15), s")
    return model


def set_plan(model: pyo.ConcreteModel, routes: list[list[int]]) -> None:
    """Give the model's variables the values of a plan (a warm start)."""
    inst = model.instance
    for var in model.x.values():
        var.set_value(0)
    for var in model.y.values():
        var.set_value(0)
    for var in model.t.values():
        var.set_value(0.0)
    for k, route in enumerate(routes, start=1):
        if not route:
            continue
        nodes = [DEPOT, *[j + 1 for j in route], DEPOT]
        clock = 0.0
        for a, b in itertools.pairwise(nodes):
            model.x[k, a, b].set_value(1)
            if b != DEPOT:
                clock += _leg_m(model, k, a, b) / inst.speed_mps[k - 1] + inst.transmission_s[b - 1]
                model.y[k, b].set_value(1)
                model.t[k, b].set_value(clock)
    if hasattr(model, "z"):
        model.z.set_value(max(pyo.value(model.completion_s[k]) for k in model.K))


def read_plan(model: pyo.ConcreteModel) -> list[list[int]]:
    """The routes (task indices, 0-based) of a solved model."""
    routes = []
    n = len(model.J)
    for k in model.K:
        route, a = [], DEPOT
        for _ in range(n + 1):
            b = next((b for b in model.N if b != a and (model.x[k, a, b].value or 0) > 0.5),
                     DEPOT)
            if b == DEPOT:
                break
            route.append(b - 1)
            a = b
        routes.append(route)
    return routes


def solve_compact(ctx: SolveContext) -> Outcome:
    """Build the compact model, warm-start it from the context's best plan, solve it
    with the context's solver; plans and bounds go to ``ctx``."""
    model = build_compact_model(ctx.instance, ctx.objective, ctx.allow_drop)
    if ctx.routes is not None:
        set_plan(model, ctx.routes)
    try:
        status = run_mip(model, ctx.solver, ctx.budget, warm=ctx.routes is not None)
    except TimeUp:
        return Outcome()
    if status.found:
        ctx.offer(read_plan(model), "compact model")
    if status.infeasible:
        return Outcome(closed=True, infeasible="the compact model has no solution (proven by "
                       f"{ctx.solver})")
    if not ctx.allow_drop:
        ctx.raise_bound(status.bound, "compact model")
    return Outcome(closed=status.optimal)
