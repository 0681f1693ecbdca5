"""Rounded battery cuts: a task set that no single route can serve within the battery
is entered at least twice (``paper/exact.md``, section 4).

The cut ``x(delta^-(S)) >= 2`` over every class's legs into S strengthens the DFJ cut
``>= 1`` as the rounded capacity cuts of the capacitated VRP do, with the battery as
the capacity. *Valid:* every task is served once, so S is entered at least once; a
plan that enters S once flies one route that serves all of S in a row, and that
route, with the depot, is a closed walk through the depot and S, so its flight is at
least the shortest tour through the class's depot and S (triangle inequality on the
real legs, which are at least the horizontal distances), and its energy at least
``fly_energy_per_m`` times that tour plus the hover of S. Where that exceeds the
battery of every class that can serve all of S, no plan enters S once.

The tour's bound comes from :func:`mdcopt.models.tsp.solve_tsp` (a proven lower
bound, whether or not it ends optimal), unless OR-Tools' quick tour
(:func:`mdcopt.models.routing.short_tour`) already fits the battery; it stops once
it exceeds the battery. Not used on shortened legs (hover points), which can be
shorter than the tasks' distances.

Separation (a heuristic; the cut holds for every such set), on an LP solution: for
each class and each share of :data:`SERVED_THRESHOLDS`, the tasks the class serves at
least that much (where each class is one UAV: edge take-off, seed 8, the LP of two
routes spends one UAV's whole battery on 37.4 tasks' worth of fractional legs); and,
for classes of several UAVs, whose served shares are all 1, the sets grown from each
task along the LP's flow (:func:`_grow`). A candidate the LP enters less than twice
whose tour bound exceeds the batteries is cut; at most :data:`TOURS_PER_ROUND` new
tour bounds per round.
"""

from __future__ import annotations

import math

import numpy as np
import pyomo.environ as pyo
from numpy.typing import NDArray

from mdcopt.instance import Instance
from mdcopt.models.arcs.cuts import into_legs, node_flow
from mdcopt.models.arcs.model import ArcModelData
from mdcopt.models.budget import TimeBudget
from mdcopt.models.routing import short_tour
from mdcopt.models.tsp import solve_tsp, tour_length_m

SERVED_THRESHOLDS = (0.99, 0.9, 0.7, 0.5)
"""Shares of a task a class must serve in the LP for the task to join its candidate set."""

VIOLATION_TOL = 1e-4
"""A set entered this much less than twice is cut."""

TOUR_S = 2.0
"""Time of one tour bound, at most, s (its bound so far is proven even when stopped)."""

TOURS_PER_ROUND = 8
"""New tour bounds per separation round, at most (memoised ones are free)."""

ENERGY_SHARE = 0.5
"""A grown set's tour is bounded only if the LP spends this share of the smallest
battery reaching its tasks (a set far below it cannot need two routes)."""

BOUND_RTOL = 1e-6
"""The tour bound must exceed the battery by this share: HiGHS proves it up to its
tolerances."""


class BatteryCountSeparator:
    """Finds the task sets an LP solution of ``model`` enters less than twice that no
    single route can serve within the battery, and adds their cuts to
    ``model.battery_15c_count_cuts``.

    Parameters
    ----------
    model, data
        The arc model and its data (:func:`mdcopt.models.arcs.model.build_arc_model`).
    instance
        The instance (depots, tasks' positions, energy per metre).
    budget
        The solve's budget; each tour bound gets at most :data:`TOUR_S` of it.
    """

    def __init__(self, model: pyo.ConcreteModel, data: ArcModelData, instance: Instance,
                 budget: TimeBudget):
        self.model, self.data, self.instance, self.budget = model, data, instance, budget
        self.arcs = list(model.A)
        index = model.leg_index
        self._class = index.cls
        self._head = index.head_task - 1  # -1: a depot
        self._leg_j = np.array([float(model.leg_j[arc]) for arc in self.arcs])
        powered = [d.battery_cap_j for d in data.datas if d.powered]
        self._least_battery_j = min(powered, default=np.inf)
        self.needs_two: dict[frozenset[int], bool] = {}

    def separate(self, values: NDArray[np.float64]) -> int:
        """Add the cuts of the candidate sets (each class's served shares, then the
        grown sets: see the module) that the LP solution ``values`` (the legs in the
        order of ``model.A``) breaks; returns how many were added."""
        value = dict(zip(self.arcs, values.tolist(), strict=True))
        tours = len(self.needs_two) + TOURS_PER_ROUND
        added: set[frozenset[int]] = set()
        for tasks in [*self._served_sets(values), *self._grown_sets(values)]:
            if tasks in added or (tasks not in self.needs_two and len(self.needs_two) >= tours):
                continue
            if sum(value[arc] for arc in into_legs(self.model, tasks)) >= 2.0 - VIOLATION_TOL:
                continue
            if self.no_single_route(tasks):
                battery_count_cut(self.model, tasks)
                added.add(tasks)
        return len(added)

    def _served_sets(self, values: NDArray[np.float64]) -> list[frozenset[int]]:
        """Per class and share of :data:`SERVED_THRESHOLDS`, the tasks the class serves
        at least that much."""
        out = []
        for c in range(len(self.data.datas)):
            legs = (self._class == c) & (self._head >= 0)
            served = np.bincount(self._head[legs], weights=values[legs],
                                 minlength=self.instance.n)
            for share in SERVED_THRESHOLDS:
                tasks = frozenset(np.flatnonzero(served >= share).tolist())
                if len(tasks) >= 2:
                    out.append(tasks)
        return out

    def _grown_sets(self, values: NDArray[np.float64]) -> list[frozenset[int]]:
        """From each task, the set grown one task at a time by the task with the most LP
        flow to and from it, while the LP enters it less than three times; the largest
        set on the way entered less than twice is kept if the LP spends at least
        :data:`ENERGY_SHARE` of the smallest battery reaching its tasks. Most energy
        first."""
        n = self.instance.n
        flow = node_flow(self.model, n, values)[1:, 1:]  # between tasks
        link = flow + flow.T
        into = self._head >= 0
        reach_j = np.bincount(self._head[into], weights=(values * self._leg_j)[into],
                              minlength=n).astype(np.float64)
        found: dict[frozenset[int], float] = {}
        for seed in range(n):
            grown = _grow(link, reach_j, seed)
            if grown is not None and grown[1] >= ENERGY_SHARE * self._least_battery_j:
                found[grown[0]] = grown[1]
        return sorted(found, key=lambda tasks: -found[tasks])

    def no_single_route(self, tasks: frozenset[int]) -> bool:
        """Whether the tour bound of ``tasks`` exceeds the battery of every class that
        can serve them all (memoised; a class without a battery can always)."""
        if tasks not in self.needs_two:
            self.needs_two[tasks] = all(
                self._over_battery(c, tasks) for c, d in enumerate(self.data.datas)
                if tasks <= set(d.tasks.tolist()))
        return self.needs_two[tasks]

    def _over_battery(self, c: int, tasks: frozenset[int]) -> bool:
        data = self.data.datas[c]
        if not data.powered:
            return False
        uav, order = data.uavs[0], sorted(tasks)
        inst = self.instance
        xy = np.vstack([inst.depot_xy[uav][None, :], inst.task_xy[order]])
        hover_j = inst.hover_power_w * float(inst.transmission_s[order].sum())
        per_m = float(inst.fly_energy_per_m_j[uav])

        def over(tour_m: float) -> bool:
            return (tour_m * per_m + hover_j) * (1.0 - BOUND_RTOL) > data.battery_cap_j

        # A tour that fits settles it without the exact bound, which is at most as
        # long: the same answer, for a fraction of the time.
        if not over(tour_length_m(xy, short_tour(xy))):
            return False
        # Any bound past this length is over: the loop may stop there.
        past_m = (data.battery_cap_j / (1.0 - BOUND_RTOL) - hover_j) / per_m
        _, bound_m, _ = solve_tsp(xy, self.budget.share(TOUR_S),
                                  enough_m=math.nextafter(past_m, math.inf))
        return over(bound_m)


def _grow(link: NDArray[np.float64], reach_j: NDArray[np.float64], seed: int
          ) -> tuple[frozenset[int], float] | None:
    """The set grown from ``seed`` (see :meth:`BatteryCountSeparator._grown_sets`) and
    the LP's energy into its tasks. Every task is entered once in all, so adding v to
    S changes the flow into S by 1 - (flow between v and S)."""
    inside = np.zeros(link.shape[0], dtype=bool)
    inside[seed] = True
    toward = link[seed].copy()
    entered, energy, best = 1.0, float(reach_j[seed]), None
    while True:
        v = int(np.argmax(np.where(inside, -1.0, toward)))
        if inside[v] or toward[v] <= VIOLATION_TOL:
            return best
        inside[v] = True
        entered += 1.0 - float(toward[v])
        energy += float(reach_j[v])
        toward += link[v]
        if entered >= 3.0:
            return best
        if entered < 2.0 - VIOLATION_TOL:
            best = (frozenset(np.flatnonzero(inside).tolist()), energy)


def battery_count_cut(model: pyo.ConcreteModel, tasks: frozenset[int]) -> None:
    """The task set is entered at least twice (see the module for when this holds)."""
    model.battery_15c_count_cuts.add(sum(model.x[arc] for arc in into_legs(model, tasks)) >= 2)
