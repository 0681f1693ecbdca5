"""Arc-flow model with lazily added cuts: the exact model for large UAV classes.

For every UAV class c (interchangeable UAVs, :func:`mdcopt.models.routes.uav_classes`;
for the makespan objective every UAV is its own class), node 0 is the class's depot and
nodes 1..k the tasks it can serve (:class:`mdcopt.models.routes.ClassData`). A binary
``x[c, a, b]`` is 1 if a UAV of class c flies the leg a -> b; legs the link radius
forbids (16b) and tasks out of coverage (16a) have no variable at all.

* ``every_task_once_16ef[j]``: one leg into every task, over all classes;
* ``flow[c, a]``: a UAV of c that enters task a leaves it;
* ``fleet_size[c]``: at most |c| routes leave the depot;
* ``two_cycles[j, k]``: no a -> b -> a loop between two tasks;
* ``energy_16c_fleet[c]``: the class's legs use at most one battery per route flown;
* ``subtour_cuts``, separated exactly by max-flow on each LP before the integer solve,
  and for each loop of an integer solution: every task set is entered at least once
  (Dantzig, Fulkerson, Johnson in cut form), and, per class c, c enters a set at least
  as often as it enters any task of the set (a task c serves is reached from c's
  depot; this is what makes the LP strong with several depots);
* ``deadline_16d_cuts``: a route prefix P that misses a deadline is forbidden (a
  tournament cut: at most |P| - 1 of its first leg and its forward legs);
* ``energy_16c_cuts``: for a task set S, the legs touching S, with the least energy
  spent before each task S is entered from and after each task it is left to, use at
  most one battery per entry (:func:`energy_cut`); added for the task set of each
  route of a solution that needs more than the battery.

See ``paper/exact.md`` (section 4) for why each cut is valid.

The objective is linear in the legs: a route's completion time is the sum of its leg
times and transmission times, so ``avg`` = (1/m) sum over legs of (flight time +
transmission at the head) and ``makespan`` = z >= each UAV's completion time. Unlike
the teaching model (:mod:`mdcopt.models.compact`), there are no big-M time variables,
so the LP relaxation is the strong, TSP-like one, and deadlines and battery enter
only where a solution breaks them.

HiGHS has no lazy-constraint callback, so the cuts are added between re-solves of the
persistent model (as in :mod:`mdcopt.models.tsp`), for the solve's final solution and
for the improving solutions it reported on the way
(:class:`mdcopt.models.highs.ImprovingSolutions`). :func:`solve_arc_cuts` branches on
the number of routes flown (``route_count``). Every model solved is a relaxation of
its branch, so its bound is a proven lower bound there; a solution that needs no cut
is a feasible plan, and then the solve proves it optimal within its branch.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass

import numpy as np
import pyomo.environ as pyo

from mdcopt.instance import REL_TOL, Instance
from mdcopt.models.highs import ImprovingSolutions, exact_highs
from mdcopt.models.routes import (
    EPS,
    ClassData,
    class_data,
    route_cost_s,
    route_energy_j,
    uav_classes,
)
from mdcopt.result import Objective

DEPOT = 0


def arc_classes(instance: Instance, objective: Objective) -> list[list[int]]:
    """The UAV groups that share arc variables: interchangeable UAVs for ``avg``; one
    UAV each for ``makespan`` (its completion time needs its own legs)."""
    if objective == "makespan":
        return [[i] for i in range(instance.m)]
    return uav_classes(instance)


def _leg_s(data: ClassData, a: int, b: int) -> float:
    """Flight time of the leg a -> b plus the transmission at b (0 at the depot), s."""
    if a == DEPOT:
        return float(data.out_s[b - 1] + data.tran_s[b - 1])
    if b == DEPOT:
        return float(data.back_s[a - 1])
    return float(data.leg_s[a - 1, b - 1] + data.tran_s[b - 1])


def _leg_j(data: ClassData, a: int, b: int) -> float:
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
    """(16e-f): one leg into every task, over all classes."""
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
    """(16c) summed over the class: its legs use at most one battery per route flown."""
    if not math.isfinite(model.battery_j[c]) or not model.arcs_of[c]:
        return pyo.Constraint.Skip
    return (sum(model.leg_j[arc] * model.x[arc] for arc in model.arcs_of[c])
            <= model.battery_j[c] * sum(model.x[arc] for arc in model.out_of[c, DEPOT]))


def avg_objective_rule(model: pyo.ConcreteModel) -> pyo.Expression:
    """(16): mean completion time over all UAVs, s."""
    return sum(model.leg_s[arc] * model.x[arc] for arc in model.A) / model.m


def makespan_rule(model: pyo.ConcreteModel, c: int) -> pyo.Expression:
    """z >= completion time of the (single) UAV of class c, s."""
    return model.z >= sum(model.leg_s[arc] * model.x[arc] for arc in model.arcs_of[c])


@dataclass
class ArcModelData:
    """What the loop needs next to the Pyomo model: the classes and their data."""

    classes: list[list[int]]
    datas: list[ClassData]


def build_arc_model(instance: Instance, objective: Objective = "avg"
                    ) -> tuple[pyo.ConcreteModel, ArcModelData]:
    """The arc-flow model without subtour, deadline and energy cuts (added lazily).

    Parameters
    ----------
    instance, objective
        The problem and ``"avg"`` or ``"makespan"``.

    Returns
    -------
    (ConcreteModel, ArcModelData)
        The model, and its classes with their :class:`ClassData` (task ``j`` of the
        model is instance task ``j``; node ``b`` of class c is its local task b - 1).
    """
    classes = arc_classes(instance, objective)
    datas = [class_data(instance, c) for c in classes]
    arcs = _arcs(datas)
    model = pyo.ConcreteModel(name="arc_cuts")
    model.C = pyo.RangeSet(0, len(classes) - 1, doc="UAV classes")
    model.J = pyo.RangeSet(0, instance.n - 1, doc="tasks")
    model.A = pyo.Set(initialize=arcs, dimen=3, doc="legs (class, from node, to node)")
    model.m = pyo.Param(initialize=instance.m, doc="number of UAVs")
    model.fleet = pyo.Param(model.C, initialize={c: len(u) for c, u in enumerate(classes)},
                            doc="UAVs in the class")
    model.leg_s = pyo.Param(model.A, initialize={(c, a, b): _leg_s(datas[c], a, b)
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
    model.leg_j = pyo.Param(model.A, initialize={(c, a, b): _leg_j(datas[c], a, b)
                                                 for c, a, b in arcs},
                            doc="energy of the leg + hover at its head, J")
    model.battery_j = pyo.Param(model.C, initialize={c: float(d.battery_j)
                                                     for c, d in enumerate(datas)},
                                within=pyo.Any, doc="battery of the class's UAVs, J")
    model.into_task, model.into, model.out_of, model.between = into_task, into, out_of, between
    model.arcs_of = {c: [arc for arc in arcs if arc[0] == c] for c in range(len(classes))}
    model.task_of = {(c, b + 1): int(t) for c, d in enumerate(datas)
                     for b, t in enumerate(d.tasks)}
    model.x = pyo.Var(model.A, domain=pyo.Binary, doc="1 if a UAV of the class flies the leg")
    model.every_task_once_16ef = pyo.Constraint(model.J, rule=every_task_once_rule,
                                                doc="one leg into every task")
    model.flow = pyo.Constraint(list(into), rule=flow_rule, doc="in = out at every task")
    model.fleet_size = pyo.Constraint(model.C, rule=fleet_size_rule,
                                      doc="routes from the depot <= UAVs of the class")
    model.two_cycles = pyo.Constraint(sorted(between), rule=two_cycles_rule,
                                      doc="no loop between two tasks")
    model.energy_16c_fleet = pyo.Constraint(model.C, rule=energy_fleet_rule,
                                            doc="class energy <= battery x routes, J")
    model.subtour_cuts = pyo.ConstraintList(doc="DFJ subtour elimination, added lazily")
    model.deadline_16d_cuts = pyo.ConstraintList(
        doc="route prefixes that miss a deadline (16d), added lazily")
    model.energy_16c_cuts = pyo.ConstraintList(
        doc="routes that need more than the battery (16c), added lazily")
    if objective == "makespan":
        model.z = pyo.Var(domain=pyo.NonNegativeReals, doc="makespan, s")
        model.makespan_def = pyo.Constraint(model.C, rule=makespan_rule,
                                            doc="z >= each UAV's completion time, s")
        model.objective = pyo.Objective(expr=model.z, sense=pyo.minimize, doc="makespan, s")
    else:
        model.objective = pyo.Objective(rule=avg_objective_rule, sense=pyo.minimize,
                                        doc="mean completion time over all UAVs (16), s")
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


def solution_cuts(model: pyo.ConcreteModel, data: ArcModelData,
                  routes: list[list[list[int]]], loops: list[list[list[int]]],
                  seen: set[tuple[int, ...]]) -> int:
    """Add the cuts an integer solution breaks (a DFJ cut per loop, :func:`route_cuts`
    per route), skipping routes and loops in ``seen``; returns how many were added."""
    added = 0
    for c, class_loops in enumerate(loops):
        for loop in class_loops:
            key = (-1, c, *sorted(loop))
            if key not in seen:
                seen.add(key)
                subtour_cut(model, data, c, loop)
                added += 1
    for c, class_routes in enumerate(routes):
        for route in class_routes:
            key = (c, *route)
            if key not in seen:
                seen.add(key)
                added += route_cuts(model, data, c, route)
    return added


def _recorded(model: pyo.ConcreteModel, data: ArcModelData, arcs: list[tuple[int, int, int]],
              values: np.ndarray) -> tuple[list[list[list[int]]], list[list[list[int]]]] | None:
    """A solution recorded during a solve, read like :func:`read_solution`; None if it
    is not a set of routes and loops (every task entered once and left)."""
    on = {arc: 1.0 for arc, value in zip(arcs, values.tolist(), strict=True) if value > 0.5}
    into: dict[int, int] = {}
    for arc in on:
        task = model.task_of[arc[0], arc[2]] if arc[2] != DEPOT else None
        if task is not None:
            into[task] = into.get(task, 0) + 1
    if len(into) != len(model.J) or any(v != 1 for v in into.values()):
        return None
    try:
        return read_solution(model, data, on)
    except (KeyError, IndexError):
        return None


def _route_arcs(nodes: list[int]) -> list[tuple[int, int]]:
    return list(zip([DEPOT, *nodes[:-1]], nodes, strict=True))


def battery_cap_j(data: ClassData) -> float:
    """The battery with the evaluator's tolerance (:func:`mdcopt.instance.within`), J."""
    return data.battery_j + REL_TOL * max(1.0, data.battery_j)


def route_cuts(model: pyo.ConcreteModel, data: ArcModelData, c: int, nodes: list[int]) -> int:
    """Add the cuts a route of class c breaks; returns how many were added.

    * deadline (16d): the route's prefix P up to the first missed deadline is
      infeasible; the tournament cut allows at most |P| - 1 of P's first leg and the
      legs that go forward between its tasks (together they can only form P itself);
    * battery (16c): if the route needs more than the battery, the energy cut
      (:func:`energy_cut`) of its task set.
    """
    cd = data.datas[c]
    added = 0
    t = 0.0
    for q, (a, b) in enumerate(_route_arcs(nodes)):
        t += _leg_s(cd, a, b)
        if t > cd.latest_finish_s[b - 1] + EPS:
            path = nodes[:q + 1]
            # Forward legs among the tasks, and the first leg only out of the depot (a
            # class of several UAVs may leave the depot towards several of them).
            legs = [(c, DEPOT, path[0])] + [(c, u, v) for i, u in enumerate(path)
                                            for v in path[i + 1:] if (c, u, v) in model.A]
            model.deadline_16d_cuts.add(sum(model.x[arc] for arc in legs) <= q)
            added += 1
            break
    if cd.powered and route_energy_j(cd, [b - 1 for b in nodes]) > battery_cap_j(cd):
        energy_cut(model, data, c, set(nodes))
        added += 1
    return added


def _reach_j(data: ClassData, node: int) -> float:
    """Least energy spent before leaving ``node`` (with its hover): 0 at the depot."""
    return 0.0 if node == DEPOT else float(data.out_j[node - 1])


def _home_j(data: ClassData, node: int) -> float:
    """Least energy still needed after arriving at ``node``: 0 at the depot."""
    return 0.0 if node == DEPOT else float(data.back_j[node - 1])


def energy_cut(model: pyo.ConcreteModel, data: ArcModelData, c: int, nodes: set[int]) -> None:
    """The energy cut (16c) of class c for a task node set S, valid for every S::

        sum over legs touching S of e * x + sum over legs S -> task w of home(w) * x
            <= sum over legs u -> S of (B - reach(u)) * x

    with reach(u) = depot -> u energy with u's hover (0 for the depot) and home(w) =
    w -> depot energy (0 for the depot). A route that enters S once, from u, and leaves
    it once, to w, has spent at least reach(u) before u and needs home(w) after w, by
    the triangle inequality; so the left side is at most its energy <= B. A route that
    enters S k times gets k B - sum reach on the right, and between leaving to w and
    re-entering from u it flies w -> u at least, where home(w) + reach(u) <= B + e(w,u)
    holds because both tasks can be served alone (each depot leg is at most half a
    battery).
    """
    cd = data.datas[c]
    cap = battery_cap_j(cd)
    terms = []
    for arc in model.arcs_of[c]:
        _, a, b = arc
        if a in nodes:
            coef = model.leg_j[arc] + (0.0 if b in nodes else _home_j(cd, b))
        elif b in nodes:
            coef = model.leg_j[arc] - cap + _reach_j(cd, a)
        else:
            continue
        terms.append(coef * model.x[arc])
    model.energy_16c_cuts.add(sum(terms) <= 0)


def _cut_into(model: pyo.ConcreteModel, tasks: set[int]) -> None:
    """DFJ cut in cut form: at least one leg enters the task set from outside."""
    legs = [arc for j in tasks for arc in model.into_task[j]
            if arc[1] == DEPOT or int(model.task_of[arc[0], arc[1]]) not in tasks]
    model.subtour_cuts.add(sum(model.x[arc] for arc in legs) >= 1)


SCALE = 1_000_000
"""Leg values become integer capacities (scipy's max-flow takes integers) at this scale."""


def _short_cut(graph: object, t: int, need: float) -> set[int] | None:
    """The nodes on t's side of a minimum cut between node 0 and t, if the max-flow
    falls short of ``need`` (by more than 1e-4; the integer scaling loses less)."""
    from scipy.sparse.csgraph import breadth_first_order, maximum_flow

    flow = maximum_flow(graph, 0, t, method="dinic")
    if flow.flow_value >= (need - 1e-4) * SCALE:
        return None
    residual = graph - flow.flow
    residual.data = np.where(residual.data > 0, residual.data, 0)
    residual.eliminate_zeros()
    reach = breadth_first_order(residual, 0, directed=True, return_predecessors=False)
    return set(range(1, graph.shape[0])) - set(reach.tolist())  # type: ignore[attr-defined]


def _graph(cap: np.ndarray) -> object:
    from scipy.sparse import csr_matrix

    return csr_matrix(np.floor(cap * SCALE).astype(np.int64))


def violated_sets(model: pyo.ConcreteModel, n: int, tol: float = 1e-6) -> list[set[int]]:
    """Task sets S that the (fractional) solution enters less than once, by a max-flow
    from the depots to each task (exact separation of the DFJ cuts)."""
    cap = np.zeros((n + 1, n + 1))
    for arc, var in model.x.items():
        value = var.value or 0.0
        if value <= tol or arc[2] == DEPOT:
            continue
        u = 0 if arc[1] == DEPOT else int(model.task_of[arc[0], arc[1]]) + 1
        cap[u, int(model.task_of[arc[0], arc[2]]) + 1] += value
    graph = _graph(cap)
    found: list[set[int]] = []
    covered: set[int] = set()
    for t in range(1, n + 1):
        side = None if t - 1 in covered else _short_cut(graph, t, 1.0)
        if side:
            found.append({v - 1 for v in side})
            covered |= found[-1]
    return found


def violated_class_sets(model: pyo.ConcreteModel, data: ArcModelData, tol: float = 1e-6
                        ) -> list[tuple[int, set[int], int]]:
    """(class c, node set S, node t in S) where c's legs enter S less than they enter t
    (a generalised DFJ cut, exact separation by max-flow from c's depot)."""
    found: list[tuple[int, set[int], int]] = []
    for c, cd in enumerate(data.datas):
        cap = np.zeros((cd.size + 1, cd.size + 1))
        for arc in model.arcs_of[c]:
            value = model.x[arc].value or 0.0
            if value > tol and arc[2] != DEPOT:
                cap[arc[1], arc[2]] += value
        inflow = cap.sum(axis=0)
        graph = _graph(cap)
        covered: set[int] = set()
        for t in np.argsort(-inflow).tolist():
            if t == DEPOT or inflow[t] <= 10 * tol or t in covered:
                continue
            side = _short_cut(graph, t, float(inflow[t]))
            if side:
                found.append((c, side, t))
                covered |= side
    return found


def _class_cut(model: pyo.ConcreteModel, c: int, nodes: set[int], t: int) -> None:
    legs_in = [arc for b in nodes for arc in model.into[c, b] if arc[1] not in nodes]
    model.subtour_cuts.add(sum(model.x[arc] for arc in legs_in)
                           >= sum(model.x[arc] for arc in model.into[c, t]))


def subtour_cut(model: pyo.ConcreteModel, data: ArcModelData, c: int, loop: list[int]) -> None:
    """DFJ cut for the tasks of a loop, over the legs of every class."""
    tasks = sorted(int(data.datas[c].tasks[b - 1]) for b in loop)
    legs = [arc for i, ja in enumerate(tasks) for jb in tasks[i + 1:]
            for arc in model.between.get((ja, jb), [])]
    model.subtour_cuts.add(sum(model.x[arc] for arc in legs) <= len(tasks) - 1)


@dataclass
class ArcOutcome:
    """What the loop reached: the best plan it proved optimal within its branch (or
    None), the best proven bound (s), whether every branch is closed, and counts."""

    routes: list[list[int]] | None  # a plan that broke no cut
    bound_s: float | None
    rounds: int
    cuts: int
    infeasible: bool = False  # no branch has a solution: neither has the problem
    closed: bool = False  # every branch closed: the best of routes and the incumbent

    @property
    def optimal(self) -> bool:
        """Whether the loop proved its best plan (or the incumbent) optimal."""
        return self.closed and not self.infeasible


@dataclass
class _Branch:
    """The solutions that fly ``fewest`` to ``most`` routes, and what is known of them."""

    fewest: int
    most: int
    bound_s: float = -math.inf
    closed: bool = False


def route_branches(m: int, objective: Objective) -> list[_Branch]:
    """The branches of :func:`solve_arc_cuts`: one per number of routes for ``avg``,
    whose relaxation favours too few, overlong routes; one for every count for
    ``makespan``, where fewer routes only lengthen the longest. Measured (n = 50, the
    seven paper cells, 120 s): by count, makespan proved the corners hover-none cell
    (one branch: 3.8 %) but left the centre and edge cells at 41 % and 27 % (one
    branch: 14 % and 10 %); the branches without OR-Tools' plan start without a cutoff.
    """
    if objective == "avg":
        return [_Branch(r, r) for r in range(1, m + 1)]
    return [_Branch(1, m)]


def _plan_of(instance: Instance, data: ArcModelData, routes: list[list[list[int]]]
             ) -> list[list[int]]:
    plan: list[list[int]] = [[] for _ in range(instance.m)]
    for c, class_routes in enumerate(routes):
        for i, route in zip(data.classes[c], class_routes, strict=False):
            plan[i] = [int(data.datas[c].tasks[b - 1]) for b in route]
    return plan


def solve_arc_cuts(instance: Instance, objective: Objective, time_limit_s: float,
                   incumbent: list[list[int]] | None = None) -> ArcOutcome:
    """Re-solve the arc model with HiGHS (persistent, through Pyomo), adding the cuts
    its solutions break, in branches on the number of routes flown, until every
    branch is closed or time runs out.

    Branching on the number of routes (a classical branching of vehicle routing) keeps
    the solutions of a branch apart from those with fewer routes, which the
    relaxation favours: with aggregated legs it sees one battery per route only
    summed over the routes, so its cheapest solutions fly one overlong route and
    few others. Each round takes the open branch with the lowest bound, solves its LP
    with every violated connectivity cut, then its integer model, and adds the cuts
    the integer solutions (the final one and those HiGHS found on the way) break. A
    branch closes when its bound reaches the best plan known, when it has no
    solution, or when its optimum breaks no cut. Every cut is valid for the problem,
    so all branches share them.

    Parameters
    ----------
    instance, objective
        The problem (every task must be served) and the objective.
    time_limit_s
        Wall-clock limit.
    incumbent
        A feasible plan (instance task indices per UAV): the warm start of the
        re-solves of its branch, which HiGHS uses as its cutoff, and the plan a branch
        must beat.

    Returns
    -------
    ArcOutcome
        The bound is the least bound over the branches (each model is a relaxation of
        its branch).
    """
    from pyomo.contrib.appsi.base import TerminationCondition

    start = time.perf_counter()
    model, data = build_arc_model(instance, objective)
    flown = sum(model.x[arc] for c in range(len(data.datas)) for arc in model.out_of[c, DEPOT])
    model.routes_min = pyo.Param(initialize=0, mutable=True, doc="routes in the branch, min")
    model.routes_max = pyo.Param(initialize=instance.m, mutable=True,
                                 doc="routes in the branch, max")
    model.route_count = pyo.Constraint(
        expr=pyo.inequality(model.routes_min, flown, model.routes_max),
        doc="the branch's number of routes")
    opt = exact_highs()
    arcs = list(model.A)
    found: ImprovingSolutions | None = None
    branches = route_branches(instance.m, objective)
    best: list[list[int]] | None = None
    best_s = math.inf if incumbent is None else plan_cost_s(data, objective, incumbent)
    fits = None if incumbent is None else sum(1 for r in incumbent if r)
    rounds = cuts = 0

    def outcome() -> ArcOutcome:
        bounds = [b.bound_s for b in branches]
        low = min(bounds) if bounds else math.inf
        infeasible = low == math.inf and best_s == math.inf
        bound = None if infeasible or low == -math.inf else min(low, best_s)
        return ArcOutcome(best, bound, rounds, cuts, infeasible=infeasible,
                          closed=all(b.closed for b in branches))

    def reached(branch: _Branch) -> bool:
        return branch.bound_s >= best_s - REL_TOL / 10 * max(1.0, abs(best_s))

    while True:
        left = time_limit_s - (time.perf_counter() - start)
        for branch in branches:
            if not branch.closed and reached(branch):
                branch.closed = True
        open_ = [b for b in branches if not b.closed]
        if not open_ or left <= 0:
            return outcome()
        branch = min(open_, key=lambda b: (b.bound_s, b.fewest))
        model.routes_min.set_value(branch.fewest)
        model.routes_max.set_value(branch.most)
        # The LP with every violated DFJ cut: strong, and cheap next to the integer solves.
        for var in model.x.values():
            var.domain = pyo.UnitInterval
        opt.config.warmstart = False
        stopped = False  # by the time limit
        for _ in range(200):
            left = time_limit_s - (time.perf_counter() - start)
            opt.config.time_limit = left
            res = opt.solve(model) if left > 0 else None
            if res is not None and res.termination_condition == TerminationCondition.infeasible:
                branch.bound_s, branch.closed = math.inf, True
                break
            if res is None or res.termination_condition != TerminationCondition.optimal:
                stopped = True
                break
            res.solution_loader.load_vars()
            branch.bound_s = max(branch.bound_s, float(res.best_objective_bound))
            sets = violated_sets(model, instance.n)
            class_sets = violated_class_sets(model, data)
            if not sets and not class_sets:
                break
            for tasks in sets:
                _cut_into(model, tasks)
            for c, nodes, t in class_sets:
                _class_cut(model, c, nodes, t)
            cuts += len(sets) + len(class_sets)
        if stopped:
            return outcome()
        if branch.closed or reached(branch):
            continue
        for var in model.x.values():
            var.domain = pyo.Binary
        if incumbent is not None and fits is not None and branch.fewest <= fits <= branch.most:
            set_plan(model, data, incumbent)
            opt.config.warmstart = True
        left = time_limit_s - (time.perf_counter() - start)
        if left <= 0:
            return outcome()
        opt.config.time_limit = left
        if found is None:
            found = ImprovingSolutions(opt, [model.x[arc] for arc in arcs])
        found.take()
        res = opt.solve(model)
        rounds += 1
        if res.best_objective_bound is not None and math.isfinite(res.best_objective_bound):
            branch.bound_s = max(branch.bound_s, float(res.best_objective_bound))
        if res.termination_condition == TerminationCondition.infeasible:
            branch.bound_s, branch.closed = math.inf, True
            continue
        if res.termination_condition != TerminationCondition.optimal:
            return outcome()
        res.solution_loader.load_vars()
        routes, loops = read_solution(model, data)
        seen: set[tuple[int, ...]] = set()
        added = solution_cuts(model, data, routes, loops, seen)
        if not added:
            # The branch's optimum breaks nothing: a plan, optimal within the branch.
            plan = _plan_of(instance, data, routes)
            value = plan_cost_s(data, objective, plan)
            branch.bound_s, branch.closed = max(branch.bound_s, value), True
            if value < best_s:
                best, best_s = plan, value
        for values in found.take():
            other = _recorded(model, data, arcs, values)
            if other is not None:
                added += solution_cuts(model, data, *other, seen)
        cuts += added
