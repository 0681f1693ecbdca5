"""Continuous-time event simulation shared by the paper's heuristics.

All UAVs are idle at t = 0. When UAVs become idle (at t = 0, or on finishing a task),
a *policy* decides which task each of them executes next. A UAV that gets no task
returns home and takes no further part; when every task is allocated, each UAV
returns home after its current task (Algorithm 1, lines 22-24). Decisions are handled
in time order; UAVs deciding at the same instant are decided together.

When a UAV that has finished decides is the :class:`Timing` (a reading of the paper,
``paper/heuristics.md``): at once (``events``, the default); at the end of the time
slot of length Δ it finished in (``slots:Δ``); or when every UAV of the round has
finished (``rounds``). A UAV waits for its decision; the wait moves its clock (the
deadline checks see it) but is not part of the plan: the evaluator scores the routes
flown without waiting, which finish no later than the simulated ones.

The simulation only produces routes. It tracks each UAV's position, clock and
energy because the policies' decisions depend on them, but the figures reported for
the plan are computed afterwards by :func:`mdcopt.evaluator.evaluate`.
"""

from __future__ import annotations

import heapq
import math
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.spatial import cKDTree

from mdcopt.errors import OptionError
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


TIMINGS = ("events", "slots:<seconds>", "rounds")


@dataclass(frozen=True)
class Timing:
    """When UAVs that have finished a task decide their next one.

    ``mode`` is ``"events"`` (at once), ``"slots"`` (at the end of the slot of
    ``slot_s`` seconds they finished in; slots start at t = 0) or ``"rounds"`` (when
    every UAV given a task in this round has finished it).
    """

    mode: str = "events"
    slot_s: float = 0.0

    def __post_init__(self) -> None:
        if self.mode not in ("events", "slots", "rounds"):
            raise OptionError(f"must be one of {', '.join(TIMINGS)}, got {self.mode!r}",
                              "timing")
        if self.mode == "slots" and not (math.isfinite(self.slot_s) and self.slot_s > 0):
            raise OptionError(f"the slot must be a positive number of seconds, got "
                              f"{self.slot_s!r}", "timing")

    @classmethod
    def parse(cls, text: str | Timing) -> Timing:
        """``"events"``, ``"rounds"`` or ``"slots:5"`` (a slot of 5 s)."""
        if isinstance(text, Timing):
            return text
        mode, _, slot = str(text).partition(":")
        if mode != "slots" or not slot:
            if slot or mode == "slots":
                raise OptionError(f"must be one of {', '.join(TIMINGS)}, got {text!r}",
                                  "timing")
            return cls(mode)
        try:
            return cls("slots", float(slot))
        except ValueError:
            raise OptionError(f"the slot must be a number of seconds, got {slot!r}",
                              "timing") from None

    def decisions_s(self, finish_s: dict[int, float]) -> dict[int, float]:
        """When each UAV that finishes at ``finish_s[i]`` (this decision's picks) decides."""
        if self.mode == "rounds":
            end = max(finish_s.values(), default=0.0)
            return dict.fromkeys(finish_s, end)
        if self.mode == "slots":
            # A UAV that finishes on a slot's end (up to rounding) decides at that end.
            return {i: math.ceil(f / self.slot_s - 1e-9) * self.slot_s
                    for i, f in finish_s.items()}
        return dict(finish_s)


Policy = Callable[[Fleet, TaskPool, Sequence[int], float], dict[int, int]]
"""Decides, for the UAVs idle at time t, which task each executes (UAV -> task),
and removes those tasks from the pool. UAVs left out get no task and return home."""


def simulate(instance: Instance, policy: Policy,
             timing: Timing = Timing()) -> list[list[int]]:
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
        fleet.clock_s[idle] = t  # a UAV that waited for its decision starts from it
        finish = {i: fleet.execute(i, j) for i, j in sorted(policy(fleet, pool, idle, t).items())}
        for i, decide_s in timing.decisions_s(finish).items():
            heapq.heappush(events, (decide_s, i))
    return fleet.routes


def run_heuristic(instance: Instance, policy: Policy, method: str,
                  objective: Objective, timing: str | Timing = "events",
                  message: str = "") -> Result:
    """Simulate ``policy`` under ``timing`` and score its plan with the evaluator."""
    when = Timing.parse(timing)
    start = time.perf_counter()
    routes = simulate(instance, policy, when)
    runtime = time.perf_counter() - start
    return evaluate(instance, Plan.from_indices(instance, routes), objective=objective,
                    method=method, runtime_s=runtime, message=message)
