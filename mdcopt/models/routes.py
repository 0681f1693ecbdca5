"""Routes of one UAV class: their data, and the labeling that prices and enumerates them.

A *class* is a group of UAVs that are interchangeable (same depot, speed, altitude,
battery, coverage); a route of the class can be flown by any of its members. For a
class, :class:`ClassData` holds the tasks it may serve and the leg times, energies and
allowed arcs among them; :func:`label_routes` finds elementary routes

* whose reduced cost ``w * c(route) - sum(pi_j) - mu`` is below a threshold, where
  ``c`` is the route's completion time (pricing: threshold 0), or
* all of them, one per task set, with reduced cost up to a gap (enumeration, which
  proves optimality; see :mod:`mdcopt.models.exact`).

Deadlines, battery (with the return home) and the link radius are enforced while
extending a route, so every route found is feasible. Labels at the same task are
compared by dominance: fewer tasks visited (a subset), lower reduced cost, earlier,
less energy used. A completion bound prunes labels that cannot reach the threshold.
"""

from __future__ import annotations

import itertools
import math
import time
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray

from mdcopt.feasibility import alone_checks
from mdcopt.instance import Instance, within

EPS = 1e-9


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


@dataclass
class ClassData:
    """What the labeling needs to know about one UAV class."""

    uavs: list[int]
    tasks: NDArray[np.intp]  # instance indices of the tasks the class can serve
    out_s: NDArray[np.float64]  # depot -> task flight time, s
    back_s: NDArray[np.float64]  # task -> depot flight time, s
    leg_s: NDArray[np.float64]  # task -> task flight time, s
    tran_s: NDArray[np.float64]
    latest_finish_s: NDArray[np.float64]  # deadlines (inf where none)
    out_j: NDArray[np.float64]  # depot -> task energy incl. hover at the task, J
    leg_j: NDArray[np.float64]  # task -> task energy incl. hover at the head, J
    back_j: NDArray[np.float64]
    battery_j: float
    fly_power_w: float  # energy per second of flight, W
    hover_w: float
    out_ok: NDArray[np.bool_]  # link: depot -> task allowed
    leg_ok: NDArray[np.bool_]  # link: task -> task allowed
    timed: bool = field(default=False)
    powered: bool = field(default=False)

    @property
    def size(self) -> int:
        """Number of tasks the class can serve."""
        return int(self.tasks.size)


def uav_classes(instance: Instance) -> list[list[int]]:
    """Groups of interchangeable UAVs, in order of their first member."""
    groups: dict[tuple[float, ...], list[int]] = {}
    for i, u in enumerate(instance.uavs):
        key = (u.x, u.y, u.speed_mps, u.altitude_m, float(instance.battery_j[i]),
               float(instance.coverage_m[i]))
        groups.setdefault(key, []).append(i)
    return list(groups.values())


def class_data(instance: Instance, uavs: list[int]) -> ClassData:
    """Build the class's data; tasks it cannot serve even alone are left out."""
    i = uavs[0]
    v = instance.speed_mps[i]
    per_m = instance.fly_energy_per_m_j[i]
    hover = instance.hover_power_w
    all_tasks = np.arange(instance.n)
    d0 = instance.depot_distance_m(i, all_tasks)
    tran = instance.transmission_s
    deadline = instance.deadline_s
    battery = float(instance.battery_j[i])
    tasks = np.flatnonzero(alone_checks(instance, uavs=np.array([i])).servable[0])
    xy = instance.task_xy[tasks]
    dd = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    link = np.asarray(instance.link_radius_m(i, tasks), dtype=float).reshape(-1)
    d0 = d0[tasks]
    leg_ok = within(dd, link[None, :])
    np.fill_diagonal(leg_ok, False)
    return ClassData(
        uavs=uavs, tasks=tasks, out_s=d0 / v, back_s=d0 / v, leg_s=dd / v,
        tran_s=tran[tasks], latest_finish_s=deadline[tasks],
        out_j=d0 * per_m + hover * tran[tasks], leg_j=dd * per_m + hover * tran[tasks][None, :],
        back_j=d0 * per_m, battery_j=battery, fly_power_w=float(instance.fly_power_w[i]),
        hover_w=float(hover), out_ok=within(d0, link), leg_ok=leg_ok,
        timed=bool(np.isfinite(deadline[tasks]).any()), powered=math.isfinite(battery),
    )


def route_cost_s(data: ClassData, local: list[int]) -> float:
    """Completion time of a route given by local task indices."""
    t = data.out_s[local[0]] + data.tran_s[local[0]]
    for a, b in itertools.pairwise(local):
        t += data.leg_s[a, b] + data.tran_s[b]
    return float(t + data.back_s[local[-1]])


def route_energy_j(data: ClassData, local: list[int]) -> float:
    """Energy of a route given by local task indices (flight and hovers), J."""
    e = data.out_j[local[0]]
    for a, b in itertools.pairwise(local):
        e += data.leg_j[a, b]
    return float(e + data.back_j[local[-1]])


class LabelLimit(Exception):  # noqa: N818 - a limit, not an error
    """The labeling created more labels than it was allowed to."""


def label_routes(
    data: ClassData,
    cls: int,
    duals: NDArray[np.float64],
    mu: float,
    weight: float = 1.0,
    threshold: float = -1e-7,
    enumerate_all: bool = False,
    max_cost_s: float = math.inf,
    max_labels: int = 2_000_000,
    keep_per_node: int | None = None,
    deadline: float | None = None,
    ng: NgRelaxation | None = None,
    bounds: NDArray[np.float64] | None = None,
) -> list[tuple[float, Route]]:
    """Elementary routes of class ``cls`` with reduced cost <= ``threshold``.

    Parameters
    ----------
    data
        The class.
    cls
        Its index (recorded in the routes).
    duals
        pi_j for the class's tasks (local order), already in objective units.
    mu
        The dual of the class's fleet-size row (<= 0).
    weight
        Multiplies the completion time in the reduced cost (lambda_i for makespan).
    threshold
        Keep routes whose reduced cost is at most this.
    enumerate_all
        Dominance only between labels of the same task set, so that every task set
        with a route below the threshold is returned, with its cheapest route.
        Otherwise labels of subsets dominate too (pricing).
    max_cost_s
        Routes with a longer completion time are not wanted.
    max_labels
        Raise :class:`LabelLimit` past this many labels.
    keep_per_node
        Heuristic pricing: keep only this many best labels per task and extension
        round. ``None`` is exact.
    deadline
        A ``time.perf_counter()`` value; raise :class:`LabelLimit` when it passes.
    ng, bounds
        An ng relaxation of the class and its :meth:`NgRelaxation.completion_bounds` at
        these duals: a label at state (task, ng-memory) is pruned when its reduced cost
        plus the bound exceeds the threshold (much stronger than the default bound).

    Returns
    -------
    list of (reduced cost, Route)
        One route per task set (its best), sorted by reduced cost.
    """
    k = data.size
    if k == 0:
        return []
    # Completion bound: each unvisited task can add at most its 'profit' to the gain.
    min_in = np.minimum(data.out_s, np.where(data.leg_ok, data.leg_s, np.inf).min(axis=0,
                        initial=np.inf))
    profit = np.maximum(0.0, duals - weight * (min_in + data.tran_s))
    total_profit = float(profit.sum())
    min_back = float(data.back_s.min())

    # Label columns: node, mask, time, energy, partial reduced cost, spent profit, parent.
    node: list[int] = []
    mask: list[int] = []
    time_s: list[float] = []
    energy_j: list[float] = []
    cost: list[float] = []
    spent: list[float] = []
    parent: list[int] = []
    memory: list[int] = []  # ng-memory index at the label's task (with ``ng``)
    buckets: list[dict[int, list[int]] | list[int]] = [
        {} if enumerate_all else [] for _ in range(k)]

    def dominated(b: int, msk: int, t: float, e: float, r: float) -> bool:
        # Heuristic pricing keeps few labels per task and round: compare within the round
        # (``fresh``), not with every label ever made there.
        group = (buckets[b].get(msk, []) if enumerate_all  # type: ignore[union-attr]
                 else fresh.get(b, []) if keep_per_node is not None else buckets[b])
        for q in group:
            if (cost[q] <= r + EPS and (not data.timed or time_s[q] <= t + EPS)
                    and (not data.powered or energy_j[q] <= e + EPS)
                    and (enumerate_all or mask[q] & ~msk == 0)):
                return True
        return False

    def insert(b: int, msk: int, t: float, e: float, r: float, sp: float, par: int,
               mem: int = 1) -> int:
        q = len(node)
        memory.append(mem)
        node.append(b)
        mask.append(msk)
        time_s.append(t)
        energy_j.append(e)
        cost.append(r)
        spent.append(sp)
        parent.append(par)
        if enumerate_all:
            buckets[b].setdefault(msk, []).append(q)  # type: ignore[union-attr]
        else:
            buckets[b].append(q)  # type: ignore[union-attr]
        if q >= max_labels:
            raise LabelLimit(f"more than {max_labels} labels")
        if deadline is not None and q % 4096 == 0 and time.perf_counter() > deadline:
            raise LabelLimit("time limit during labeling")
        return q

    best: dict[int, tuple[float, int]] = {}

    def consider(q: int) -> None:
        rc = cost[q] + weight * data.back_s[node[q]] - mu
        fits = rc <= threshold and time_s[q] + data.back_s[node[q]] <= max_cost_s + EPS
        if fits and (mask[q] not in best or rc < best[mask[q]][0]):
            best[mask[q]] = (rc, q)

    frontier: list[int] = []
    for b in range(k):
        if not data.out_ok[b]:
            continue
        t = data.out_s[b] + data.tran_s[b]
        e = data.out_j[b]
        if t > data.latest_finish_s[b] + EPS:
            continue
        if data.powered and e + data.back_j[b] > data.battery_j + EPS:
            continue
        r = weight * t - duals[b]
        if bounds is not None and r + bounds[b, 1] > threshold + EPS:
            continue
        q = insert(b, 1 << b, t, e, r, profit[b], -1)
        frontier.append(q)
        consider(q)

    fresh: dict[int, list[int]] = {}
    while frontier:
        new: list[int] = []
        fresh = {}
        for q in frontier:
            a, msk, t0, e0, r0, sp0 = node[q], mask[q], time_s[q], energy_j[q], cost[q], spent[q]
            mem0 = memory[q]
            # Even collecting every remaining profit cannot reach the threshold: prune.
            if r0 - (total_profit - sp0) + weight * min_back - mu > threshold + EPS:
                continue
            for b in np.flatnonzero(data.leg_ok[a]).tolist():
                bit = 1 << b
                if msk & bit:
                    continue
                t = t0 + data.leg_s[a, b] + data.tran_s[b]
                if t > data.latest_finish_s[b] + EPS or t + data.back_s[b] > max_cost_s + EPS:
                    continue
                e = e0 + data.leg_j[a, b]
                if data.powered and e + data.back_j[b] > data.battery_j + EPS:
                    continue
                r = r0 + weight * (data.leg_s[a, b] + data.tran_s[b]) - duals[b]
                sp = sp0 + profit[b]
                if r - (total_profit - sp) + weight * min_back - mu > threshold + EPS:
                    continue
                mem = 1
                if ng is not None and bounds is not None:
                    mem = int(ng.to[a, b, mem0])
                    if mem < 0 or r + bounds[b, mem] > threshold + EPS:
                        continue
                if dominated(b, msk | bit, t, e, r):
                    continue
                nq = insert(b, msk | bit, t, e, r, sp, q, mem)
                if keep_per_node is not None:
                    fresh.setdefault(b, []).append(nq)
                new.append(nq)
                consider(nq)
        if keep_per_node is not None:
            per: dict[int, list[int]] = {}
            for q in new:
                per.setdefault(node[q], []).append(q)
            new = [q for group in per.values()
                   for q in sorted(group, key=cost.__getitem__)[:keep_per_node]]
        frontier = new

    out: list[tuple[float, Route]] = []
    for msk, (rc, q) in best.items():
        local: list[int] = []
        while q != -1:
            local.append(node[q])
            q = parent[q]
        local.reverse()
        out.append((rc, Route(cls, tuple(int(data.tasks[x]) for x in local),
                              route_cost_s(data, local), msk)))
    out.sort(key=lambda item: (item[0], item[1].tasks))
    return out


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

    def __init__(self, data: ClassData):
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
        finish = np.where(finish <= data.latest_finish_s[None, :] + EPS, finish, np.inf)
        if data.powered:
            tran = self.tran_sum[sets][:, None]
            energy = (data.fly_power_w * (finish - tran + data.back_s[None, :])
                      + data.hover_w * tran)
            finish = np.where(energy <= data.battery_j + EPS, finish, np.inf)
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
                     max_cost_s: float = math.inf) -> list[tuple[float, Route]]:
        """Routes (one per set) with reduced cost <= ``threshold``, most negative first."""
        rc = self.reduced_costs(duals, mu, weight)
        sets = np.flatnonzero((rc <= threshold) & (self.cost_s <= max_cost_s + EPS))
        if limit is not None and sets.size > limit:
            sets = sets[np.argpartition(rc[sets], limit)[:limit]]
        sets = sets[np.lexsort((sets, rc[sets]))]
        out = []
        for s in sets.tolist():
            local = self.route(s)
            out.append((float(rc[s]), Route(cls, tuple(int(self.data.tasks[b]) for b in local),
                                            route_cost_s(self.data, local), s)))
        return out


NG_SIZE = 8
"""Neighbourhood size of the ng-route relaxation (each task remembers its 7 nearest)."""


def route_usable(data: ClassData, local: list[int]) -> bool:
    """Whether a route (local indices) visits each task once and keeps every limit."""
    if len(set(local)) != len(local) or not data.out_ok[local[0]]:
        return False
    t = data.out_s[local[0]] + data.tran_s[local[0]]
    if t > data.latest_finish_s[local[0]] + EPS:
        return False
    for a, b in itertools.pairwise(local):
        if not data.leg_ok[a, b]:
            return False
        t += data.leg_s[a, b] + data.tran_s[b]
        if t > data.latest_finish_s[b] + EPS:
            return False
    return not data.powered or route_energy_j(data, local) <= data.battery_j + EPS


class NgRelaxation:
    """ng-route relaxation of a class's routes, as a DP over (task, ng-memory) states.

    Each task j has a neighbourhood N_j (itself and its nearest tasks). A route may
    revisit a task unless the task is in its *memory*, which after arriving at b is
    ``{b} | (memory & N_b)``; elementary routes are ng-routes, so a minimum over
    ng-routes is a lower bound over elementary ones. Time and energy are left out
    (a further relaxation), and routes have at most k visits. ``price`` gives the most
    negative reduced costs (routes may repeat tasks or break limits: they serve the LP
    bound only); ``completion_bounds`` gives, for every state, a lower bound on the
    reduced cost of any elementary completion, which prunes the enumeration.
    """

    def __init__(self, data: ClassData, size: int = NG_SIZE):
        k = data.size
        self.data = data
        self.g = g = min(size, k)
        dist = np.where(np.eye(k, dtype=bool), -1.0, data.leg_s)  # itself first
        self.hood = np.argsort(dist, axis=1, kind="stable")[:, :g]  # (k, g)
        pos = np.full((k, k), -1, dtype=np.int64)
        for j in range(k):
            pos[j, self.hood[j]] = np.arange(g)
        memories = np.arange(1 << g)
        bits = (memories[:, None] >> np.arange(g)[None, :]) & 1  # (2^g, g)
        # to[i, b, mem] = memory index at b after i -> b from memory mem at i, or -1.
        self.to = np.full((k, k, 1 << g), -1, dtype=np.int64)
        for i in range(k):
            for b in np.flatnonzero(data.leg_ok[i]).tolist():
                keep = pos[b, self.hood[i]]  # where i's neighbours sit in N_b (-1: absent)
                present = keep >= 0
                new = np.ones(1 << g, dtype=np.int64)  # bit 0: b itself
                if present.any():
                    new = new | (bits[:, present] << keep[present][None, :]).sum(axis=1)
                if pos[i, b] >= 0:  # b is in i's memory neighbourhood: barred if remembered
                    new = np.where(bits[:, pos[i, b]] == 1, -1, new)
                self.to[i, b] = new

    def _arc_costs(self, duals: NDArray[np.float64], weight: float) -> tuple[np.ndarray, ...]:
        data = self.data
        start = np.where(data.out_ok, weight * (data.out_s + data.tran_s) - duals, np.inf)
        arc = np.where(data.leg_ok, weight * (data.leg_s + data.tran_s[None, :])
                       - duals[None, :], np.inf)
        end = weight * data.back_s
        return start, arc, end

    def _forward(self, duals: NDArray[np.float64], weight: float) -> list[np.ndarray]:
        start, arc, _ = self._arc_costs(duals, weight)
        k, full = self.data.size, 1 << self.g
        layer = np.full((k, full), np.inf)
        layer[np.arange(k), 1] = start
        layers = [layer]
        # Flat target of (i, b, mem): b * 2^g + memory at b, -1 where the move is barred.
        flat_to = np.where(self.to >= 0, np.arange(k)[None, :, None] * full + self.to, -1)
        for _ in range(1, k):
            val = layer[:, None, :] + arc[:, :, None]  # (i, b, mem)
            ok = (flat_to >= 0) & np.isfinite(val)
            if not ok.any():
                break
            nxt = np.full(k * full, np.inf)
            np.minimum.at(nxt, flat_to[ok], val[ok])
            layer = nxt.reshape(k, full)
            layers.append(layer)
        return layers

    def price(self, cls: int, duals: NDArray[np.float64], mu: float, weight: float,
              threshold: float = -1e-7, limit: int = 40) -> list[tuple[float, Route]]:
        """The most negative ng-routes (at most ``limit``), reconstructed by backtracking."""
        start, arc, end = self._arc_costs(duals, weight)
        layers = self._forward(duals, weight)
        cands: list[tuple[float, int, int, int]] = []
        for depth, layer in enumerate(layers):
            rc = layer + end[:, None] - mu
            flat = np.flatnonzero(rc <= threshold)
            if flat.size > limit:
                flat = flat[np.argpartition(rc.ravel()[flat], limit)[:limit]]
            cands.extend((float(rc.ravel()[f]), depth, *divmod(int(f), rc.shape[1]))
                         for f in flat)
        cands.sort()
        out: list[tuple[float, Route]] = []
        seen: set[tuple[int, ...]] = set()
        for rc_value, depth, b, mem in cands:
            local = self._backtrack(layers, arc, start, depth, b, mem)
            if local is None or tuple(local) in seen:
                continue
            seen.add(tuple(local))
            mask = 0
            for x in local:
                mask |= 1 << x
            usable = route_usable(self.data, local)
            out.append((rc_value, Route(cls, tuple(int(self.data.tasks[x]) for x in local),
                                        route_cost_s(self.data, local), mask, usable)))
            if len(out) >= limit:
                break
        return out

    def _backtrack(self, layers: list[np.ndarray], arc: np.ndarray, start: np.ndarray,
                   depth: int, b: int, mem: int) -> list[int] | None:
        route = [b]
        value = layers[depth][b, mem]
        while depth > 0:
            prev = layers[depth - 1]
            ii, mm = np.nonzero(self.to[:, b, :] == mem)  # states that move into (b, mem)
            cand = prev[ii, mm] + arc[ii, b]
            hit = np.flatnonzero(np.abs(cand - value) <= 1e-9 + 1e-12 * abs(value))
            if hit.size == 0:
                return None
            i, m_i = int(ii[hit[0]]), int(mm[hit[0]])
            route.append(i)
            b, mem, value, depth = i, m_i, prev[i, m_i], depth - 1
        if abs(start[b] - value) > 1e-9 + 1e-12 * abs(value) or mem != 1:
            return None
        return route[::-1]

    def completion_bounds(self, duals: NDArray[np.float64], mu: float,
                          weight: float) -> np.ndarray:
        """(k, 2^g): a lower bound on the reduced cost still to come from each state,
        return home and -mu included."""
        _, arc, end = self._arc_costs(duals, weight)
        k, full = self.data.size, 1 << self.g
        bound = np.repeat((end - mu)[:, None], full, axis=1)
        rows = np.arange(k)[None, :, None]
        barred = self.to < 0
        safe_to = np.maximum(self.to, 0)
        for _ in range(1, k):
            # via[i, b, mem]: move i -> b from memory mem, then the best from (b, to[i, b, mem]).
            via = np.where(barred, np.inf, arc[:, :, None] + bound[rows, safe_to])
            best = np.minimum(bound, via.min(axis=1))
            if np.array_equal(best, bound):
                break
            bound = best
        return bound
