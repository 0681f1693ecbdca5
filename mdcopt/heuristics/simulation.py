"""Continuous-time event simulation shared by the paper's heuristics.

All UAVs are idle at t = 0. When UAVs become idle (at t = 0, or on finishing a task),
a *policy* decides which task each of them executes next. A UAV that gets no task
returns home and takes no further part; when every task is allocated, each UAV
returns home after its current task (Algorithm 1, lines 22-24). Events are handled
in time order; UAVs idle at the same instant are decided together.

The simulation only produces routes. It tracks each UAV's position, clock and
energy because the policies' decisions depend on them, but the figures reported for
the plan are computed afterwards by :func:`mdcopt.evaluator.evaluate`.
"""

from __future__ import annotations

import heapq
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from mdcopt.evaluator import evaluate
from mdcopt.instance import Instance
from mdcopt.plan import Plan
from mdcopt.result import Objective, Result


class TaskPool:
    """The unexecuted tasks, with nearest-first candidate search.

    A k-d tree over the tasks still alive when it was built; executed tasks are
    marked dead and skipped, and the tree is rebuilt once half of it is dead, so a
    search costs O(log n) amortised however many tasks have gone.
    """

    def __init__(self, xy: NDArray[np.float64]):
        self.xy = xy
        self.alive = np.ones(len(xy), dtype=bool)
        self.count = len(xy)
        self._rebuild()

    def _rebuild(self) -> None:
        self._ids = np.flatnonzero(self.alive)
        self._tree = cKDTree(self.xy[self._ids]) if self._ids.size else None
        self._dead_in_tree = 0

    def remove(self, j: int) -> None:
        """Mark task ``j`` executed."""
        self.alive[j] = False
        self.count -= 1
        self._dead_in_tree += 1
        if self._dead_in_tree * 2 > self._ids.size:
            self._rebuild()

    def candidates(self, point: NDArray[np.float64], radius: float = np.inf):
        """Yield (task indices, distances) of alive tasks within ``radius`` of ``point``,
        in chunks of growing size, nearest first (ties by task index, also across chunks)."""
        if self._tree is None:
            return
        size = self._ids.size
        k, done = 16, -1.0
        while True:
            k = min(k, size)
            _, pos = self._tree.query(point, k=k, distance_upper_bound=radius)
            pos = np.atleast_1d(pos)
            pos = pos[pos < size]
            exhausted = pos.size < k or k == size
            ids = self._ids[pos]
            d = np.hypot(*(self.xy[ids] - point).T)
            keep = (d > done) & self.alive[ids]
            if not exhausted and d.size:
                keep &= d < d.max()  # ties at the edge of this chunk wait for the next one
            if keep.any():
                ids, d = ids[keep], d[keep]
                order = np.lexsort((ids, d))
                done = float(d[order[-1]])
                yield ids[order], d[order]
            if exhausted:
                return
            k *= 4


@dataclass
class Fleet:
    """What the policies see of the UAVs during the simulation."""

    instance: Instance
    pos: NDArray[np.float64]
    clock_s: NDArray[np.float64]
    energy_left_j: NDArray[np.float64]
    routes: list[list[int]]

    @classmethod
    def at_depots(cls, instance: Instance) -> Fleet:
        """All UAVs at their depots at t = 0 with full batteries."""
        return cls(instance, instance.depot_xy.copy(), np.zeros(instance.m),
                   instance.battery_j.copy(), [[] for _ in range(instance.m)])

    def execute(self, i: int, j: int) -> float:
        """UAV ``i`` flies to task ``j`` and transmits; returns its finish time, s."""
        inst = self.instance
        leg = float(np.hypot(*(inst.task_xy[j] - self.pos[i])))
        self.clock_s[i] += leg / inst.speed_mps[i] + inst.transmission_s[j]
        self.energy_left_j[i] -= (leg * inst.fly_energy_per_m_j[i]
                                  + inst.hover_power_w * inst.transmission_s[j])
        self.pos[i] = inst.task_xy[j]
        self.routes[i].append(j)
        return float(self.clock_s[i])


Policy = Callable[[Fleet, TaskPool, Sequence[int], float], dict[int, int]]
"""Decides, for the UAVs idle at time t, which task each executes (UAV -> task),
and removes those tasks from the pool. UAVs left out get no task and return home."""


def simulate(instance: Instance, policy: Policy) -> list[list[int]]:
    """Run the event simulation; returns each UAV's route as task indices."""
    fleet = Fleet.at_depots(instance)
    pool = TaskPool(instance.task_xy)
    events = [(0.0, i) for i in range(instance.m)]
    heapq.heapify(events)
    while events and pool.count:
        t, first = heapq.heappop(events)
        idle = [first]
        while events and events[0][0] == t:
            idle.append(heapq.heappop(events)[1])
        idle.sort()
        for i, j in sorted(policy(fleet, pool, idle, t).items()):
            heapq.heappush(events, (fleet.execute(i, j), i))
    return fleet.routes


def run_heuristic(instance: Instance, policy: Policy, method: str,
                  objective: Objective, message: str = "") -> Result:
    """Simulate ``policy`` and score its plan with the evaluator."""
    start = time.perf_counter()
    routes = simulate(instance, policy)
    runtime = time.perf_counter() - start
    return evaluate(instance, Plan.from_indices(instance, routes), objective=objective,
                    method=method, runtime_s=runtime, message=message)
