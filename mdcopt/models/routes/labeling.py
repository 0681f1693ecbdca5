"""Elementary labeling: the routes of a class whose reduced cost is below a threshold.

For duals pi (tasks) and mu (the slot's fleet row), a route's reduced cost is
``w * c(route) - sum(pi_j) - mu``, with ``c`` its completion time and ``w`` the
slot's weight (1/m for ``avg``, lambda_s for ``makespan``). :class:`Labeling` finds

* pricing (``same_set_only=False``): routes below the threshold, where a label at a
  task dominates those that visited a superset of its tasks later, with more energy
  and a higher reduced cost; or
* enumeration (``same_set_only=True``): every task set with a route below the
  threshold, with its cheapest route; labels compete only with labels of the same set,
  which is what makes the enumeration complete (it proves optima, see
  :mod:`mdcopt.models.routes.driver`).

Deadlines, battery (with the return home) and the link radius are enforced while
extending a label, so every route found is feasible.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import ClassData, route_cost_s
from mdcopt.tolerances import COMPARE_ATOL, REDUCED_COST_TOL


@dataclass(frozen=True)
class Route:
    """A route of a class: task indices (of the instance) in visiting order.

    ``usable`` is False for routes of a relaxation (a task twice, or a limit broken):
    they may sit in the LP, never in a plan.
    """

    cls: int
    tasks: tuple[int, ...]
    cost_s: float  # completion time, s
    mask: int  # bitmask over the class's local task indices
    usable: bool = True


def route_of(data: ClassData, cls: int, local: list[int], usable: bool = True) -> Route:
    """The :class:`Route` of local task indices ``local``."""
    mask = 0
    for b in local:
        mask |= 1 << b
    return Route(cls, tuple(int(data.tasks[b]) for b in local), route_cost_s(data, local),
                 mask, usable)


@dataclass(frozen=True)
class PricingQuery:
    """What a pricing or enumeration asks of a class, in the master's units."""

    duals: NDArray[np.float64]  # pi_j of the class's tasks (local order)
    mu: float  # dual of the slot's fleet row (<= 0)
    weight: float  # multiplies the completion time in the reduced cost
    threshold: float = -REDUCED_COST_TOL  # keep routes with reduced cost <= this
    max_cost_s: float = math.inf  # routes with a longer completion time are not wanted

    def reduced(self, cost_s: float, tasks_dual: float) -> float:
        """Reduced cost of a route of cost ``cost_s`` whose tasks' duals sum to
        ``tasks_dual``."""
        return self.weight * cost_s - tasks_dual - self.mu


class LabelLimit(Exception):  # noqa: N818 - a limit, not an error
    """The labeling created more labels than it was allowed to."""


@dataclass(frozen=True)
class _Rows:
    """A class's data and a query's duals as Python lists (see :meth:`Labeling._extend`)."""

    succ: list[list[int]]  # per task, the tasks a leg from it may reach
    leg_s: list[list[float]]
    leg_j: list[list[float]]
    priced: list[list[float]]  # weight * (leg + transmission at its head), per leg
    tran_s: list[float]
    finish_cap_s: list[float]
    back_s: list[float]
    back_j: list[float]
    duals: list[float]
    profit: list[float]

    @classmethod
    def of(cls, data: ClassData, query: PricingQuery, profit: NDArray[np.float64]) -> _Rows:
        """The lists of ``data`` at ``query``, with the labels' ``profit`` per task."""
        return cls([np.flatnonzero(row).tolist() for row in data.leg_ok],
                   data.leg_s.tolist(), data.leg_j.tolist(),
                   (query.weight * (data.leg_s + data.tran_s[None, :])).tolist(),
                   data.tran_s.tolist(), data.finish_cap_s.tolist(), data.back_s.tolist(),
                   data.back_j.tolist(), np.asarray(query.duals, dtype=float).tolist(),
                   profit.tolist())


class Labeling:
    """One labeling run over a class (see the module docstring).

    Parameters
    ----------
    data, cls
        The class and its index (recorded in the routes).
    query
        Duals, weight, threshold.
    same_set_only
        Enumeration (True) or pricing (False).
    keep_per_node
        Heuristic pricing: keep only this many best labels per task and extension
        round (``None``: exact).
    max_labels
        Raise :class:`LabelLimit` past this many labels.
    budget
        Raise :class:`mdcopt.models.budget.TimeUp` when it runs out.
    ng, ng_bounds
        An ng relaxation of the class (:class:`mdcopt.models.routes.ng.NgRelaxation`)
        and its completion bounds at these duals: a label whose reduced cost plus the
        bound of its (task, ng-memory) state exceeds the threshold is pruned.
    time_bounds
        Instead of ``ng_bounds`` (with ``ng``): the completion bounds of a time grid,
        ``(ahead, step_s)`` of :meth:`mdcopt.models.routes.cap_walks.CapWalks.ahead`;
        a label at time t still adds at least ``ahead[floor(t / step_s)]``.
    """

    def __init__(self, data: ClassData, cls: int, query: PricingQuery, *,
                 same_set_only: bool = False, keep_per_node: int | None = None,
                 max_labels: int = 2_000_000, budget: TimeBudget | None = None,
                 ng: object | None = None, ng_bounds: NDArray[np.float64] | None = None,
                 time_bounds: tuple[NDArray[np.float64], float] | None = None):
        self.data, self.cls, self.q = data, cls, query
        self.same_set_only, self.keep_per_node = same_set_only, keep_per_node
        self.max_labels, self.budget = max_labels, budget
        bounded = ng_bounds is not None or time_bounds is not None
        # The ng memory moves, flat, for the extension loop (None: no memory is kept).
        ng_to = None if ng is None or not bounded else ng.to  # type: ignore[attr-defined]
        self._flat_to = None if ng_to is None else ng_to.ravel().tolist()
        self._memories = 0 if ng_to is None else int(ng_to.shape[2])
        self.alone = 0 if ng is None else int(ng.alone)  # type: ignore[attr-defined]
        # Every kind of bound as one (step, task, memory) table: ng bounds are one step,
        # no bounds one step of -inf (nothing is pruned).
        if time_bounds is not None:
            self._ahead, self._step_s = time_bounds
        elif ng_bounds is not None:
            self._ahead, self._step_s = ng_bounds[None], math.inf
        else:
            self._ahead, self._step_s = np.full((1, data.size, 1), -math.inf), math.inf
        self._last_step = self._ahead.shape[0] - 1
        # Label columns.
        self.node: list[int] = []
        self.mask: list[int] = []
        self.time_s: list[float] = []
        self.energy_j: list[float] = []
        self.cost: list[float] = []
        self.spent: list[float] = []
        self.parent: list[int] = []
        self.memory: list[int] = []
        # Labels that may dominate a new one: per task (pricing) or per (task, set).
        self.buckets: dict[tuple[int, int], list[int]] = {}
        self.best: dict[int, tuple[float, int]] = {}  # set -> (reduced cost, label)
        self._completion_bound()
        self._rows = _Rows.of(data, query, self.profit)

    def _completion_bound(self) -> None:
        """Each unvisited task can add at most its 'profit' to what a label gains."""
        d, q = self.data, self.q
        cheapest_in = np.minimum(d.out_s, np.where(d.leg_ok, d.leg_s, np.inf).min(
            axis=0, initial=np.inf))
        self.profit = np.maximum(0.0, q.duals - q.weight * (cheapest_in + d.tran_s))
        self.total_profit = float(self.profit.sum())
        self.min_back_s = float(d.back_s.min())

    def _hopeless(self, r: float, spent: float) -> bool:
        q = self.q
        rest = self.total_profit - spent
        return r - rest + q.weight * self.min_back_s - q.mu > q.threshold + COMPARE_ATOL

    def _still_to_come(self, b: int, mem: int, t: float) -> float:
        """A lower bound on the reduced cost a label at task b, ng memory ``mem`` and
        time t still adds (-inf without bounds: nothing is pruned)."""
        return self._ahead.item(min(int(t / self._step_s), self._last_step), b, mem)

    def _key(self, b: int, msk: int) -> tuple[int, int]:
        return (b, msk) if self.same_set_only else (b, 0)

    def _dominated(self, group: list[int], msk: int, t: float, e: float, r: float) -> bool:
        d = self.data
        for p in group:
            if (self.cost[p] <= r + COMPARE_ATOL
                    and (not d.timed or self.time_s[p] <= t + COMPARE_ATOL)
                    and (not d.powered or self.energy_j[p] <= e + COMPARE_ATOL)
                    and (self.same_set_only or self.mask[p] & ~msk == 0)):
                return True
        return False

    def _insert(self, key: tuple[int, int], t: float, e: float, r: float, spent: float,
                parent: int, mem: int) -> int:
        """A new label at task ``key[0]`` with the set of its parent plus that task."""
        p = len(self.node)
        b = key[0]
        msk = (self.mask[parent] if parent >= 0 else 0) | 1 << b
        self.node.append(b)
        self.mask.append(msk)
        self.time_s.append(t)
        self.energy_j.append(e)
        self.cost.append(r)
        self.spent.append(spent)
        self.parent.append(parent)
        self.memory.append(mem)
        self.buckets.setdefault(key, []).append(p)
        if p >= self.max_labels:
            raise LabelLimit(f"more than {self.max_labels} labels")
        if self.budget is not None and p % 4096 == 0:
            self.budget.check()
        back_s = self._rows.back_s[b]
        rc = r + self.q.weight * back_s - self.q.mu
        if (rc <= self.q.threshold and t + back_s <= self.q.max_cost_s
                + COMPARE_ATOL and (msk not in self.best or rc < self.best[msk][0])):
            self.best[msk] = (rc, p)
        return p

    def _start(self) -> list[int]:
        d, q = self.data, self.q
        frontier = []
        for b in np.flatnonzero(d.out_ok).tolist():
            t = d.out_s[b] + d.tran_s[b]
            e = d.out_j[b]
            if t > d.finish_cap_s[b] or (d.powered and e + d.back_j[b] > d.battery_cap_j):
                continue
            r = q.weight * t - q.duals[b]
            if r + self._still_to_come(b, self.alone, t) > q.threshold + COMPARE_ATOL:
                continue
            frontier.append(self._insert(self._key(b, 1 << b), t, e, r, self.profit[b], -1,
                                                     self.alone))
        return frontier

    def _extend(self, p: int, fresh: dict[tuple[int, int], list[int]]) -> list[int]:
        """The labels that extend label ``p`` by one task and survive."""
        d, q, rows = self.data, self.q, self._rows
        a, msk, t0, e0, r0, sp0 = (self.node[p], self.mask[p], self.time_s[p],
                                   self.energy_j[p], self.cost[p], self.spent[p])
        if self._hopeless(r0, sp0):
            return []
        # Python floats and lists, not numpy scalars, and the helpers inlined: this loop
        # runs for every label (millions in an enumeration), with the same sums in the
        # same order as _hopeless and _still_to_come.
        limit = q.threshold + COMPARE_ATOL
        max_s = q.max_cost_s + COMPARE_ATOL
        total, home, mu = self.total_profit, q.weight * self.min_back_s, q.mu
        leg_s, leg_j, priced = rows.leg_s[a], rows.leg_j[a], rows.priced[a]
        powered, battery_j = d.powered, float(d.battery_cap_j)
        flat_to, g = self._flat_to, self._memories
        mem_at = a * d.size * g + self.memory[p]
        ahead, step_s, last = self._ahead.item, self._step_s, self._last_step
        by_set, heuristic = self.same_set_only, self.keep_per_node is not None
        groups = fresh if heuristic else self.buckets
        out = []
        for b in rows.succ[a]:
            bit = 1 << b
            if msk & bit:
                continue
            t = t0 + leg_s[b] + rows.tran_s[b]
            if t > rows.finish_cap_s[b] or t + rows.back_s[b] > max_s:
                continue
            e = e0 + leg_j[b]
            if powered and e + rows.back_j[b] > battery_j:
                continue
            r = r0 + priced[b] - rows.duals[b]
            sp = sp0 + rows.profit[b]
            if r - (total - sp) + home - mu > limit:
                continue
            mem = self.alone
            if flat_to is not None:
                mem = flat_to[mem_at + b * g]
                if mem < 0 or r + ahead(min(int(t / step_s), last), b, mem) > limit:
                    continue
            # Heuristic pricing keeps few labels per task and round: it compares within
            # the round (``fresh``), not with every label ever made at the task.
            key = (b, msk | bit) if by_set else (b, 0)
            group = groups.get(key)
            if group and self._dominated(group, msk | bit, t, e, r):
                continue
            new = self._insert(key, t, e, r, sp, p, mem)
            if heuristic:
                fresh.setdefault(key, []).append(new)
            out.append(new)
        return out

    def _prune_round(self, new: list[int]) -> list[int]:
        if self.keep_per_node is None:
            return new
        per: dict[int, list[int]] = {}
        for p in new:
            per.setdefault(self.node[p], []).append(p)
        return [p for group in per.values()
                for p in sorted(group, key=self.cost.__getitem__)[:self.keep_per_node]]

    def run(self) -> list[tuple[float, Route]]:
        """The routes found, one per task set (its best), by reduced cost."""
        if self.data.size == 0:
            return []
        frontier = self._start()
        while frontier:
            fresh: dict[tuple[int, int], list[int]] = {}
            new = [nq for p in frontier for nq in self._extend(p, fresh)]
            frontier = self._prune_round(new)
        out = []
        for rc, p in self.best.values():
            local: list[int] = []
            while p != -1:
                local.append(self.node[p])
                p = self.parent[p]
            out.append((rc, route_of(self.data, self.cls, local[::-1])))
        out.sort(key=lambda item: (item[0], item[1].tasks))
        return out
