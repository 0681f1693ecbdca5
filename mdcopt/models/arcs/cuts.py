"""The arc model's cuts and their separation (``paper/exact.md``, section 4, says why
each is valid).

* ``subtour_cuts``: DFJ in cut form (every task set is entered) and per class (a class
  enters a set at least as often as any task of it), separated exactly on LP
  solutions (:func:`violated_sets`, :func:`violated_class_sets`: the solution's
  islands apart from the depot where it has some, else by max-flow), and a DFJ cut for
  each loop of an integer solution (:func:`subtour_cut`);
* ``deadline_15d_cuts``: tournament cuts on a route prefix that misses a deadline and
  on its shortest tail that is late wherever it starts;
* ``energy_15c_cuts``: the lifted energy cut of a task set (:func:`energy_cut`), one
  case of :func:`resource_cut` (the makespan's route-time cuts are the other:
  :mod:`mdcopt.models.arcs.makespan_cuts`), for each route of an integer solution that
  needs more than the battery, and on LP solutions (:class:`EnergySeparator`);
* ``battery_15c_count_cuts``: the rounded battery cuts, in
  :mod:`mdcopt.models.arcs.battery_count_cuts` (they share :func:`into_legs` with the
  DFJ cut).
"""

from __future__ import annotations

from collections.abc import Callable
from collections.abc import Set as AbstractSet
from functools import cached_property, partial
from typing import Any

import numpy as np
import pyomo.environ as pyo
from numpy.typing import NDArray

from mdcopt.models.arcs.model import DEPOT, ArcModelData, leg_s, read_solution
from mdcopt.models.arcs.resource_separation import class_legs, separate_resource_cuts
from mdcopt.models.classes import ClassData, route_energy_j
from mdcopt.models.routing import MaxFlow
from mdcopt.tolerances import FRACTIONAL_TOL, MAXFLOW_TOL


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


Solution = tuple[list[list[list[int]]], list[list[list[int]]]]
"""Per class, its routes and its loops (node lists), as :func:`read_solution` gives them."""


def recorded_solution(model: pyo.ConcreteModel, data: ArcModelData,
                      arcs: list[tuple[int, int, int]], values: np.ndarray) -> Solution | None:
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


def _forward_legs(model: pyo.ConcreteModel, c: int, path: list[int]) -> list[tuple[int, int, int]]:
    """The legs of class c that go forward between the tasks of ``path``."""
    return [(c, u, v) for i, u in enumerate(path) for v in path[i + 1:] if (c, u, v) in model.A]


def _late_tail(data: ClassData, path: list[int]) -> list[int] | None:
    """The shortest tail of a late prefix (``path``, which misses its last task's
    deadline) that is late from wherever a route reaches its first task, leaving out
    the prefix itself; None if there is none."""
    cap = data.finish_cap_s[path[-1] - 1]
    after = 0.0
    for k in range(len(path) - 2, 0, -1):
        after += leg_s(data, path[k], path[k + 1])
        if data.reach_s[path[k] - 1] + after > cap:
            return path[k:]
    return None


def first_late(data: ClassData, nodes: list[int]) -> int | None:
    """The position in a route (class nodes from the depot) of its first task that
    misses its deadline; None if the route meets them all."""
    t = 0.0
    for q, (a, b) in enumerate(_route_arcs(nodes)):
        t += leg_s(data, a, b)
        if t > data.finish_cap_s[b - 1]:
            return q
    return None


def overspent(data: ClassData, nodes: list[int]) -> bool:
    """Whether a route (class nodes from the depot) needs more than the battery."""
    return data.powered and route_energy_j(data, [b - 1 for b in nodes]) > data.battery_cap_j


def route_cuts(model: pyo.ConcreteModel, data: ArcModelData, c: int, nodes: list[int]) -> int:
    """Add the cuts a route of class c breaks; returns how many were added.

    * deadline (15d): the route's prefix P up to the first missed deadline is
      infeasible; the tournament cut allows at most |P| - 1 of P's first leg and the
      legs that go forward between its tasks (together they can only form P itself);
      and for P's shortest tail T that is late even from the earliest a route can
      complete its first task (:attr:`ClassData.reach_s`), if it is not P, at most
      |T| - 2 of the legs forward between T's tasks, whatever comes before;
    * battery (15c): if the route needs more than the battery, the energy cut
      (:func:`energy_cut`) of its task set.
    """
    cd = data.datas[c]
    added = 0
    q = first_late(cd, nodes)
    if q is not None:
        path = nodes[:q + 1]
        # The first leg only out of the depot: a class of several UAVs may leave the
        # depot towards several of P's tasks.
        legs = [(c, DEPOT, path[0]), *_forward_legs(model, c, path)]
        model.deadline_15d_cuts.add(sum(model.x[arc] for arc in legs) <= q)
        added += 1
        tail = _late_tail(cd, path)
        if tail is not None:
            model.deadline_15d_cuts.add(
                sum(model.x[arc] for arc in _forward_legs(model, c, tail)) <= len(tail) - 2)
            added += 1
    if overspent(cd, nodes):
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
    """The energy cut (15c) of class c for a task node set S, valid for every S::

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
    resource_cut(model, c, nodes, model.leg_j, lambda u: _reach_j(cd, u),
                 lambda w: _home_j(cd, w), cd.battery_cap_j, model.energy_15c_cuts)


class EnergySeparator:
    """Finds the task sets whose energy cut an LP solution of ``model`` breaks, and
    adds their cuts (:mod:`mdcopt.models.arcs.resource_separation`): the LP may fly a
    class's routes within its fleet's batteries together and one of them over its
    own. Classes without a battery limit are skipped."""

    def __init__(self, model: pyo.ConcreteModel, data: ArcModelData):
        self.model, self.data = model, data
        self._legs = {c: class_legs(model, data, c, model.leg_j, partial(_reach_j, cd),
                                    partial(_home_j, cd))
                      for c, cd in enumerate(data.datas) if cd.powered}

    def separate(self, values: NDArray[np.float64]) -> int:
        """Add the cuts of the sets the LP solution ``values`` (the legs in the order
        of ``model.A``) breaks most; returns how many were added."""
        return separate_resource_cuts(
            values, self._legs, lambda c: self.data.datas[c].battery_cap_j,
            lambda c, nodes: energy_cut(self.model, self.data, c, nodes))


def resource_cut(model: pyo.ConcreteModel, c: int, nodes: set[int], leg: Any,
                 reach: Callable[[int], float], home: Callable[[int], float], cap: float,
                 cuts: pyo.ConstraintList) -> None:
    """Add to ``cuts`` the cut of class c and task node set S for a resource that
    grows along a route by ``leg[arc]`` and that a route may spend at most ``cap``
    of, with ``reach(u)`` the least spent before leaving u and ``home(w)`` the least
    still needed after arriving at w (both 0 at the depot): the energy cut
    (:func:`energy_cut`) and the makespan's route-time cut
    (:func:`mdcopt.models.arcs.makespan_cuts.route_time_cut`)."""
    terms = []
    for arc in model.arcs_of[c]:
        _, a, b = arc
        if a in nodes:
            coef = leg[arc] + (0.0 if b in nodes else home(b))
        elif b in nodes:
            coef = leg[arc] - cap + reach(a)
        else:
            continue
        terms.append(coef * model.x[arc])
    cuts.add(sum(terms) <= 0)


def into_legs(model: pyo.ConcreteModel, tasks: AbstractSet[int]) -> list[tuple[int, int, int]]:
    """Every class's legs into the task set (instance indices) from outside it."""
    return [arc for j in tasks for arc in model.into_task[j]
            if arc[1] == DEPOT or int(model.task_of[arc[0], arc[1]]) not in tasks]


def cut_into(model: pyo.ConcreteModel, tasks: set[int]) -> None:
    """DFJ cut in cut form: at least one leg enters the task set from outside."""
    model.subtour_cuts.add(sum(model.x[arc] for arc in into_legs(model, tasks)) >= 1)


SCALE = 1_000_000
"""Leg values become integer capacities (the max-flow takes integers) at this scale."""


class FlowGraph:
    """An LP solution's flow between nodes (``cap``, node 0 the depot) as integer
    capacities at :data:`SCALE`: its islands, and its minimum cuts by max-flow (built
    on the first, since a solution with islands needs none)."""

    def __init__(self, cap: NDArray[np.float64]):
        self.capacity = np.floor(cap * SCALE).astype(np.int64)

    @cached_property
    def flows(self) -> MaxFlow:
        return MaxFlow(self.capacity)

    @property
    def nodes(self) -> int:
        return int(self.capacity.shape[0])

    def short_cut(self, t: int, need: float) -> set[int] | None:
        """The nodes on t's side of a minimum cut between node 0 and t, if the max-flow
        falls short of ``need`` by more than :data:`MAXFLOW_TOL`."""
        if self.flows.value(0, t) >= (need - MAXFLOW_TOL) * SCALE:
            return None
        return set(range(1, self.nodes)) - self.flows.source_side()

    def islands(self) -> list[set[int]]:
        """The node sets the solution links to nothing outside them (its connected
        components without node 0, the depot). Every leg into such a set has value 0,
        so each breaks the cuts of its tasks: a cheap first pass that spares the
        max-flows while the LP still flies loops apart from the depot."""
        from scipy.sparse import csr_matrix
        from scipy.sparse.csgraph import connected_components

        _, labels = connected_components(csr_matrix(self.capacity), directed=True,
                                         connection="weak")
        return [set(np.flatnonzero(labels == label).tolist())
                for label in np.unique(labels) if label != labels[DEPOT]]


def node_flow(model: pyo.ConcreteModel, n: int, values: NDArray[np.float64],
              on: NDArray[np.bool_] | None = None) -> NDArray[np.float64]:
    """(n + 1, n + 1) flow of the solution ``values`` (the legs in the order of
    ``model.A``) between nodes, summed over the classes (0: the depots, j + 1: task j);
    only the legs ``on``, by default all."""
    index = model.leg_index
    on = np.ones(values.shape, dtype=bool) if on is None else on
    flow = np.zeros((n + 1, n + 1))
    np.add.at(flow, (index.tail_task[on], index.head_task[on]), values[on])
    return flow


def violated_sets(model: pyo.ConcreteModel, n: int, values: NDArray[np.float64],
                  tol: float = FRACTIONAL_TOL) -> list[set[int]]:
    """Task sets S that the (fractional) solution ``values`` (the legs in the order of
    ``model.A``, :func:`arc_values`) enters less than once: its islands
    (:meth:`FlowGraph.islands`) if it has any, else by a max-flow from the depots to
    each task. Empty only if the solution breaks no DFJ cut (an exact separation)."""
    on = (values > tol) & (model.leg_index.head != DEPOT)
    graph = FlowGraph(node_flow(model, n, values, on))
    islands = graph.islands()
    if islands:
        return [{v - 1 for v in island} for island in islands]
    found: list[set[int]] = []
    covered: set[int] = set()
    for t in range(1, n + 1):
        side = None if t - 1 in covered else graph.short_cut(t, 1.0)
        if side:
            found.append({v - 1 for v in side})
            covered |= found[-1]
    return found


def violated_class_sets(model: pyo.ConcreteModel, data: ArcModelData,
                        values: NDArray[np.float64], tol: float = FRACTIONAL_TOL
                        ) -> list[tuple[int, set[int], int]]:
    """(class c, node set S, node t in S) where c's legs in ``values`` (as for
    :func:`violated_sets`) enter S less than they enter t (a generalised DFJ cut): per
    class, the islands of its legs that it enters if there are any, else by max-flow
    from c's depot (an exact separation, as :func:`violated_sets`)."""
    index = model.leg_index
    on = (values > tol) & (index.head != DEPOT)
    found: list[tuple[int, set[int], int]] = []
    for c, cd in enumerate(data.datas):
        mine = on & (index.cls == c)
        cap = np.zeros((cd.size + 1, cd.size + 1))
        np.add.at(cap, (index.tail[mine], index.head[mine]), values[mine])
        inflow = cap.sum(axis=0)
        graph = FlowGraph(cap)
        heads = [(island, max(island, key=lambda v: float(inflow[v])))
                 for island in graph.islands()]
        broken = [(c, island, t) for island, t in heads if inflow[t] > MAXFLOW_TOL]
        if broken:
            found.extend(broken)
            continue
        covered: set[int] = set()
        for t in np.argsort(-inflow).tolist():
            if t == DEPOT or inflow[t] <= 10 * tol or t in covered:
                continue
            side = graph.short_cut(t, float(inflow[t]))
            if side:
                found.append((c, side, t))
                covered |= side
    return found


def class_cut(model: pyo.ConcreteModel, c: int, nodes: set[int], t: int) -> None:
    legs_in = [arc for b in nodes for arc in model.into[c, b] if arc[1] not in nodes]
    model.subtour_cuts.add(sum(model.x[arc] for arc in legs_in)
                           >= sum(model.x[arc] for arc in model.into[c, t]))


def subtour_cut(model: pyo.ConcreteModel, data: ArcModelData, c: int, loop: list[int]) -> None:
    """DFJ cut for the tasks of a loop, over the legs of every class."""
    tasks = sorted(int(data.datas[c].tasks[b - 1]) for b in loop)
    legs = [arc for i, ja in enumerate(tasks) for jb in tasks[i + 1:]
            for arc in model.between.get((ja, jb), [])]
    model.subtour_cuts.add(sum(model.x[arc] for arc in legs) <= len(tasks) - 1)
