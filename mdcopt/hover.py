"""Hover points for fixed routes: a second-order cone program per route, in cvxpy.

A UAV may collect a task's data anywhere within the task's collection radius
(``collection_radius_m``). For a route whose tasks and order are fixed, the hover points
p_1 .. p_k that make it fastest solve

    minimise    sum_l t_l                              (the route's flight length, m)
    subject to  ||p_1 - depot|| <= t_0, ||p_{i+1} - p_i|| <= t_i, ||depot - p_k|| <= t_k
                ||p_i - task_i|| <= r_i                  (collection radius)
                t_{i-1} <= link_i, ||p_i - task_i|| <= link_i  (15b)
                (t_0 + ... + t_{i-1}) / v + tran_1 + ... + tran_i <= deadline_i   (15d)
                fly energy per m x sum_l t_l + hover power x sum_i tran_i <= battery (15c)

Every constraint is monotone in the leg lengths, so t_l equals the leg's length at an
optimum, and the program is exact. Routes are independent, so minimising each route's
time minimises both the mean and the largest completion time: the objective needs no
coupling. The conic solver is Clarabel (through cvxpy). Limits carry a margin of 1e-9
relative so that round-off cannot make the evaluator see a violation; the evaluator
scores the result, and a route whose SOCP has no solution (its order cannot meet a
deadline with any points) keeps the points it had, so the plan is reported
``violated``, not silently changed.
"""

from __future__ import annotations

import math
import time

import numpy as np

from mdcopt.evaluator import evaluate, score_route
from mdcopt.instance import Instance
from mdcopt.plan import Plan
from mdcopt.result import Objective, Result

MARGIN_RTOL = 1e-9
"""Relative margin kept from every limit in the SOCP (the evaluator's own tolerance is
also 1e-9 relative: the solution's round-off stays inside it)."""


def route_points(instance: Instance, uav: int, route: list[int]) -> np.ndarray | None:
    """The best hover points ((k, 2), m) of ``uav`` flying ``route`` (task indices), or
    None if the SOCP has no solution."""
    import cvxpy as cp

    k = len(route)
    idx = np.asarray(route, dtype=np.intp)
    centres = instance.task_xy[idx]
    radius = instance.collection_m[idx]
    depot = instance.depot_xy[uav]
    link = np.asarray(instance.link_radius_m(uav, idx), dtype=float).reshape(-1)
    if (link < 0).any():
        return None
    v = float(instance.speed_mps[uav])
    tran = instance.transmission_s[idx]
    deadline = instance.deadline_s[idx]
    battery = float(instance.battery_j[uav])

    p = cp.Variable((k, 2))
    t = cp.Variable(k + 1)
    off = cp.norm(p - centres, 2, axis=1)
    path = cp.vstack([depot[None, :], p, depot[None, :]])
    legs = cp.norm(path[1:] - path[:-1], 2, axis=1)
    cons = [legs <= t, off <= np.minimum(radius, np.where(np.isfinite(link), link, np.inf))]
    finite_link = np.isfinite(link)
    if finite_link.any():
        cons.append(t[:k][finite_link] <= _cap(link[finite_link]))
    finish = cp.cumsum(t[:k]) / v + np.cumsum(tran)
    timed = np.isfinite(deadline)
    if timed.any():
        cons.append(finish[timed] <= _cap(deadline[timed]))
    if math.isfinite(battery):
        per_m = float(instance.fly_energy_per_m_j[uav])
        cons.append(per_m * cp.sum(t) + instance.hover_power_w * float(tran.sum())
                    <= float(_cap(np.array([battery]))[0]))
    problem = cp.Problem(cp.Minimize(cp.sum(t)), cons)
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return None
    if problem.status not in (cp.OPTIMAL, cp.OPTIMAL_INACCURATE) or p.value is None:
        return None
    return _inside(np.asarray(p.value), centres, radius)


def _cap(limit: np.ndarray) -> np.ndarray:
    return limit - MARGIN_RTOL * np.maximum(1.0, np.abs(limit))


def _inside(points: np.ndarray, centres: np.ndarray, radius: np.ndarray) -> np.ndarray:
    """Pull each point onto its disc where round-off left it outside."""
    off = points - centres
    dist = np.hypot(off[:, 0], off[:, 1])
    scale = np.where(dist > radius, radius / np.maximum(dist, 1e-300), 1.0)
    return centres + off * scale[:, None]


def refine(instance: Instance, plan: Plan, objective: Objective = "avg",
           method: str = "refine") -> Result:
    """Keep each UAV's tasks and order; choose the hover points that minimise the
    objective (see the module docstring). Scored by the evaluator; never worse than the
    plan's own points (or the task positions), route by route.

    Parameters
    ----------
    instance, plan
        The problem and the plan to refine (its hover points, if any, are the start).
    objective
        ``"avg"`` or ``"makespan"`` (the same points minimise both).
    method
        The name recorded in the result.
    """
    start = time.perf_counter()
    points = dict(plan.hover_points)
    notes = []
    for i, u in enumerate(instance.uavs):
        route = [instance.task_index[t] for t in plan.routes.get(u.id, ())]
        if not route:
            continue
        found = route_points(instance, i, route)
        if found is None:
            notes.append(f"{u.id}: no hover points meet every limit (kept as given)")
            continue
        given = np.array([points.get(instance.tasks[j].id, tuple(instance.task_xy[j]))
                          for j in route], dtype=float)
        if _route_better(instance, i, route, given, found):
            points.update({instance.tasks[j].id: (float(x), float(y))
                           for j, (x, y) in zip(route, found, strict=True)})
    refined = plan.with_points(points)
    return evaluate(instance, refined, objective=objective, method=method,
                    runtime_s=time.perf_counter() - start, message="; ".join(notes))


def _route_better(instance: Instance, uav: int, route: list[int], before: np.ndarray,
                  after: np.ndarray) -> bool:
    """Whether hover points ``after`` give UAV ``uav``'s route no more violations and no
    longer a completion time than ``before`` (both (k, 2), m)."""
    old, new = (score_route(instance, uav, route, points) for points in (before, after))
    return (len(new.violations), new.completion_s) <= (len(old.violations), old.completion_s)
