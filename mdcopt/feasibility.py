"""Whether a UAV could serve a task on its own: the checks behind generated scenarios'
feasibility, the exact solver's infeasibility proofs, and its route data.

A route through other tasks can only arrive later and use more energy than the direct
round trip (triangle inequality), so a pair that fails ``on_time`` or ``charged`` here
fails on every route. ``link_direct`` is different: a task out of link range from the
depot may still be reached through another task.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from mdcopt.instance import Instance
from mdcopt.tolerances import within


@dataclass(frozen=True)
class AloneChecks:
    """(m, k) masks for UAVs ``uavs`` and tasks ``tasks``."""

    covered: NDArray[np.bool_]
    link_direct: NDArray[np.bool_]
    on_time: NDArray[np.bool_]
    charged: NDArray[np.bool_]

    @property
    def servable(self) -> NDArray[np.bool_]:
        """Covered, in time and with energy for the round trip (the link aside)."""
        return self.covered & self.on_time & self.charged


def alone_checks(instance: Instance, uavs: NDArray[np.intp] | None = None,
                 tasks: NDArray[np.intp] | None = None, shorten: bool = False) -> AloneChecks:
    """The single-task checks for every pair of ``uavs`` x ``tasks`` (default: all);
    with ``shorten``, the flights are to the nearest point of each task's collection
    disc (a relaxation: no hover point is nearer). Coverage stays about the task."""
    ii = (np.arange(instance.m) if uavs is None else np.asarray(uavs))[:, None]
    jj = (np.arange(instance.n) if tasks is None else np.asarray(tasks))[None, :]
    d0 = instance.depot_distance_m(ii, jj)
    covered = np.asarray(instance.covers(ii, jj))
    if shorten:
        d0 = np.maximum(0.0, d0 - instance.collection_m[jj])
    tran = instance.transmission_s[jj]
    return AloneChecks(
        covered=covered,
        link_direct=np.asarray(within(d0, instance.link_radius_m(ii, jj))),
        on_time=np.asarray(within(d0 / instance.speed_mps[ii] + tran, instance.deadline_s[jj])),
        charged=np.asarray(within(2 * d0 * instance.fly_energy_per_m_j[ii]
                                  + instance.hover_power_w * tran, instance.battery_j[ii])),
    )


def task_blocks(n: int, block: int = 4096) -> list[NDArray[np.intp]]:
    """Task index blocks small enough that an (m, block) array stays a few MiB."""
    return [np.arange(a, min(a + block, n)) for a in range(0, n, block)]


def longest_leg_m(instance: Instance) -> float:
    """No leg between a depot or task and another is longer: the bounding box's diagonal."""
    points = np.vstack([instance.task_xy, instance.depot_xy])
    return float(np.hypot(*np.ptp(points, axis=0)))


def route_time_cap_s(instance: Instance, uav: int) -> float:
    """No route of ``uav`` that visits each task at most once takes longer, s."""
    legs = (instance.n + 1) * longest_leg_m(instance) / instance.speed_mps[uav]
    return legs + float(instance.transmission_s.sum())


def plan_cap_s(instance: Instance) -> float:
    """No plan's total route time (so neither its mean nor its makespan) is larger, s:
    its routes have at most n + m legs in all."""
    legs = (instance.n + instance.m) * longest_leg_m(instance) / float(instance.speed_mps.min())
    return legs + float(instance.transmission_s.sum())


def drop_cost_s(instance: Instance) -> float:
    """A cost per unserved task above anything a plan's objective could save, s."""
    return 2.0 * plan_cap_s(instance) + 1.0


def infeasibility_reason(instance: Instance, shorten: bool = False
                         ) -> tuple[str, list[int]] | None:
    """A cheap proof that some tasks cannot be served, with those tasks, or None (with
    ``shorten``, flights to the nearest point of each collection disc)."""
    bad: dict[str, list[int]] = {}
    for tasks in task_blocks(instance.n):
        c = alone_checks(instance, tasks=tasks, shorten=shorten)
        for k, j in enumerate(tasks.tolist()):
            if not c.covered[:, k].any():
                bad.setdefault("covered by no UAV", []).append(j)
            elif not (c.covered & c.on_time)[:, k].any():
                bad.setdefault("deadline missed by every covering UAV even flying straight "
                               "there", []).append(j)
            elif not c.servable[:, k].any():
                bad.setdefault("battery too small for the round trip of every covering UAV",
                               []).append(j)
    if not bad:
        return None
    parts = [f"{', '.join(instance.tasks[j].id for j in js[:5])}{' ...' if len(js) > 5 else ''}"
             f": {why}" for why, js in bad.items()]
    return "; ".join(parts), sorted(j for js in bad.values() for j in js)


def trivial_bound_s(instance: Instance, objective: str, tasks: list[int],
                    shorten: bool = False) -> float:
    """A bound every plan serving ``tasks`` meets: someone must fly to the hardest one
    (with ``shorten``, to the nearest point of its collection disc)."""
    if not tasks:
        return 0.0
    ii = np.arange(instance.m)[:, None]
    jj = np.asarray(tasks)[None, :]
    d0 = instance.depot_distance_m(ii, jj)
    if shorten:
        d0 = np.maximum(0.0, d0 - instance.collection_m[jj])
    trip = (2 * d0 / instance.speed_mps[:, None]
            + instance.transmission_s[jj])
    trip = np.where(instance.covers(ii, jj), trip, np.inf)
    hardest = float(trip.min(axis=0).max())
    return hardest if objective == "makespan" else hardest / instance.m
