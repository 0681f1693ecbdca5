"""The covering LP over grid walks that the cap covers and the timed route bound share.

Rows: every task covered once (dual pi_j), at most ``|c|`` routes of class c (mu_c).
Columns: one per task that leaves it out, at a price, and the walks (repeats counted).
Whatever the duals, :func:`dual_bound` turns them into a proven bound once the least
reduced cost of each class's routes is known (``paper/exact.md``, section 4).
"""

from __future__ import annotations

import highspy
import numpy as np
from numpy.typing import NDArray

from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import ClassData, route_usable
from mdcopt.models.routes.labeling import Route, route_of
from mdcopt.models.routes.master import Slot, quiet_highs, run_lp, solve_master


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
    """

    def __init__(self, n: int, sizes: list[int], out_cost: float, budget: TimeBudget):
        self.n, self.budget = n, budget
        self.h = quiet_highs(budget)
        inf = highspy.kHighsInf
        lower = np.concatenate([np.ones(n), np.full(len(sizes), -inf)])
        upper = np.concatenate([np.ones(n), np.array(sizes, dtype=float)])
        self.h.addRows(lower.size, lower, upper, 0, np.zeros(lower.size + 1, dtype=np.int32),
                       np.array([], dtype=np.int32), np.array([]))
        rows = np.arange(n, dtype=np.int32)
        self.h.addCols(n, np.full(n, out_cost), np.zeros(n), np.full(n, inf), n, rows, rows,
                       np.ones(n))
        self.known: set[tuple[int, tuple[int, ...]]] = set()

    def add(self, c: int, tasks: NDArray[np.intp], cost: float = 0.0) -> bool:
        """A walk of class c over instance tasks ``tasks`` at ``cost``; False if known."""
        key = (c, tuple(int(j) for j in tasks))
        if key in self.known:
            return False
        self.known.add(key)
        rows, counts = np.unique(np.asarray(tasks, dtype=np.int64), return_counts=True)
        index = np.append(rows, self.n + c).astype(np.int32)
        self.h.addCol(cost, 0.0, highspy.kHighsInf, index.size, index,
                      np.append(counts, 1).astype(float))
        return True

    def solve(self) -> tuple[float, NDArray[np.float64], NDArray[np.float64]]:
        """(the LP's value, task duals, class duals clipped to <= 0)."""
        run_lp(self.h, self.budget, "walk LP")
        y = np.asarray(self.h.getSolution().row_dual)
        return (float(self.h.getInfo().objective_function_value), y[:self.n],
                np.minimum(y[self.n:], 0.0))


def dual_bound(pi: NDArray[np.float64], mu: NDArray[np.float64], sizes: list[int],
               least: list[float]) -> float:
    """``sum pi + sum_c |c| (mu_c + min(0, rho_c))``, for any duals with mu <= 0 and
    rho_c at most the reduced cost of every route of class c: at most the cost of
    every plan whose routes are among those (see the module)."""
    return float(pi.sum() + sum(s * (u + min(0.0, r))
                                for s, u, r in zip(sizes, mu.tolist(), least, strict=True)))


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
