"""UAV classes and what both exact models know about a class's routes.

A *class* is a group of UAVs that are interchangeable (same depot, speed, altitude,
battery, coverage); a route of the class can be flown by any of its members. For a
class, :class:`ClassData` holds the tasks it may serve and the leg times, energies and
allowed legs among them. Limits are stored as caps (:func:`mdcopt.tolerances.limit_cap`),
so that a route the models accept is one the evaluator accepts, and the reverse.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import cached_property

import numpy as np
from numpy.typing import NDArray

from mdcopt.feasibility import alone_checks
from mdcopt.instance import Instance
from mdcopt.tolerances import limit_cap, within


@dataclass
class ClassData:
    """One UAV class: its tasks (local index b is instance task ``tasks[b]``) and legs."""

    uavs: list[int]
    tasks: NDArray[np.intp]  # instance indices of the tasks the class can serve
    out_s: NDArray[np.float64]  # depot -> task flight time, s
    back_s: NDArray[np.float64]  # task -> depot flight time, s
    leg_s: NDArray[np.float64]  # task -> task flight time, s
    tran_s: NDArray[np.float64]
    finish_cap_s: NDArray[np.float64]  # latest finish that meets the deadline (inf: none)
    out_j: NDArray[np.float64]  # depot -> task energy incl. hover at the task, J
    leg_j: NDArray[np.float64]  # task -> task energy incl. hover at the head, J
    back_j: NDArray[np.float64]
    battery_j: float
    battery_cap_j: float  # the most energy a route may use (the battery, with tolerance)
    fly_power_w: float  # energy per second of flight, W
    hover_w: float
    out_ok: NDArray[np.bool_]  # link: depot -> task allowed
    leg_ok: NDArray[np.bool_]  # link: task -> task allowed

    @property
    def size(self) -> int:
        """Number of tasks the class can serve."""
        return int(self.tasks.size)

    # Cached: the labeling asks for every label it compares.
    @cached_property
    def timed(self) -> bool:
        """Whether a deadline can bind."""
        return bool(np.isfinite(self.finish_cap_s).any())

    @cached_property
    def powered(self) -> bool:
        """Whether the battery can bind."""
        return math.isfinite(self.battery_j)

    @cached_property
    def reach_s(self) -> NDArray[np.float64]:
        """Earliest completion of each task over the allowed legs (inf: unreachable), s.

        A shortest path from the depot (Bellman-Ford, transmissions included): nothing
        waits, so no route completes a task sooner. It is not always the direct leg:
        legs shortened by the collection radii need not keep the triangle inequality.
        """
        reach = np.where(self.out_ok, self.out_s + self.tran_s, np.inf)
        step = np.where(self.leg_ok, self.leg_s + self.tran_s[None, :], np.inf)
        for _ in range(self.size):
            closer = np.minimum(reach, (reach[:, None] + step).min(axis=0, initial=np.inf))
            if np.array_equal(closer, reach):
                break
            reach = closer
        return reach

    def local_of(self) -> dict[int, int]:
        """Instance task index -> local index."""
        return {int(t): b for b, t in enumerate(self.tasks)}


def uav_classes(instance: Instance) -> list[list[int]]:
    """Groups of interchangeable UAVs, in order of their first member."""
    groups: dict[tuple[float, ...], list[int]] = {}
    for i, u in enumerate(instance.uavs):
        key = (u.x, u.y, u.speed_mps, u.altitude_m, float(instance.battery_j[i]),
               float(instance.coverage_m[i]))
        groups.setdefault(key, []).append(i)
    return list(groups.values())


def class_data(instance: Instance, uavs: list[int], shorten: bool = False) -> ClassData:
    """Build the class's data; tasks it cannot serve even alone are left out.

    With ``shorten``, every leg is max(0, d - r_a - r_b) long, r the collection radii
    of its ends (0 at the depot): no leg between hover points is shorter, so every
    route's time and energy here are lower bounds of the real ones (a relaxation for
    the close-enough problem; ``paper/exact.md``, section 6).
    """
    i = uavs[0]
    v = instance.speed_mps[i]
    per_m = instance.fly_energy_per_m_j[i]
    hover = instance.hover_power_w
    tasks = np.flatnonzero(alone_checks(instance, uavs=np.array([i]),
                                        shorten=shorten).servable[0])
    tran = instance.transmission_s[tasks]
    xy = instance.task_xy[tasks]
    dd = np.hypot(xy[:, None, 0] - xy[None, :, 0], xy[:, None, 1] - xy[None, :, 1])
    link = np.asarray(instance.link_radius_m(i, tasks), dtype=float).reshape(-1)
    d0 = instance.depot_distance_m(i, tasks)
    if shorten:
        r = instance.collection_m[tasks]
        dd = np.maximum(0.0, dd - r[:, None] - r[None, :])
        d0 = np.maximum(0.0, d0 - r)
    leg_ok = within(dd, link[None, :])
    np.fill_diagonal(leg_ok, False)
    battery = float(instance.battery_j[i])
    return ClassData(
        uavs=uavs, tasks=tasks, out_s=d0 / v, back_s=d0 / v, leg_s=dd / v, tran_s=tran,
        finish_cap_s=limit_cap(instance.deadline_s[tasks]),
        out_j=d0 * per_m + hover * tran, leg_j=dd * per_m + hover * tran[None, :],
        back_j=d0 * per_m, battery_j=battery, battery_cap_j=float(limit_cap(battery)),
        fly_power_w=float(instance.fly_power_w[i]), hover_w=float(hover),
        out_ok=within(d0, link), leg_ok=leg_ok,
    )


def route_cost_s(data: ClassData, local: list[int]) -> float:
    """Completion time of a route given by local task indices, s."""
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


def route_usable(data: ClassData, local: list[int]) -> bool:
    """Whether a route (local indices) visits each task once and keeps every limit."""
    if len(set(local)) != len(local) or not data.out_ok[local[0]]:
        return False
    t = data.out_s[local[0]] + data.tran_s[local[0]]
    if t > data.finish_cap_s[local[0]]:
        return False
    for a, b in itertools.pairwise(local):
        if not data.leg_ok[a, b]:
            return False
        t += data.leg_s[a, b] + data.tran_s[b]
        if t > data.finish_cap_s[b]:
            return False
    return not data.powered or route_energy_j(data, local) <= data.battery_cap_j


BINDING_SHARE = 0.45
"""The deadlines bind when half of the best plan's tasks finish later than this share
of their deadline. The median share, with OR-Tools' plan of 1 s (n = 50, the nine
cells): 0.16-0.44 with the paper's slack 1-2 (seeds 0-29; 4 of the 270 scenarios
above 0.40), 0.47-0.69 with ``--deadline-slack 0.1-0.4`` (seeds 0-9)."""


def deadlines_bind(datas: list[ClassData], classes: list[list[int]],
                   routes: list[list[int]], share: float = BINDING_SHARE) -> bool:
    """Whether half of the plan's tasks finish later than ``share`` of their deadline
    (:func:`median_finish_share`): where they do not, the deadlines are far from what
    the plan needs, and the models that carry them in their relaxations (the timed
    route bound, the arc model's time flows) lift little for their time."""
    return median_finish_share(datas, classes, routes) > share


def median_finish_share(datas: list[ClassData], classes: list[list[int]],
                        routes: list[list[int]]) -> float:
    """The median over the plan's tasks of finish time / latest finish (0 for a task
    without a deadline, and for a plan without tasks)."""
    shares = []
    for uavs, data in zip(classes, datas, strict=True):
        local = data.local_of()
        for i in uavs:
            t = 0.0
            for k, j in enumerate(routes[i]):
                b = local[j]
                a = local[routes[i][k - 1]] if k else None
                t += (data.out_s[b] if a is None else data.leg_s[a, b]) + data.tran_s[b]
                shares.append(t / data.finish_cap_s[b])
    return float(np.median(shares)) if shares else 0.0
