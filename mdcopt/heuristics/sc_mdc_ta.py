"""SC-MDC-TA, the paper's algorithm (Section III, Algorithms 1-3).

When UAVs are idle at time t (all of them at t = 0, one at a time afterwards), the
work station repeats, until no idle UAV gets a further task:

1. **Quality estimation** (Algorithm 2). UAV i may take task j when
   ``d0_ij <= r_th`` (coverage, from its depot), ``d_ij <= r_com`` and
   ``SINR_ij >= Phi_th`` (the link, at the distance d_ij from where the UAV is now),
   and ``E_ij <= E_th`` with ``E_ij`` the energy to fly to j and transmit there and
   ``E_th`` the energy left minus the energy to fly home from j.
   *Fallback* (literal mode): a UAV with no such task is matched with its nearest
   unexecuted task anyway, as Algorithm 2 lines 11-13 say.
2. **Reverse auction** (Algorithm 3). A match whose waiting time ``d_ij / v_i``
   exceeds ``t_wait_th = (deadline_j - t) - t_tran_j`` is cancelled; a task matched
   with several UAVs goes to the one with the least waiting time.
3. **Execution** (Algorithm 1). A UAV left with one task executes it; with several,
   the nearest. UAVs that lost every task in the auction try again with the tasks
   that remain.

A UAV that ends an event with no task returns home ("If there are no executable
tasks in the coverage area, the UAV returns to its initial point"). When every task
is allocated, the UAVs return home after their current task.

Readings of the paper (``paper/heuristics.md`` has the details):

* Algorithm 2 matches a UAV without eligible task with its nearest task, while the
  text says such a UAV returns home. Default: the algorithm (``strict=False``);
  ``strict=True`` drops the fallback, never breaks a constraint and leaves tasks it
  cannot serve unserved.
* Table II allocates Task 2 to UAV3, which did not bid for it; we read it as a typo
  and give a task only to a bidder.
* The wait check is the deadline: ``t + d_ij/v_i + t_tran_j <= deadline_j``.
* Tie-breaking: equal waiting times go to the lower UAV index; equally near tasks to
  the lower task index. The algorithm is deterministic.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mdcopt.heuristics.simulation import Fleet, TaskPool, Timing, run_heuristic
from mdcopt.instance import Instance
from mdcopt.result import Objective, Result
from mdcopt.tolerances import within


@dataclass(frozen=True)
class Bids:
    """Quality estimation and the wait check of UAVs ``uavs`` for tasks ``tasks``."""

    quality: NDArray[np.bool_]
    on_time: NDArray[np.bool_]
    wait_s: NDArray[np.float64]


def estimate(fleet: Fleet, uavs: NDArray[np.intp], tasks: NDArray[np.intp], t: float) -> Bids:
    """Algorithm 2's four checks and Algorithm 3's wait check (broadcast over pairs)."""
    inst = fleet.instance
    diff = inst.task_xy[tasks] - fleet.pos[uavs]
    d = np.hypot(diff[..., 0], diff[..., 1])
    d0 = inst.depot_distance_m(uavs, tasks)
    per_m = inst.fly_energy_per_m_j[uavs]
    need_j = d * per_m + inst.hover_power_w * inst.transmission_s[tasks]
    threshold_j = fleet.energy_left_j[uavs] - d0 * per_m
    quality = (within(d0, inst.coverage_m[uavs])
               & within(d, inst.link_radius_m(uavs, tasks))
               & within(need_j, threshold_j))
    wait = d / inst.speed_mps[uavs]
    on_time = within(wait, inst.deadline_s[tasks] - t - inst.transmission_s[tasks])
    return Bids(np.asarray(quality), np.asarray(on_time), wait)


class ScPolicy:
    """SC-MDC-TA's decision at an event; see the module docstring."""

    def __init__(self, instance: Instance, strict: bool = False):
        self.strict = strict
        self.instance = instance
        # The farthest leg any task allows each UAV bounds the candidate search; the
        # link radius grows with the task's transmit power, so the strongest task sets it.
        strongest = int(np.argmax(instance.tx_power_w)) if instance.n else 0
        self._link_max = (np.asarray(instance.link_radius_m(np.arange(instance.m), strongest))
                          if instance.n else np.zeros(instance.m))

    def _radius(self, fleet: Fleet, i: int) -> float:
        """No quality-eligible task of UAV i lies farther than this from it."""
        inst = self.instance
        home = float(np.hypot(*(fleet.pos[i] - inst.depot_xy[i])))
        r = min(self._link_max[i], home + inst.coverage_m[i])
        if inst.fly_energy_per_m_j[i] > 0:
            r = min(r, fleet.energy_left_j[i] / inst.fly_energy_per_m_j[i])
        return r * (1 + 1e-6) + 1e-6

    def _fallback(self, fleet: Fleet, pool: TaskPool, i: int) -> int | None:
        """The nearest unexecuted task when UAV i has no quality-eligible one (literal)."""
        if self.strict:
            return None
        for ids, _ in pool.candidates(fleet.pos[i], self._radius(fleet, i)):
            if estimate(fleet, np.full(ids.size, i), ids, 0.0).quality.any():
                return None
        ids, _ = next(pool.candidates(fleet.pos[i]))
        return int(ids[0])

    def __call__(self, fleet: Fleet, pool: TaskPool, idle: Sequence[int], t: float):
        chosen: dict[int, int] = {}
        unmatched = list(idle)
        while unmatched and pool.count:
            leaders, clones = _leaders(fleet, unmatched)
            if len(leaders) == 1:  # the common case: no auction, one nearest-first scan
                i = leaders[0]
                pick = self._alone(fleet, pool, i, t)
                if pick is None:
                    break
                chosen[i] = pick
                pool.remove(pick)
                unmatched = [c for c in unmatched if c != i]
                continue
            fallback = {i: self._fallback(fleet, pool, i) for i in leaders}
            picks: dict[int, int] = {}
            bidders: list[int] = []
            for i in leaders:
                pick, bid = self._scan(fleet, pool, i, leaders, fallback, t)
                if bid:
                    bidders.append(i)
                if pick is not None:
                    picks[i] = pick
            for i, j in picks.items():
                chosen[i] = j
                pool.remove(j)
            # Losers try again; UAVs without any bid, and their clones, return home.
            unmatched = [i for i in unmatched if i not in picks
                         and (i in bidders or clones.get(i) in bidders)]
            if not picks:
                break
        return chosen

    def _alone(self, fleet: Fleet, pool: TaskPool, i: int, t: float) -> int | None:
        """The task of UAV i when it is the only bidder: its nearest eligible task, or
        (literal mode) its nearest task if none passes the quality estimation."""
        saw_quality = False
        for ids, _ in pool.candidates(fleet.pos[i], self._radius(fleet, i)):
            bids = estimate(fleet, np.full(ids.size, i), ids, t)
            ok = bids.quality & bids.on_time
            if ok.any():
                return int(ids[np.argmax(ok)])
            saw_quality = saw_quality or bool(bids.quality.any())
        if saw_quality or self.strict:
            return None
        ids, _ = next(pool.candidates(fleet.pos[i]))
        on_time = estimate(fleet, np.array([i]), ids[:1], t).on_time
        return int(ids[0]) if on_time[0] else None

    def _scan(self, fleet: Fleet, pool: TaskPool, i: int, leaders: list[int],
              fallback: dict[int, int | None], t: float) -> tuple[int | None, bool]:
        """UAV i's nearest task that it wins in the auction, and whether it bid at all."""
        others = np.array([o for o in leaders if o != i], dtype=np.intp)
        bid_any = False
        f = fallback[i]
        if f is not None:
            chunks = iter([(np.array([f]), None)])
        else:
            chunks = pool.candidates(fleet.pos[i], self._radius(fleet, i))
        for ids, _ in chunks:
            mine = estimate(fleet, np.full(ids.size, i), ids, t)
            bid = mine.on_time & (mine.quality | (f is not None))
            if not bid.any():
                continue
            bid_any = True
            ids, wait = ids[bid], mine.wait_s[bid]
            if others.size == 0:
                return int(ids[0]), True
            theirs = estimate(fleet, others[:, None], ids[None, :], t)
            their_bid = theirs.on_time & theirs.quality
            for k, o in enumerate(others):
                fo = fallback[int(o)]
                if fo is not None:  # a fallback UAV bids on its nearest task only
                    their_bid[k] = theirs.on_time[k] & (ids == fo)
            earlier = (theirs.wait_s < wait) | ((theirs.wait_s == wait) & (others[:, None] < i))
            wins = ~(their_bid & earlier).any(axis=0)
            if wins.any():
                return int(ids[np.argmax(wins)]), True
        return None, bid_any


def _leaders(fleet: Fleet, uavs: list[int]) -> tuple[list[int], dict[int, int]]:
    """Split UAVs into leaders and clones (same place, depot, speed, energy, coverage).

    A clone bids exactly like its leader and loses every tie to it, so it can win
    nothing while its leader competes; only leaders need to be scanned.
    """
    inst = fleet.instance
    seen: dict[tuple[float, ...], int] = {}
    leaders: list[int] = []
    clones: dict[int, int] = {}
    for i in uavs:
        key = (*fleet.pos[i], *inst.depot_xy[i], inst.speed_mps[i], inst.altitude_m[i],
               fleet.energy_left_j[i], inst.coverage_m[i])
        if key in seen:
            clones[i] = seen[key]
        else:
            seen[key] = i
            leaders.append(i)
    return leaders, clones


def solve_sc_mdc_ta(instance: Instance, objective: Objective = "avg",
                    strict: bool = False, timing: str | Timing = "events") -> Result:
    """Run SC-MDC-TA on ``instance``; the result is scored by the evaluator.

    Parameters
    ----------
    instance
        The problem.
    objective
        How the plan is scored (the algorithm itself does not change).
    strict
        Drop Algorithm 2's fallback: never break a constraint, leave unservable tasks
        unserved (listed in ``unserved``).
    timing
        When UAVs decide: ``"events"`` (at once), ``"slots:<seconds>"`` (at the end of
        the time slot, as Algorithm 1 steps) or ``"rounds"`` (synchronous rounds);
        :class:`mdcopt.heuristics.simulation.Timing`.
    """
    method = "sc-mdc-ta-strict" if strict else "sc-mdc-ta"
    return run_heuristic(instance, ScPolicy(instance, strict), method, objective, timing)
