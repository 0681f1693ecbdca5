"""The evaluator: the only code in mdcopt that scores a plan.

A route is depot -> tasks in order -> depot. Along it the evaluator computes, for
each UAV, arrival and finish times, flight distance, energy and completion time,
and checks every constraint of eq. (15): coverage (15a), link (15b; legs into a
task only), energy (15c), deadline (15d), and that no task is served twice. Every
number any solver reports comes from here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np

from mdcopt.errors import SolverError
from mdcopt.instance import Instance
from mdcopt.plan import Plan
from mdcopt.result import OBJECTIVES, Objective, Result, Status, Violation, Visit
from mdcopt.tolerances import BOUND_SLACK_RTOL, proves, within


@dataclass(frozen=True)
class RouteScore:
    """What one UAV's route costs and breaks."""

    completion_s: float
    flight_m: float
    energy_j: float
    arrival_s: tuple[float, ...]
    finish_s: tuple[float, ...]
    violations: tuple[Violation, ...]


COLLECTION_ATOL_M = 1e-6
"""A hover point may lie this far beyond its task's collection radius (solver round-off)."""


def score_route(instance: Instance, uav: int, route: list[int] | tuple[int, ...],
                points: np.ndarray | None = None) -> RouteScore:
    """Score UAV ``uav`` flying ``route`` (task indices), hovering at ``points`` ((k, 2);
    default: above each task); duplicates are not checked here.

    Legs run between consecutive hover points, depot to depot. The link radius (15b)
    limits each leg into a hover point and the hover point's distance to its task; a
    hover point beyond the task's collection radius is a ``collection`` violation.
    """
    u = instance.uavs[uav]
    if not route:
        return RouteScore(0.0, 0.0, 0.0, (), (), ())
    idx = np.asarray(route, dtype=np.intp)
    hover_xy = instance.task_xy[idx] if points is None else np.asarray(points, dtype=float)
    points = np.vstack([instance.depot_xy[uav], hover_xy, instance.depot_xy[uav]])
    legs = np.hypot(*np.diff(points, axis=0).T)
    off_m = np.hypot(*(hover_xy - instance.task_xy[idx]).T)
    tran = instance.transmission_s[idx]
    # Arrival at the k-th task: all legs up to it plus the hover times before it.
    leg_time = legs / u.speed_mps
    arrival = np.cumsum(leg_time[:-1]) + np.concatenate(([0.0], np.cumsum(tran)[:-1]))
    finish = arrival + tran
    completion = float(finish[-1] + leg_time[-1])
    flight = float(legs.sum())
    hover = float(tran.sum())
    energy = instance.fly_power_w[uav] * flight / u.speed_mps + instance.hover_power_w * hover

    violations: list[Violation] = []
    depot_m = instance.depot_distance_m(uav, idx)
    coverage_m = instance.coverage_m[uav]
    link_m = np.asarray(instance.link_radius_m(uav, idx), dtype=float).reshape(-1)
    deadline = instance.deadline_s[idx]
    covered = within(depot_m, coverage_m)
    link_m_used = np.maximum(legs[:-1], off_m)
    link_ok = within(link_m_used, link_m)
    radius = instance.collection_m[idx]
    deadline_ok = within(finish, deadline)
    with np.errstate(invalid="ignore"):  # an impossible radius (-inf) has no amount
        for k, j in enumerate(route):
            tid = instance.tasks[j].id
            if not covered[k]:
                violations.append(Violation(u.id, tid, "coverage",
                                            float(depot_m[k] - coverage_m)))
            if not link_ok[k]:
                violations.append(Violation(u.id, tid, "link",
                                            float(link_m_used[k] - link_m[k])))
            if off_m[k] > radius[k] + COLLECTION_ATOL_M:
                violations.append(Violation(u.id, tid, "collection",
                                            float(off_m[k] - radius[k])))
            if not deadline_ok[k]:
                violations.append(Violation(u.id, tid, "deadline",
                                            float(finish[k] - deadline[k])))
    if not within(energy, instance.battery_j[uav]):
        violations.append(Violation(u.id, None, "energy",
                                    float(energy - instance.battery_j[uav])))
    return RouteScore(
        completion, flight, float(energy), tuple(arrival.tolist()), tuple(finish.tolist()),
        tuple(violations),
    )


def evaluate(
    instance: Instance,
    plan: Plan,
    *,
    objective: Objective = "avg",
    method: str = "evaluate",
    allow_drop: bool = False,
    bound_s: float | None = None,
    proven_optimal: bool = False,
    runtime_s: float = 0.0,
    message: str = "",
) -> Result:
    """Score ``plan`` on ``instance``.

    Parameters
    ----------
    instance, plan
        The problem and the routes to score (see :class:`mdcopt.plan.Plan`).
    objective
        ``"avg"``: mean completion time over all m UAVs (eq. 15); ``"makespan"``: max.
    method
        The name recorded in the result.
    allow_drop
        Whether unserved tasks are allowed (they are always listed).
    bound_s
        A solver's proven lower bound on the objective, if it has one.
    proven_optimal
        The solver claims optimality; granted only when ``bound_s`` matches the
        evaluated objective within :data:`OPTIMALITY_RTOL`.
    runtime_s, message
        Recorded as given.

    Returns
    -------
    Result
        With status ``optimal``, ``feasible``, ``violated`` or ``incomplete``.

    Raises
    ------
    SolverError
        If ``bound_s`` exceeds the evaluated objective of a feasible plan: the
        solver's model and the evaluator disagree.
    """
    if objective not in OBJECTIVES:
        raise ValueError(f"objective must be one of {OBJECTIVES}, got {objective!r}")
    completion: dict[str, float] = {}
    energy: dict[str, float] = {}
    flight: dict[str, float] = {}
    violations: list[Violation] = []
    schedule: dict[str, Visit] = {}
    seen: set[int] = set()
    for i, u in enumerate(instance.uavs):
        route = [instance.task_index[t] for t in plan.routes.get(u.id, ())]
        for j in route:
            if j in seen:
                violations.append(Violation(u.id, instance.tasks[j].id, "duplicate"))
            seen.add(j)
        points = None
        if plan.hover_points:
            points = np.array([plan.hover_points.get(instance.tasks[j].id,
                                                     tuple(instance.task_xy[j]))
                               for j in route], dtype=float).reshape(-1, 2)
        score = score_route(instance, i, route, points)
        for j, arrival, finish in zip(route, score.arrival_s, score.finish_s, strict=True):
            # A task served twice keeps its first visit (the second is a violation).
            schedule.setdefault(instance.tasks[j].id, Visit(u.id, arrival, finish))
        completion[u.id] = score.completion_s
        energy[u.id] = score.energy_j
        flight[u.id] = score.flight_m
        violations.extend(score.violations)
    unserved = [t.id for j, t in enumerate(instance.tasks) if j not in seen]
    times = list(completion.values())
    avg = math.fsum(times) / instance.m
    makespan = max(times)
    value = avg if objective == "avg" else makespan

    status: Status
    if violations:
        status = "violated"
    elif unserved and not allow_drop:
        status = "incomplete"
    else:
        status = "feasible"
    gap = None
    if bound_s is not None and status == "feasible":
        scale = max(1.0, abs(value))
        if bound_s > value + BOUND_SLACK_RTOL * scale:
            raise SolverError(
                f"{method}: bound {bound_s!r} exceeds the evaluated objective {value!r}"
            )
        bound_s = min(bound_s, value)
        gap = (value - bound_s) / value if value > 0 else 0.0
        if proven_optimal and proves(bound_s, value):
            status = "optimal"
    return Result(
        instance=instance.name,
        method=method,
        objective=objective,
        status=status,
        objective_s=value,
        avg_completion_s=avg,
        makespan_s=makespan,
        total_energy_j=math.fsum(energy.values()),
        bound_s=bound_s,
        gap=gap,
        routes={u: list(ts) for u, ts in plan.routes.items()},
        completion_s=completion,
        energy_j=energy,
        flight_m=flight,
        unserved=unserved,
        violations=violations,
        runtime_s=runtime_s,
        allow_drop=allow_drop,
        message=message,
        schedule={t.id: schedule[t.id] for t in instance.tasks if t.id in schedule},
        hover_points={t: (float(x), float(y)) for t, (x, y) in plan.hover_points.items()},
    )


def with_status(result: Result, status: Status, message: str = "") -> Result:
    """A copy of ``result`` with another status, for outcomes the evaluator cannot see
    (``infeasible``, ``no_solution``, ``error``)."""
    return replace(result, status=status, message=message or result.message)


def no_plan_result(instance: Instance, *, objective: Objective, method: str, status: Status,
                   message: str, allow_drop: bool = False, runtime_s: float = 0.0) -> Result:
    """The result of a solve that has no plan to show (``infeasible``, ``no_solution``,
    ``error``): the empty plan, scored, with that status and message."""
    empty = evaluate(instance, Plan.empty(instance), objective=objective, method=method,
                     allow_drop=allow_drop, runtime_s=runtime_s)
    return with_status(empty, status, message)
