"""The cheapest feasible route of a class for every task set: a Held-Karp DP table."""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import ClassData
from mdcopt.models.routes.labeling import Route, route_of
from mdcopt.tolerances import COMPARE_ATOL

SUBSET_DP_MAX_TASKS = 20
"""Classes that can serve at most this many tasks get the full subset DP (2^k k floats)."""


def subset_sums(values: NDArray[np.float64]) -> NDArray[np.float64]:
    """``out[S] = sum of values[b] for the bits b of S``, for all 2^k sets, by doubling."""
    out = np.zeros(1)
    for v in values:
        out = np.concatenate([out, out + v])
    return out


class SubsetTable:
    """The cheapest feasible route of a class for *every* task set (Held-Karp DP).

    ``cost_s[S]`` is the least completion time of a route that visits exactly the set S
    (a bitmask over the class's tasks) within deadlines, battery and link radius (inf
    if none). Deadlines only bound finish times from above, and for a given set the
    energy grows with the time flown, so for a given set and last task the earliest
    route dominates all others: one value per (set, last task) is exact.
    """

    def __init__(self, data: ClassData, budget: TimeBudget | None = None):
        k = data.size
        self.data = data
        full = 1 << k
        self.tran_sum = subset_sums(data.tran_s)  # hover time of each set, s
        popcount = subset_sums(np.ones(k)).astype(np.int8)
        finish = np.full((full, k), np.inf)  # earliest finish at the last task j
        self._pred = np.full((full, k), -1, dtype=np.int8)
        singles = 1 << np.arange(k)
        finish[singles, np.arange(k)] = np.where(data.out_ok, data.out_s + data.tran_s, np.inf)
        leg = np.where(data.leg_ok, data.leg_s, np.inf)  # (from, to)
        for size in range(1, k + 1):
            if budget is not None:
                budget.check()
            sets = np.flatnonzero(popcount == size)
            finish[sets] = self._feasible(finish[sets], sets)
            if size == k:
                break
            for j in range(k):
                open_ = sets[(sets >> j) & 1 == 0]
                if open_.size == 0:
                    continue
                cand = finish[open_] + leg[:, j][None, :]
                arg = np.argmin(cand, axis=1)
                best = cand[np.arange(open_.size), arg] + data.tran_s[j]
                target = open_ | (1 << j)
                better = best < finish[target, j]
                finish[target[better], j] = best[better]
                self._pred[target[better], j] = arg[better]
        finish += data.back_s[None, :]
        self.last = np.argmin(finish, axis=1).astype(np.int8)
        self.cost_s = finish[np.arange(full), self.last]
        self.cost_s[0] = np.inf
        del finish

    def _feasible(self, finish: np.ndarray, sets: np.ndarray) -> np.ndarray:
        """Drop (set, last) states that break a deadline or cannot get home."""
        data = self.data
        finish = np.where(finish <= data.finish_cap_s[None, :], finish, np.inf)
        if data.powered:
            tran = self.tran_sum[sets][:, None]
            energy = (data.fly_power_w * (finish - tran + data.back_s[None, :])
                      + data.hover_w * tran)
            finish = np.where(energy <= data.battery_cap_j, finish, np.inf)
        return finish

    def route(self, mask: int) -> list[int]:
        """The cheapest route visiting ``mask``, as local task indices."""
        j = int(self.last[mask])
        out = []
        while mask:
            out.append(j)
            prev = int(self._pred[mask, j])
            mask &= ~(1 << j)
            j = prev
        return out[::-1]

    def reduced_costs(self, duals: NDArray[np.float64], mu: float, weight: float
                      ) -> NDArray[np.float64]:
        """``weight * c(S) - sum_{j in S} pi_j - mu`` for every set S."""
        # Sets without a feasible route stay at +inf, also where the weight is 0.
        scaled = np.full_like(self.cost_s, np.inf)
        finite = np.isfinite(self.cost_s)
        scaled[finite] = weight * self.cost_s[finite]
        return scaled - subset_sums(duals) - mu

    def routes_below(self, cls: int, duals: NDArray[np.float64], mu: float, weight: float,
                     threshold: float, limit: int | None = None,
                     max_cost_s: float = math.inf, budget: TimeBudget | None = None
                     ) -> list[tuple[float, Route]]:
        """Routes (one per set) with reduced cost <= ``threshold``, most negative first."""
        rc = self.reduced_costs(duals, mu, weight)
        sets = np.flatnonzero((rc <= threshold) & (self.cost_s <= max_cost_s + COMPARE_ATOL))
        if limit is not None and sets.size > limit:
            sets = sets[np.argpartition(rc[sets], limit)[:limit]]
        sets = sets[np.lexsort((sets, rc[sets]))]
        out = []
        for k, s in enumerate(sets.tolist()):
            if budget is not None and k % 4096 == 0:
                budget.check()
            out.append((float(rc[s]), route_of(self.data, cls, self.route(s))))
        return out
