"""The covering LP over grid walks that the cap covers and the timed route bound share.

Rows: every task covered once (dual pi_j), at most ``|c|`` routes of class c (mu_c; in a
branch on the route counts, between the branch's fewest and most).
Columns: one per task that leaves it out, at a price, and the walks (repeats counted).
Optionally, rows over the legs the walks fly (:class:`LegRows`: the arc model's cuts,
:mod:`mdcopt.models.arcs.walk_cuts`), a walk's coefficient in one the sum of its legs'.
Whatever the duals, :func:`dual_bound` turns them into a proven bound once the least
reduced cost of each class's routes is known (``paper/exact.md``, section 4).
"""

from __future__ import annotations

import itertools
from collections import defaultdict
from dataclasses import dataclass, field

import highspy
import numpy as np
from numpy.typing import NDArray

from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import ClassData, route_usable
from mdcopt.models.routes.labeling import Route, route_of
from mdcopt.models.routes.master import Slot, quiet_highs, run_lp, solve_master


@dataclass(frozen=True)
class LegRows:
    """Rows ``lower_k <= sum over legs of coef_k(c, a, b) x_cab <= upper_k`` over the legs
    of every plan (node 0 is a class's depot, node b + 1 its local task b), that every
    plan's legs keep: in the walk LP a walk's coefficient is the sum over the legs it
    flies, so that a plan's routes keep them too.

    Parameters
    ----------
    lower, upper
        Each row's bounds (``-inf``/``inf`` where it has none).
    entries
        Per class, the arrays (row, a, b, coef) of its nonzero coefficients.
    """

    lower: NDArray[np.float64]
    upper: NDArray[np.float64]
    entries: list[tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                        NDArray[np.float64]]]
    _by_leg: list[dict[tuple[int, int], list[tuple[int, float]]]] = field(
        init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        by_leg: list[dict[tuple[int, int], list[tuple[int, float]]]] = []
        for rows, a, b, coef in self.entries:
            legs: dict[tuple[int, int], list[tuple[int, float]]] = defaultdict(list)
            for k, i, j, v in zip(rows.tolist(), a.tolist(), b.tolist(), coef.tolist(),
                                  strict=True):
                legs[i, j].append((k, v))
            by_leg.append(dict(legs))
        object.__setattr__(self, "_by_leg", by_leg)

    @property
    def count(self) -> int:
        """Rows."""
        return int(self.lower.size)

    def column(self, c: int, walk: list[int]) -> dict[int, float]:
        """Row -> coefficient of the walk of class c (local tasks, from and to the depot)."""
        nodes = [0, *(b + 1 for b in walk), 0]
        out: dict[int, float] = defaultdict(float)
        legs = self._by_leg[c]
        for leg in itertools.pairwise(nodes):
            for k, v in legs.get(leg, ()):
                out[k] += v
        return out

    def prices(self, c: int, y: NDArray[np.float64], size: int) -> NDArray[np.float64]:
        """``(size + 1, size + 1)``: per leg a -> b of class c, ``sum_k y_k coef_k``,
        what the rows' duals ``y`` take off the leg's reduced cost."""
        rows, a, b, coef = self.entries[c]
        out = np.zeros((size + 1, size + 1))
        np.add.at(out, (a, b), y[rows] * coef)
        return out

    def term(self, y: NDArray[np.float64]) -> float:
        """``sum_k min(y_k lower_k, y_k upper_k)``: at most ``y`` times the rows of any
        plan that keeps them (-inf when a dual points at a missing bound)."""
        with np.errstate(invalid="ignore"):
            low, up = y * self.lower, y * self.upper
        return float(np.where(y == 0.0, 0.0, np.minimum(low, up)).sum())


def no_leg_rows(classes: int) -> LegRows:
    """No rows over the legs (the walk LP of the task and class rows alone)."""
    empty = np.zeros(0, dtype=np.int64)
    return LegRows(np.zeros(0), np.zeros(0),
                   [(empty, empty, empty, np.zeros(0)) for _ in range(classes)])


@dataclass(frozen=True)
class RouteCounts:
    """How many routes of each class a plan flies: between ``fewest[c]`` and
    ``most[c]`` (a branch of :mod:`mdcopt.models.routes.count_branches`)."""

    fewest: tuple[int, ...]
    most: tuple[int, ...]

    @classmethod
    def free(cls, sizes: list[int]) -> RouteCounts:
        """Any number, up to one route per UAV of the class."""
        return cls((0,) * len(sizes), tuple(sizes))

    def split(self, c: int) -> tuple[RouteCounts, RouteCounts]:
        """Class c flies ``most[c]`` routes / fewer: every plan is in one of the two."""
        top = self.most[c]
        every = tuple(top if k == c else f for k, f in enumerate(self.fewest))
        fewer = tuple(top - 1 if k == c else u for k, u in enumerate(self.most))
        return RouteCounts(every, self.most), RouteCounts(self.fewest, fewer)


@dataclass(frozen=True)
class WalkDuals:
    """The walk LP's duals: tasks' ``pi``, classes' ``mu`` (clipped to <= 0 where a
    class may fly no route) and the leg rows' ``legs``."""

    pi: NDArray[np.float64]
    mu: NDArray[np.float64]
    legs: NDArray[np.float64]

    def toward(self, other: WalkDuals, alpha: float) -> WalkDuals:
        """``alpha * self + (1 - alpha) * other`` (each sign kept: both keep it)."""
        return WalkDuals(alpha * self.pi + (1.0 - alpha) * other.pi,
                         alpha * self.mu + (1.0 - alpha) * other.mu,
                         alpha * self.legs + (1.0 - alpha) * other.legs)


class WalkLP:
    """min ``out_cost`` x tasks left out + the walks' costs, over the rows above
    (highspy, re-solved after each batch of columns).

    Parameters
    ----------
    n
        Tasks of the instance.
    sizes
        UAVs of each class.
    out_cost
        The price of a task left out (in the objective's units).
    budget
        Each solve's time limit.
    leg_rows
        Rows over the walks' legs (none by default).
    """

    def __init__(self, n: int, sizes: list[int], out_cost: float, budget: TimeBudget,
                 leg_rows: LegRows | None = None):
        self.n, self.budget = n, budget
        self.rows = leg_rows or no_leg_rows(len(sizes))
        self.first_leg_row = n + len(sizes)
        self.fewest = np.zeros(len(sizes), dtype=np.int64)
        self.out_cost, self.phantoms = out_cost, False
        self.h = quiet_highs(budget)
        inf = highspy.kHighsInf
        lower = np.concatenate([np.ones(n), np.full(len(sizes), -inf), self.rows.lower])
        upper = np.concatenate([np.ones(n), np.array(sizes, dtype=float), self.rows.upper])
        self.h.addRows(lower.size, lower, upper, 0, np.zeros(lower.size + 1, dtype=np.int32),
                       np.array([], dtype=np.int32), np.array([]))
        tasks = np.arange(n, dtype=np.int32)
        self.h.addCols(n, np.full(n, out_cost), np.zeros(n), np.full(n, inf), n, tasks, tasks,
                       np.ones(n))
        self.known: set[tuple[int, tuple[int, ...]]] = set()

    def add(self, c: int, tasks: NDArray[np.intp], cost: float = 0.0,
            walk: list[int] | None = None) -> bool:
        """A walk of class c over instance tasks ``tasks`` at ``cost``; False if known.
        With leg rows, ``walk`` is the same walk in the class's local tasks."""
        key = (c, tuple(int(j) for j in tasks))
        if key in self.known:
            return False
        self.known.add(key)
        rows, counts = np.unique(np.asarray(tasks, dtype=np.int64), return_counts=True)
        index = np.append(rows, self.n + c).astype(np.int32)
        values = np.append(counts, 1).astype(float)
        if self.rows.count:
            assert walk is not None, "a walk LP with leg rows needs the local walk"
            legs = self.rows.column(c, walk)
            index = np.append(index, [self.first_leg_row + k for k in legs]).astype(np.int32)
            values = np.append(values, list(legs.values()))
        self.h.addCol(cost, 0.0, highspy.kHighsInf, index.size, index, values)
        return True

    def set_counts(self, counts: RouteCounts) -> None:
        """Let each class fly as many routes as ``counts`` says (a branch)."""
        if not self.phantoms:
            # A route of no task per class, at the price of a task left out: a branch
            # that asks for more routes than its walks give stays feasible.
            k = len(counts.most)
            rows = np.arange(self.n, self.n + k, dtype=np.int32)
            self.h.addCols(k, np.full(k, self.out_cost), np.zeros(k),
                           np.full(k, highspy.kHighsInf), k, np.arange(k, dtype=np.int32),
                           rows, np.ones(k))
            self.phantoms = True
        self.fewest = np.asarray(counts.fewest, dtype=np.int64)
        for c, (fewest, most) in enumerate(zip(counts.fewest, counts.most, strict=True)):
            self.h.changeRowBounds(self.n + c, float(fewest) if fewest else -highspy.kHighsInf,
                                   float(most))

    def usage(self) -> NDArray[np.float64]:
        """Routes of each class in the last solve's LP solution."""
        rows = np.asarray(self.h.getSolution().row_value)
        return rows[self.n:self.first_leg_row]

    def solve(self) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
        """(the LP's value, task duals, class duals clipped to <= 0 where a class may
        fly no route)."""
        value, duals = self.solve_duals()
        return value, duals.pi, duals.mu

    def solve_duals(self) -> tuple[float, WalkDuals]:
        """(the LP's value, its duals)."""
        run_lp(self.h, self.budget, "walk LP")
        y = np.asarray(self.h.getSolution().row_dual)
        first = self.first_leg_row
        mu = y[self.n:first]
        # A row that only caps the routes has a dual <= 0 but for the float noise; one
        # that also asks for routes (a branch's) may have either sign.
        mu = np.where(self.fewest > 0, mu, np.minimum(mu, 0.0))
        return (float(self.h.getInfo().objective_function_value),
                WalkDuals(y[:self.n], mu, y[first:]))


def dual_bound(pi: NDArray[np.float64], mu: NDArray[np.float64], counts: RouteCounts,
               least: list[float], rows_term: float = 0.0) -> float:
    """``sum pi + sum_c min(f_c s_c, u_c s_c)``, ``s_c = mu_c + min(0, rho_c)`` (plus
    ``rows_term``, :meth:`LegRows.term` of the leg rows' duals), for any duals and rho_c
    at most the reduced cost (leg rows' duals taken off) of every route of class c: at
    most the cost of every plan whose routes are among those, that keeps the leg rows
    and flies between ``counts.fewest`` f_c and ``counts.most`` u_c routes of each class.
    With f_c = 0 (:meth:`RouteCounts.free`) and mu_c <= 0 the term is
    ``u_c (mu_c + min(0, rho_c))``.

    Why: a plan's cost is ``sum pi`` plus, over its routes r of class c, ``rho_r +
    mu_c >= s_c``; with k_c routes of class c that is at least ``k_c s_c``, and a linear
    function of k_c in [f_c, u_c] is least at an end."""
    return float(pi.sum() + rows_term
                 + sum(count_term(f, u, m, r) for f, u, m, r in
                       zip(counts.fewest, counts.most, mu.tolist(), least, strict=True)))


def count_term(fewest: int, most: int, mu: float, least: float) -> float:
    """A class's term of :func:`dual_bound`: ``min(fewest s, most s)``, ``s = mu +
    min(0, least)`` (0 for a class that flies no route; inf for one that must fly a
    route and has none)."""
    if most == 0:
        return 0.0
    if fewest and least == np.inf:
        return np.inf
    s = mu + min(0.0, least)
    return min(fewest * s, most * s)


def plan_of_walks(classes: list[list[int]], datas: list[ClassData],
                  walks: list[tuple[int, list[int]]], below_s: float, n: int, m: int,
                  solver: str, budget: TimeBudget) -> list[list[int]] | None:
    """A plan (task indices per UAV) of the elementary walks (class, local tasks) that
    keep their limits and are shorter than ``below_s``, if the integer cover over them
    (least mean completion time) finds one within ``budget``."""
    routes = [(c, route_of(datas[c], c, walk)) for c, walk in walks
              if route_usable(datas[c], walk)]
    columns = [(c, r) for c, r in routes if r.cost_s < below_s]
    if not columns:
        return None
    slots = [Slot(c, tuple(uavs)) for c, uavs in enumerate(classes)]
    solution = solve_master(n, m, slots, columns, "avg", None, None, solver, budget)
    if solution.chosen is None:
        return None
    return plan_of_columns(classes, m, columns, solution.chosen)


def plan_of_columns(classes: list[list[int]], m: int, columns: list[tuple[int, Route]],
                    chosen: list[int]) -> list[list[int]]:
    """The plan (task indices per UAV) of the chosen (class, route) columns, each class's
    routes given to its UAVs in order."""
    plan: list[list[int]] = [[] for _ in range(m)]
    free = [list(uavs) for uavs in classes]
    for r in chosen:
        c, route = columns[r]
        plan[free[c].pop(0)] = list(route.tasks)
    return plan
