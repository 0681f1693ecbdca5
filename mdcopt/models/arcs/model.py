"""The arc-flow model: variables, the rows it starts with, and plans in its terms.

The exact model for large UAV classes; its cuts are in :mod:`mdcopt.models.arcs.cuts`
and its solve in :mod:`mdcopt.models.arcs.driver`.

For every UAV class c (interchangeable UAVs, :func:`mdcopt.models.routes.uav_classes`;
for the makespan objective every UAV is its own class), node 0 is the class's depot and
nodes 1..k the tasks it can serve (:class:`mdcopt.models.routes.ClassData`). A binary
``x[c, a, b]`` is 1 if a UAV of class c flies the leg a -> b; legs the link radius
forbids (15b) and tasks out of coverage (15a) have no variable at all.

* ``every_task_once_15ef[j]``: one leg into every task, over all classes;
* ``flow[c, a]``: a UAV of c that enters task a leaves it;
* ``fleet_size[c]``: at most |c| routes leave the depot;
* ``two_cycles[j, k]``: no a -> b -> a loop between two tasks;
* ``energy_15c_fleet[c]``: the class's legs use at most one battery per route flown;
* ``subtour_cuts``, separated exactly by max-flow on each LP before the integer solve,
  and for each loop of an integer solution: every task set is entered at least once
  (Dantzig, Fulkerson, Johnson in cut form), and, per class c, c enters a set at least
  as often as it enters any task of the set (a task c serves is reached from c's
  depot; this is what makes the LP strong with several depots);
* ``deadline_15d_cuts``: a route prefix P that misses a deadline is forbidden (a
  tournament cut: at most |P| - 1 of its first leg and its forward legs), and so is
  its shortest tail T that is late even from the earliest its first task can be done
  (at most |T| - 2 of its forward legs, wherever it starts);
* ``energy_15c_cuts``: for a task set S, the legs touching S, with the least energy
  spent before each task S is entered from and after each task it is left to, use at
  most one battery per entry (:func:`energy_cut`); added for the task set of each
  route of a solution that needs more than the battery.
* ``battery_15c_count_cuts``: a task set that no single route of any class can serve
  within its battery (a proven bound of its shortest tour) is entered at least twice
  (:mod:`mdcopt.models.arcs.battery_count_cuts`), separated on LP solutions.
* ``route_time_cuts`` (makespan): the same cut with times against the best plan's
  makespan, separated on LP solutions (:mod:`mdcopt.models.arcs.makespan_cuts`);
  ``route_time_probe_cuts``: the same against a lower cap, for one probe of
  :mod:`mdcopt.models.arcs.cap_probes` (emptied after it).

Where deadlines bind, :func:`add_time_flows` adds them as time flows (the block
``deadline_15d_flows``), so that no integer solution is late; and for a long solve whose
integer optima overfly the battery, :func:`add_energy_flows` adds a class's battery as
energy flows (``energy_15c_flows_<c>``), so that none does.

See ``paper/exact.md`` (section 4) for why each cut (and the flows) is valid.

The objective is linear in the legs: a route's completion time is the sum of its leg
times and transmission times, so ``avg`` = (1/m) sum over legs of (flight time +
transmission at the head) and ``makespan`` = z >= each UAV's completion time. Unlike
the teaching model (:mod:`mdcopt.models.compact`), there are no big-M time variables,
so the LP relaxation is the strong, TSP-like one, and deadlines and battery enter
only where a solution breaks them.

HiGHS has no lazy-constraint callback, so the cuts are added between re-solves of the
persistent model (as in :mod:`mdcopt.models.tsp`), for the solve's final solution and
for the improving solutions it reported on the way
(:class:`mdcopt.models.highs.ImprovingSolutions`); :mod:`mdcopt.models.arcs.driver`
solves a root LP, then branches on the number of routes flown (``route_count``).
Every model solved is a relaxation of its branch, so its bound is a proven lower bound
there; a solution that needs no cut is a feasible plan, and then the solve proves it
optimal within its branch.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Collection
from dataclasses import dataclass

import numpy as np
import pyomo.environ as pyo
from numpy.typing import NDArray

from mdcopt.instance import Instance
from mdcopt.models.classes import ClassData, class_data, route_cost_s, uav_classes
from mdcopt.result import Objective

DEPOT = 0


def arc_classes(instance: Instance, objective: Objective) -> list[list[int]]:
    """The UAV groups that share arc variables: interchangeable UAVs for ``avg``; one
    UAV each for ``makespan`` (its completion time needs its own legs)."""
    if objective == "makespan":
        return [[i] for i in range(instance.m)]
    return uav_classes(instance)


def leg_s(data: ClassData, a: int, b: int) -> float:
    """Flight time of the leg a -> b plus the transmission at b (0 at the depot), s."""
    if a == DEPOT:
        return float(data.out_s[b - 1] + data.tran_s[b - 1])
    if b == DEPOT:
        return float(data.back_s[a - 1])
    return float(data.leg_s[a - 1, b - 1] + data.tran_s[b - 1])


def leg_j(data: ClassData, a: int, b: int) -> float:
    """Energy of the leg a -> b, with the hover at b (none at the depot), J."""
    if a == DEPOT:
        return float(data.out_j[b - 1])
    if b == DEPOT:
        return float(data.back_j[a - 1])
    return float(data.leg_j[a - 1, b - 1])


def _arcs(datas: list[ClassData]) -> list[tuple[int, int, int]]:
    out = []
    for c, data in enumerate(datas):
        for b in range(data.size):
            if data.out_ok[b]:
                out.append((c, DEPOT, b + 1))
            out.append((c, b + 1, DEPOT))
            out.extend((c, a + 1, b + 1) for a in np.flatnonzero(data.leg_ok[:, b]).tolist())
    return out


# ----- rules ------------------------------------------------------------------------------
def every_task_once_rule(model: pyo.ConcreteModel, j: int) -> pyo.Expression:
    """(15e-f): one leg into every task, over all classes."""
    legs = model.into_task[j]
    if not legs:
        return pyo.Constraint.Infeasible
    return sum(model.x[arc] for arc in legs) == 1


def flow_rule(model: pyo.ConcreteModel, c: int, a: int) -> pyo.Expression:
    """A UAV of class c that enters task node a leaves it."""
    ins, outs = model.into[c, a], model.out_of[c, a]
    if not ins and not outs:
        return pyo.Constraint.Skip
    return sum(model.x[arc] for arc in ins) == sum(model.x[arc] for arc in outs)


def fleet_size_rule(model: pyo.ConcreteModel, c: int) -> pyo.Expression:
    """At most as many routes leave the depot as the class has UAVs."""
    outs = model.out_of[c, DEPOT]
    if not outs:
        return pyo.Constraint.Skip
    return sum(model.x[arc] for arc in outs) <= model.fleet[c]


def two_cycles_rule(model: pyo.ConcreteModel, j: int, k: int) -> pyo.Expression:
    """No a -> b -> a loop between two tasks (the smallest subtours)."""
    legs = model.between[j, k]
    if len(legs) < 2:
        return pyo.Constraint.Skip
    return sum(model.x[arc] for arc in legs) <= 1


def energy_fleet_rule(model: pyo.ConcreteModel, c: int) -> pyo.Expression:
    """(15c) summed over the class: its legs use at most one battery per route flown."""
    if not math.isfinite(model.battery_j[c]) or not model.arcs_of[c]:
        return pyo.Constraint.Skip
    return (sum(model.leg_j[arc] * model.x[arc] for arc in model.arcs_of[c])
            <= model.battery_j[c] * sum(model.x[arc] for arc in model.out_of[c, DEPOT]))


def avg_objective_rule(model: pyo.ConcreteModel) -> pyo.Expression:
    """(15): mean completion time over all UAVs, s."""
    return sum(model.leg_s[arc] * model.x[arc] for arc in model.A) / model.m


def makespan_rule(model: pyo.ConcreteModel, c: int) -> pyo.Expression:
    """z >= completion time of the (single) UAV of class c, s."""
    return model.z >= sum(model.leg_s[arc] * model.x[arc] for arc in model.arcs_of[c])


@dataclass(frozen=True)
class LegIndex:
    """The legs of ``model.A`` as arrays, in its order (the order of
    :func:`arc_values`): so that LP solutions are read as vectors."""

    cls: NDArray[np.intp]  # the leg's class
    tail: NDArray[np.intp]  # its nodes in the class (0: the depot)
    head: NDArray[np.intp]
    tail_task: NDArray[np.intp]  # its nodes over all classes (0: a depot, j + 1: task j)
    head_task: NDArray[np.intp]


def leg_index(arcs: list[tuple[int, int, int]], datas: list[ClassData]) -> LegIndex:
    """The :class:`LegIndex` of the legs ``arcs`` of the classes ``datas``."""
    cls, tail, head = np.array(arcs, dtype=np.intp).reshape(-1, 3).T
    # Node b of class c is its task b - 1; over all classes, task j is node j + 1.
    task_node = [np.concatenate([[0], d.tasks + 1]).astype(np.intp) for d in datas]
    tail_task = np.array([task_node[c][a] for c, a in zip(cls, tail, strict=True)],
                         dtype=np.intp)
    head_task = np.array([task_node[c][b] for c, b in zip(cls, head, strict=True)],
                         dtype=np.intp)
    return LegIndex(cls, tail, head, tail_task, head_task)


def arc_values(model: pyo.ConcreteModel) -> NDArray[np.float64]:
    """The values of the leg variables, in the order of ``model.A`` (unset: 0)."""
    return np.array([var.value or 0.0 for var in model.x.values()], dtype=float)


@dataclass
class ArcModelData:
    """What the loop needs next to the Pyomo model: the classes and their data."""

    classes: list[list[int]]
    datas: list[ClassData]


def build_arc_model(instance: Instance, objective: Objective = "avg", shorten: bool = False
                    ) -> tuple[pyo.ConcreteModel, ArcModelData]:
    """The arc-flow model without subtour, deadline and energy cuts (added lazily).

    Parameters
    ----------
    instance, objective
        The problem and ``"avg"`` or ``"makespan"``.
    shorten
        Legs shortened by the collection radii (:func:`class_data`): a relaxation.

    Returns
    -------
    (ConcreteModel, ArcModelData)
        The model, and its classes with their :class:`ClassData` (task ``j`` of the
        model is instance task ``j``; node ``b`` of class c is its local task b - 1).
    """
    classes = arc_classes(instance, objective)
    datas = [class_data(instance, c, shorten) for c in classes]
    arcs = _arcs(datas)
    model = pyo.ConcreteModel(name="arc_cuts")
    model.C = pyo.RangeSet(0, len(classes) - 1, doc="UAV classes")
    model.J = pyo.RangeSet(0, instance.n - 1, doc="tasks")
    model.A = pyo.Set(initialize=arcs, dimen=3, doc="legs (class, from node, to node)")
    model.m = pyo.Param(initialize=instance.m, doc="number of UAVs")
    model.fleet = pyo.Param(model.C, initialize={c: len(u) for c, u in enumerate(classes)},
                            doc="UAVs in the class")
    model.leg_s = pyo.Param(model.A, initialize={(c, a, b): leg_s(datas[c], a, b)
                                                 for c, a, b in arcs},
                            doc="flight time of the leg + transmission at its head, s")
    into_task: dict[int, list[tuple[int, int, int]]] = {j: [] for j in range(instance.n)}
    into: dict[tuple[int, int], list[tuple[int, int, int]]] = {}
    out_of: dict[tuple[int, int], list[tuple[int, int, int]]] = {}
    between: dict[tuple[int, int], list[tuple[int, int, int]]] = {}
    for c, data in enumerate(datas):
        for a in range(data.size + 1):
            into[c, a], out_of[c, a] = [], []
    for arc in arcs:
        c, a, b = arc
        into[c, b].append(arc)
        out_of[c, a].append(arc)
        if b != DEPOT:
            into_task[int(datas[c].tasks[b - 1])].append(arc)
        if a != DEPOT and b != DEPOT:
            ja, jb = int(datas[c].tasks[a - 1]), int(datas[c].tasks[b - 1])
            between.setdefault((min(ja, jb), max(ja, jb)), []).append(arc)
    model.leg_j = pyo.Param(model.A, initialize={(c, a, b): leg_j(datas[c], a, b)
                                                 for c, a, b in arcs},
                            doc="energy of the leg + hover at its head, J")
    model.battery_j = pyo.Param(model.C, initialize={c: float(d.battery_j)
                                                     for c, d in enumerate(datas)},
                                within=pyo.Any, doc="battery of the class's UAVs, J")
    model.into_task, model.into, model.out_of, model.between = into_task, into, out_of, between
    model.arcs_of = {c: [arc for arc in arcs if arc[0] == c] for c in range(len(classes))}
    model.task_of = {(c, b + 1): int(t) for c, d in enumerate(datas)
                     for b, t in enumerate(d.tasks)}
    model.leg_index = leg_index(arcs, datas)
    model.x = pyo.Var(model.A, domain=pyo.Binary, doc="1 if a UAV of the class flies the leg")
    model.every_task_once_15ef = pyo.Constraint(model.J, rule=every_task_once_rule,
                                                doc="one leg into every task")
    model.flow = pyo.Constraint(list(into), rule=flow_rule, doc="in = out at every task")
    model.fleet_size = pyo.Constraint(model.C, rule=fleet_size_rule,
                                      doc="routes from the depot <= UAVs of the class")
    model.two_cycles = pyo.Constraint(sorted(between), rule=two_cycles_rule,
                                      doc="no loop between two tasks")
    model.energy_15c_fleet = pyo.Constraint(model.C, rule=energy_fleet_rule,
                                            doc="class energy <= battery x routes, J")
    model.subtour_cuts = pyo.ConstraintList(doc="DFJ subtour elimination, added lazily")
    model.deadline_15d_cuts = pyo.ConstraintList(
        doc="route prefixes that miss a deadline (15d), added lazily")
    model.energy_15c_cuts = pyo.ConstraintList(
        doc="routes that need more than the battery (15c), added lazily")
    model.battery_15c_count_cuts = pyo.ConstraintList(
        doc="task sets no single route serves within the battery (15c): entered twice, "
            "added lazily")
    model.route_time_cuts = pyo.ConstraintList(
        doc="makespan: a UAV's legs touching a task set within the best plan's makespan, "
            "s (valid for every plan at least as good)")
    model.route_time_probe_cuts = pyo.ConstraintList(
        doc="makespan: route-time cuts of one cap probe, s (valid for the plans within "
            "the probe's cap; removed after the probe)")
    if objective == "makespan":
        model.z = pyo.Var(domain=pyo.NonNegativeReals, doc="makespan, s")
        model.makespan_def = pyo.Constraint(model.C, rule=makespan_rule,
                                            doc="z >= each UAV's completion time, s")
        model.objective = pyo.Objective(expr=model.z, sense=pyo.minimize, doc="makespan, s")
    else:
        model.objective = pyo.Objective(rule=avg_objective_rule, sense=pyo.minimize,
                                        doc="mean completion time over all UAVs (15), s")
    return model, ArcModelData(classes, datas)


def _local_routes(data: ArcModelData, plan: list[list[int]]
                  ) -> list[tuple[int, list[int]]]:
    """A plan's non-empty routes (instance task indices per UAV) as (class, local task
    indices of the class)."""
    slot = {i: c for c, members in enumerate(data.classes) for i in members}
    out = []
    for i, route in enumerate(plan):
        if route:
            c = slot[i]
            local = {int(t): b for b, t in enumerate(data.datas[c].tasks)}
            out.append((c, [local[j] for j in route]))
    return out


def set_plan(model: pyo.ConcreteModel, data: ArcModelData, routes: list[list[int]]) -> None:
    """Give the variables the values of a plan (instance task indices per UAV)."""
    for var in model.x.values():
        var.set_value(0)
    for c, local in _local_routes(data, routes):
        for a, b in itertools.pairwise([DEPOT, *[b + 1 for b in local], DEPOT]):
            model.x[c, a, b].set_value(1)
    if hasattr(model, "z"):
        model.z.set_value(plan_cost_s(data, "makespan", routes))


def plan_cost_s(data: ArcModelData, objective: Objective, plan: list[list[int]]) -> float:
    """The model's objective for a plan (instance task indices per UAV), s."""
    times = [route_cost_s(data.datas[c], local) for c, local in _local_routes(data, plan)]
    if objective == "makespan":
        return max(times, default=0.0)
    return sum(times) / len(plan) if plan else 0.0


def read_solution(model: pyo.ConcreteModel, data: ArcModelData,
                  values: dict[tuple[int, int, int], float] | None = None
                  ) -> tuple[list[list[list[int]]], list[list[list[int]]]]:
    """Per class, its routes (node lists from the depot, without it) and its loops
    that miss the depot (node lists); of the variables' values, or of ``values``."""
    routes, loops = [], []
    for c in range(len(data.datas)):
        succ: dict[int, list[int]] = {}
        for arc in model.arcs_of[c]:
            value = model.x[arc].value if values is None else values.get(arc)
            if (value or 0.0) > 0.5:
                succ.setdefault(arc[1], []).append(arc[2])
        class_routes = []
        for first in succ.pop(DEPOT, []):
            route, a = [], first
            while a != DEPOT:
                route.append(a)
                a = succ.pop(a)[0]
            class_routes.append(route)
        class_loops = []
        while succ:
            start = next(iter(succ))
            loop, a = [], start
            while a in succ:
                loop.append(a)
                a = succ.pop(a)[0]
            class_loops.append(loop)
        routes.append(class_routes)
        loops.append(class_loops)
    return routes, loops


def plan_of(instance: Instance, data: ArcModelData, routes: list[list[list[int]]]
             ) -> list[list[int]]:
    plan: list[list[int]] = [[] for _ in range(instance.m)]
    for c, class_routes in enumerate(routes):
        for i, route in zip(data.classes[c], class_routes, strict=False):
            plan[i] = [int(data.datas[c].tasks[b - 1]) for b in route]
    return plan


# ----- deadlines as time flows (for tight deadlines) -------------------------------------
def _carried_balance(blk: pyo.Block, c: int, a: int, carried: pyo.Var, leg: pyo.Param
                     ) -> pyo.Expression:
    """What is carried out of task node a (``carried`` on its legs out) is what is
    carried in plus the legs flown out of it (``leg`` of each)."""
    model = blk.model()
    ins, outs = model.into[c, a], model.out_of[c, a]
    if a == DEPOT or not (ins or outs):
        return pyo.Constraint.Skip
    return (sum(carried[arc] for arc in outs) == sum(carried[arc] for arc in ins)
            + sum(leg[arc] * model.x[arc] for arc in outs))


def _carried_start(blk: pyo.Block, c: int, a: int, b: int, carried: pyo.Var, leg: pyo.Param
                   ) -> pyo.Expression:
    """A route's first leg carries its own ``leg``."""
    if a != DEPOT:
        return pyo.Constraint.Skip
    return carried[c, a, b] == leg[c, a, b] * blk.model().x[c, a, b]


def time_balance_rule(blk: pyo.Block, c: int, a: int) -> pyo.Expression:
    """(15d) as a flow: the time carried out of task node a is the time carried in
    plus the legs flown out of it."""
    return _carried_balance(blk, c, a, blk.finish_s, blk.model().leg_s)


def time_start_rule(blk: pyo.Block, c: int, a: int, b: int) -> pyo.Expression:
    """A route's first leg carries its own time."""
    return _carried_start(blk, c, a, b, blk.finish_s, blk.model().leg_s)


def time_earliest_rule(blk: pyo.Block, c: int, a: int, b: int) -> pyo.Expression:
    """The time carried on a flown leg is at least the earliest completion at its head."""
    model = blk.model()
    earliest = blk.earliest_s[c, a] + model.leg_s[c, a, b]
    return blk.finish_s[c, a, b] >= earliest * model.x[c, a, b]


def time_latest_rule(blk: pyo.Block, c: int, a: int, b: int) -> pyo.Expression:
    """... and at most the latest (the head's deadline); 0 when the leg is not flown."""
    model = blk.model()
    latest = min(blk.latest_s[c, b], blk.latest_s[c, a] + model.leg_s[c, a, b])
    return blk.finish_s[c, a, b] <= latest * model.x[c, a, b]


def _time_windows(model: pyo.ConcreteModel, data: ArcModelData
                  ) -> tuple[dict[tuple[int, int], float], dict[tuple[int, int], float]]:
    """Earliest and latest completion at every node of every class, s (the depot's
    latest: the longest any route can take, for the legs home)."""
    earliest: dict[tuple[int, int], float] = {}
    latest: dict[tuple[int, int], float] = {}
    for c, cd in enumerate(data.datas):
        longest_in = [max(model.leg_s[arc] for arc in model.into[c, b])
                      for b in range(1, cd.size + 1) if model.into[c, b]]
        route_max = float(sum(longest_in) + cd.back_s.max(initial=0.0))
        earliest[c, DEPOT], latest[c, DEPOT] = 0.0, route_max
        for b in range(1, cd.size + 1):
            earliest[c, b] = float(cd.out_s[b - 1] + cd.tran_s[b - 1])
            latest[c, b] = float(min(cd.finish_cap_s[b - 1], route_max))
    return earliest, latest


def add_time_flows(model: pyo.ConcreteModel, data: ArcModelData,
                   classes: Collection[int] | None = None) -> pyo.Block:
    """Deadlines (15d) as Gavish-Graves time flows, of every class in the block
    ``deadline_15d_flows``, or of ``classes`` alone in ``deadline_15d_flows_<c>...``:
    ``finish_s`` on every leg is the completion time at its head when the leg is flown
    (0 otherwise), carried by a balance at each task and kept within the head's
    deadline, so that no integer solution is late or holds a loop in those classes.
    Worth it only where deadlines bind (``paper/exact.md``, section 4); delete the
    block to drop it."""
    earliest, latest = _time_windows(model, data)
    chosen = range(len(data.datas)) if classes is None else sorted(classes)
    name = "deadline_15d_flows" + ("" if classes is None else
                                   "".join(f"_{c}" for c in chosen))
    arcs = [arc for arc in model.A if arc[0] in chosen]
    nodes = [key for key in model.into if key[0] in chosen]
    windows = [key for key in earliest if key[0] in chosen]
    blk = pyo.Block(doc="deadlines (15d) as time flows")
    model.add_component(name, blk)
    blk.earliest_s = pyo.Param(windows, initialize={k: earliest[k] for k in windows},
                               doc="earliest completion at a node, s")
    blk.latest_s = pyo.Param(windows, initialize={k: latest[k] for k in windows},
                             doc="latest completion at a node (its deadline), s")
    blk.finish_s = pyo.Var(arcs, domain=pyo.NonNegativeReals,
                           doc="completion time at the leg's head if flown, else 0, s")
    blk.start = pyo.Constraint(arcs, rule=time_start_rule, doc="first leg: its own time, s")
    blk.balance = pyo.Constraint(nodes, rule=time_balance_rule,
                                 doc="time out = time in + legs out, s")
    blk.earliest = pyo.Constraint(arcs, rule=time_earliest_rule,
                                  doc="time carried >= earliest completion, s")
    blk.latest = pyo.Constraint(arcs, rule=time_latest_rule,
                                doc="time carried <= latest completion (deadline), s")
    return blk


# ----- the battery as energy flows (for long solves whose optima overfly it) -------------
def energy_balance_rule(blk: pyo.Block, c: int, a: int) -> pyo.Expression:
    """(15c) as a flow: the energy carried out of task node a is the energy carried in
    plus the legs flown out of it (each with the hover at its head)."""
    return _carried_balance(blk, c, a, blk.spent_j, blk.model().leg_j)


def energy_start_rule(blk: pyo.Block, c: int, a: int, b: int) -> pyo.Expression:
    """A route's first leg carries its own energy."""
    return _carried_start(blk, c, a, b, blk.spent_j, blk.model().leg_j)


def energy_least_rule(blk: pyo.Block, c: int, a: int, b: int) -> pyo.Expression:
    """The energy carried on a flown leg is at least the straight flight to its tail
    (with its hover) plus the leg: no route reaches a task on less."""
    model = blk.model()
    reach = 0.0 if a == DEPOT else float(blk.reach_j[c, a])
    return blk.spent_j[c, a, b] >= (reach + model.leg_j[c, a, b]) * model.x[c, a, b]


def energy_most_rule(blk: pyo.Block, c: int, a: int, b: int) -> pyo.Expression:
    """... and at most the battery less the straight flight home from its head; 0 when
    the leg is not flown."""
    model = blk.model()
    home = 0.0 if b == DEPOT else float(blk.home_j[c, b])
    return blk.spent_j[c, a, b] <= (blk.cap_j[c] - home) * model.x[c, a, b]


def add_energy_flows(model: pyo.ConcreteModel, data: ArcModelData,
                     classes: Collection[int]) -> pyo.Block:
    """The battery (15c) of ``classes`` (with a battery limit) as Gavish-Graves energy
    flows, in the block ``energy_15c_flows_<c>...``: ``spent_j`` on every leg is the
    energy used up to the end of the hover at its head when the leg is flown (0
    otherwise), carried by a balance at each task and kept within the battery less the
    flight home, so that no integer solution overflies a battery or holds a loop in
    those classes (``paper/exact.md``, section 4, says why every plan keeps them).
    Their LP adds little to the energy cuts; they are for integer solves that would
    otherwise overfly the battery by another task set each time."""
    chosen = sorted(c for c in classes if data.datas[c].powered)
    name = "energy_15c_flows" + "".join(f"_{c}" for c in chosen)
    arcs = [arc for arc in model.A if arc[0] in chosen]
    nodes = [key for key in model.into if key[0] in chosen]
    tasks = [(c, b) for c in chosen for b in range(1, data.datas[c].size + 1)]
    blk = pyo.Block(doc="battery (15c) as energy flows")
    model.add_component(name, blk)
    blk.cap_j = pyo.Param(chosen, initialize={c: data.datas[c].battery_cap_j for c in chosen},
                          doc="the most energy a route may use, J")
    blk.reach_j = pyo.Param(tasks, initialize={(c, b): float(data.datas[c].out_j[b - 1])
                                               for c, b in tasks},
                            doc="straight flight from the depot to a task with its hover, J")
    blk.home_j = pyo.Param(tasks, initialize={(c, b): float(data.datas[c].back_j[b - 1])
                                              for c, b in tasks},
                           doc="straight flight from a task to the depot, J")
    blk.spent_j = pyo.Var(arcs, domain=pyo.NonNegativeReals,
                          doc="energy used to the end of the hover at the leg's head if "
                              "flown, else 0, J")
    blk.start = pyo.Constraint(arcs, rule=energy_start_rule, doc="first leg: its own energy, J")
    blk.balance = pyo.Constraint(nodes, rule=energy_balance_rule,
                                 doc="energy out = energy in + legs out, J")
    blk.least = pyo.Constraint(arcs, rule=energy_least_rule,
                               doc="energy carried >= straight flight to the tail + leg, J")
    blk.most = pyo.Constraint(arcs, rule=energy_most_rule,
                              doc="energy carried <= battery - straight flight home, J")
    return blk
