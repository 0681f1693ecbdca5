"""The exact solver: proven optima, or a plan with a proven bound and its gap.

Method (``paper/exact.md`` has the derivation):

1. Cheap infeasibility reasons: a task no UAV covers, a deadline no UAV meets flying
   straight there, a battery too small for every covering UAV's round trip.
2. A single UAV without deadlines or link limits is a TSP: a DFJ cutting-plane loop
   (:mod:`mdcopt.models.tsp`).
3. Otherwise, route-based: OR-Tools gives an incumbent (upper bound UB); column
   generation over the route master LP (:mod:`mdcopt.models.route_master`) with
   elementary labeling (:mod:`mdcopt.models.routes`) gives the LP bound LB. Every
   route of a plan better than UB has reduced cost at most UB - LB at the final
   duals, so enumerating all of them and solving the integer master over them with
   HiGHS proves the optimum. If the enumeration is too large or time runs out, the
   result keeps the best plan and the best proven bound. This is the method where
   every UAV class can serve at most 20 tasks (or when tasks may be dropped).
4. Where a class can serve more, its route pricing is slow and the ng-route LP bound
   weak: the arc model with lazily added cuts (:mod:`mdcopt.models.arc_cuts`).

Every figure of the result comes from the evaluator; ``bound_s`` is the solver's proven
bound, and the status is ``optimal`` only where the evaluator agrees with it to 1e-9.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace

import numpy as np
import pyomo.environ as pyo

from mdcopt.evaluator import evaluate, with_status
from mdcopt.feasibility import alone_checks, drop_cost_s, task_blocks
from mdcopt.instance import Instance
from mdcopt.models.highs import exact_highs
from mdcopt.models.route_master import MasterLP, Slot, build_route_master_model
from mdcopt.models.routes import (
    SUBSET_DP_MAX_TASKS,
    ClassData,
    LabelLimit,
    NgRelaxation,
    Route,
    SubsetTable,
    class_data,
    label_routes,
    route_cost_s,
    uav_classes,
)
from mdcopt.plan import Plan
from mdcopt.result import Objective, Result

PRICE_COLUMNS = 40  # new columns per slot and pricing round
ENUMERATION_LABELS = 3_000_000
ENUMERATION_COLUMNS = 300_000


def infeasibility_reason(instance: Instance) -> tuple[str, list[int]] | None:
    """A cheap proof that some tasks cannot be served, with those tasks, or None."""
    bad: dict[str, list[int]] = {}
    for tasks in task_blocks(instance.n):
        c = alone_checks(instance, tasks=tasks)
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


def trivial_bound_s(instance: Instance, objective: Objective, tasks: list[int]) -> float:
    """A bound every plan serving ``tasks`` meets: someone must fly to the hardest one."""
    if not tasks:
        return 0.0
    ii = np.arange(instance.m)[:, None]
    jj = np.asarray(tasks)[None, :]
    trip = (2 * instance.depot_distance_m(ii, jj) / instance.speed_mps[:, None]
            + instance.transmission_s[jj])
    trip = np.where(instance.covers(ii, jj), trip, np.inf)
    hardest = float(trip.min(axis=0).max())
    return hardest if objective == "makespan" else hardest / instance.m


@dataclass
class ExactStats:
    """What the exact solver did (put in the result's ``extra``)."""

    model: str = "routes"
    lp_bound_s: float | None = None
    cg_iterations: int = 0
    columns: int = 0
    enumerated: int | None = None
    incumbent_s: float | None = None
    warm_start: bool = False
    notes: list[str] = field(default_factory=list)

    def to_dict(self) -> dict[str, object]:
        """JSON form."""
        return {"exact": {"model": self.model, "lp_bound_s": self.lp_bound_s,
                          "cg_iterations": self.cg_iterations, "columns": self.columns,
                          "enumerated": self.enumerated, "incumbent_s": self.incumbent_s,
                          "warm_start": self.warm_start, "notes": self.notes}}


class _Clock:
    def __init__(self, limit_s: float):
        self.start = time.perf_counter()
        self.limit_s = limit_s

    def left(self) -> float:
        return self.limit_s - (time.perf_counter() - self.start)

    def elapsed(self) -> float:
        return time.perf_counter() - self.start

    def deadline(self) -> float:
        return self.start + self.limit_s


def solve_exact(instance: Instance, objective: Objective = "avg", time_limit_s: float = 60.0,
                solver: str = "appsi_highs", allow_drop: bool = False,
                model: str = "auto") -> Result:
    """Solve the paper's problem (eq. 16) exactly, within ``time_limit_s``.

    Parameters
    ----------
    instance, objective
        The problem and ``"avg"`` (eq. 16) or ``"makespan"``.
    time_limit_s
        Wall-clock limit for the whole solve; a stopped solve returns its best plan
        and best proven bound (status ``feasible``) or ``no_solution``.
    solver
        Pyomo solver for the integer models (``appsi_highs`` by default; ``gurobi``,
        ``cplex``, ``scip`` where installed).
    allow_drop
        Serve as many tasks as possible first, then minimise the objective.
    model
        ``"auto"`` (TSP loop for a single unconstrained UAV; the arc model where a UAV
        class can serve more than 20 tasks and every task must be served; else
        routes), ``"routes"``, ``"arcs"`` (:mod:`mdcopt.models.arc_cuts`) or
        ``"compact"`` (the teaching model of :mod:`mdcopt.models.compact`).

    Returns
    -------
    Result
        Scored by the evaluator, with ``bound_s`` and ``gap``; status ``optimal`` only
        when proven.
    """
    clock = _Clock(time_limit_s)
    stats = ExactStats()
    reason = infeasibility_reason(instance)
    dropped_upfront: list[int] = []
    if reason is not None:
        message, tasks = reason
        if not allow_drop:
            return _infeasible(instance, objective, clock, message)
        dropped_upfront = tasks
        stats.notes.append(f"dropped (cannot be served): {message}")

    if model == "compact":
        from mdcopt.models.compact import solve_compact

        return solve_compact(instance, objective, time_limit_s, solver, allow_drop)
    if (model == "auto" and instance.m == 1 and not dropped_upfront and not allow_drop
            and _is_plain_tsp(instance)):
        from mdcopt.models.tsp import solve_tsp_instance

        return solve_tsp_instance(instance, objective, time_limit_s, solver)
    if not instance.n:
        return _finish(instance, objective, [[] for _ in instance.uavs], 0.0, True, clock,
                       stats, 0.0, allow_drop)
    # (Tasks are dropped upfront only with allow_drop.)
    if model == "arcs" or (model == "auto" and not allow_drop and _large_classes(instance)):
        if allow_drop:
            raise ValueError("model 'arcs' serves every task; drop tasks with 'routes'")
        return _solve_arcs(instance, objective, clock, stats)
    return _solve_routes(instance, objective, clock, solver, allow_drop, dropped_upfront, stats)


def _infeasible(instance: Instance, objective: Objective, clock: _Clock, message: str,
                stats: ExactStats | None = None) -> Result:
    """The empty plan with status infeasible and the reason."""
    empty = evaluate(instance, Plan.from_indices(instance, [[] for _ in instance.uavs]),
                     objective=objective, method="exact", runtime_s=clock.elapsed())
    result = with_status(empty, "infeasible", f"infeasible: {message}")
    return result if stats is None else replace(result, extra=stats.to_dict())


def _large_classes(instance: Instance) -> bool:
    """Whether some UAV class can serve more tasks than the subset DP takes: there the
    route model's pricing is slow and its LP bound weak, and the arc model is better."""
    leaders = np.array([c[0] for c in uav_classes(instance)])
    # class_data serves exactly the tasks each class's first UAV could serve alone.
    return bool((alone_checks(instance, uavs=leaders).servable.sum(axis=1)
                 > SUBSET_DP_MAX_TASKS).any())


def _incumbent(instance: Instance, objective: Objective, clock: _Clock, drop: bool,
               stats: ExactStats) -> list[list[int]] | None:
    """OR-Tools' plan for a small share of the time, if the evaluator finds it feasible."""
    from mdcopt.models.routing import heuristic_start, incumbent_budget_s, ortools_routes

    routes = ortools_routes(instance, objective, incumbent_budget_s(instance.n, clock.limit_s),
                            allow_drop=drop, initial=heuristic_start(instance))
    if routes is None:
        return None
    scored = evaluate(instance, Plan.from_indices(instance, routes), objective=objective,
                      allow_drop=drop)
    if not scored.feasible:
        return None
    stats.incumbent_s = float(scored.objective_s or 0.0)
    return routes


def _solve_arcs(instance: Instance, objective: Objective, clock: _Clock,
                stats: ExactStats) -> Result:
    """The arc model with lazy cuts (:mod:`mdcopt.models.arc_cuts`), from OR-Tools' plan."""
    from mdcopt.models.arc_cuts import solve_arc_cuts

    stats.model = "arcs"
    incumbent = _incumbent(instance, objective, clock, False, stats)
    stats.warm_start = incumbent is not None
    outcome = solve_arc_cuts(instance, objective, max(0.0, clock.left()), incumbent)
    stats.cg_iterations = outcome.rounds
    stats.notes.append(f"arc model: {outcome.rounds} integer solves, {outcome.cuts} cuts")
    if outcome.infeasible and incumbent is None:
        return _infeasible(instance, objective, clock, "no plan serves every task within the "
                           "limits (proven by the arc model)", stats)
    lower = trivial_bound_s(instance, objective, list(range(instance.n)))
    if outcome.bound_s is not None:
        lower = max(lower, outcome.bound_s)
    stats.lp_bound_s = outcome.bound_s
    routes = _better(instance, objective, False, outcome.routes, incumbent)
    if not outcome.optimal and routes is None:
        stats.notes.append("no plan found in the time limit")
    return _finish(instance, objective, routes, lower, outcome.optimal, clock, stats, 0.0,
                   False)


def _is_plain_tsp(instance: Instance) -> bool:
    """One UAV, every task covered, no deadlines and no link limit that binds."""
    tasks = np.arange(instance.n)
    if not np.isinf(instance.deadline_s).all() or not instance.covers(0, tasks).all():
        return False
    link = instance.link_radius_m(0, np.arange(instance.n))
    xy = np.vstack([instance.task_xy, instance.depot_xy])
    farthest = float(np.hypot(*(xy.max(axis=0) - xy.min(axis=0))))
    return bool((np.asarray(link) >= farthest).all())


def _solve_routes(instance: Instance, objective: Objective, clock: _Clock, solver: str,
                  allow_drop: bool, dropped_upfront: list[int], stats: ExactStats) -> Result:
    n, m = instance.n, instance.m
    drop = allow_drop or bool(dropped_upfront)
    servable = [j for j in range(n) if j not in set(dropped_upfront)]
    incumbent = _incumbent(instance, objective, clock, drop, stats)
    incumbent_obj = math.inf
    classes = uav_classes(instance)
    datas = [class_data(instance, c) for c in classes]
    tables = [SubsetTable(d) if 0 < d.size <= SUBSET_DP_MAX_TASKS else None for d in datas]
    ngs = [NgRelaxation(d) if t is None and d.size else None
           for d, t in zip(datas, tables, strict=True)]
    stats.notes.extend(f"class {c[0] + 1}: {d.size} tasks, "
                       f"{'subset DP' if t is not None else 'ng-route pricing'}"
                       for c, d, t in zip(classes, datas, tables, strict=True))
    if objective == "makespan":
        slots = [Slot(k, (i,)) for k, c in enumerate(classes) for i in c]
    else:
        slots = [Slot(k, tuple(c)) for k, c in enumerate(classes)]
    drop_cost = drop_cost_s(instance)
    if incumbent is not None and stats.incumbent_s is not None:
        # In the master's units an unserved task costs drop_cost.
        unserved = n - sum(len(r) for r in incumbent)
        incumbent_obj = stats.incumbent_s + drop_cost * unserved
    lp = MasterLP(n, slots, m, objective, drop_cost)
    for s, slot in enumerate(slots):
        data = datas[slot.cls]
        for b in range(data.size):  # single-task routes, where the link allows them
            if data.out_ok[b]:
                _add(lp, s, data, [b])
    if incumbent is not None:
        for s, route in _incumbent_columns(incumbent, slots, datas):
            _add(lp, s, datas[slots[s].cls], route)

    lower = 0.0 if drop else trivial_bound_s(instance, objective, servable)
    converged = False
    last_exact_min: list[float] | None = None
    lp_value = math.inf
    try:
        while clock.left() > 0:
            lp_value, pi, mu, weights = lp.solve()
            stats.cg_iterations += 1
            added, exact_min = _price(lp, slots, datas, tables, ngs, pi, mu, weights, clock)
            if exact_min is not None:
                last_exact_min = exact_min
            if not added and exact_min is not None:
                converged = True
                break
    except LabelLimit as exc:
        stats.notes.append(f"pricing stopped: {exc}")
    stats.columns = len(lp.columns)
    if converged:
        lower = max(lower, lp_value)
        stats.lp_bound_s = lp_value
    elif last_exact_min is not None and math.isfinite(lp_value):
        # Lasdon: the LP optimum is at least the restricted LP plus each slot's most
        # negative reduced cost times its fleet size.
        lasdon = lp_value + sum(len(sl.uavs) * min(0.0, r) for sl, r in zip(slots, last_exact_min,
                                                                            strict=True))
        lower = max(lower, lasdon)
        stats.notes.append("column generation stopped before convergence (time limit)")

    columns = _merge(lp.columns, [])
    proven_columns = False
    if converged and not drop:
        # The integer master over the routes generated so far often beats OR-Tools (or
        # finds a plan where it found none); a better upper bound shrinks the gap, and
        # the enumeration with it.
        better = _restricted_ip(instance, objective, slots, datas, columns, incumbent, clock,
                                solver, stats)
        if better is not None and better[1] < incumbent_obj:
            incumbent, incumbent_obj = better
    if converged and math.isfinite(incumbent_obj):
        gap = incumbent_obj - lower
        if gap <= 1e-9 * max(1.0, abs(incumbent_obj)) and not drop:
            return _finish(instance, objective, incumbent, lower, True, clock, stats, drop_cost,
                           drop)
        for attempt in range(4):
            try:
                enumerated = _enumerate(lp, slots, datas, tables, ngs, gap, incumbent_obj,
                                        objective, clock)
                stats.enumerated = len(enumerated)
                columns = _merge(columns, enumerated)
                proven_columns = True
                break
            except LabelLimit as exc:
                if attempt == 3 or clock.left() <= 0 or "time limit" in str(exc):
                    stats.notes.append(f"enumeration stopped: {exc}; solving over the "
                                       "generated routes")
                    break
            # Too many routes within the gap: the cheapest ones (by reduced cost) often
            # hold a better plan, which shrinks the gap for the next try.
            best = _enumerate(lp, slots, datas, tables, ngs, gap, incumbent_obj, objective, clock,
                              limit=ENUMERATION_COLUMNS // (4 * len(slots)))
            columns = _merge(columns, best)
            better = _restricted_ip(instance, objective, slots, datas, columns, incumbent,
                                    clock, solver, stats)
            if better is None or better[1] >= incumbent_obj - 1e-9 * max(1.0, incumbent_obj):
                stats.notes.append("enumeration too large and no better plan among the "
                                   "cheapest routes; solving over the generated routes")
                break
            incumbent, incumbent_obj = better
            gap = incumbent_obj - lower
            if gap <= 1e-9 * max(1.0, abs(incumbent_obj)):
                return _finish(instance, objective, incumbent, lower, True, clock, stats,
                               drop_cost, drop)
    elif converged and lp.artificial_total() > 1e-7 and not allow_drop:
        stats.notes.append("the LP needs unserved tasks: no feasible plan may exist")

    columns, warm = _with_incumbent(columns, incumbent, slots, datas)
    if clock.left() <= 0:
        return _finish(instance, objective, incumbent, lower, False, clock, stats, drop_cost,
                       drop)
    plan_routes, ip_bound, ip_optimal = _solve_master_ip(
        instance, slots, columns, objective, warm, clock, solver, drop_cost if drop else None,
        stats)
    plan_routes = _better(instance, objective, drop, plan_routes, incumbent)
    if proven_columns and ip_bound is not None:
        lower = max(lower, ip_bound)
    return _finish(instance, objective, plan_routes, lower, proven_columns and ip_optimal, clock,
                   stats, drop_cost, drop)


def _better(instance: Instance, objective: Objective, drop: bool,
            *candidates: list[list[int]] | None) -> list[list[int]] | None:
    """The candidate plan the evaluator scores best among those that break nothing (an
    integer solve stopped early may return less than the plan it was started from)."""
    best, best_value = None, math.inf
    for routes in candidates:
        if routes is None:
            continue
        scored = evaluate(instance, Plan.from_indices(instance, routes), objective=objective,
                          allow_drop=drop)
        value = (scored.objective_s or 0.0) + 1e12 * len(scored.unserved)
        if scored.feasible and value < best_value:
            best, best_value = routes, value
    return best if best is not None else next((c for c in candidates if c is not None), None)


def _restricted_ip(instance: Instance, objective: Objective, slots: list[Slot],
                   datas: list[ClassData], columns: list[tuple[int, Route]],
                   incumbent: list[list[int]] | None, clock: _Clock, solver: str,
                   stats: ExactStats) -> tuple[list[list[int]], float] | None:
    """A quick integer solve over the generated routes; its plan, scored by the evaluator."""
    columns, warm = _with_incumbent(columns, incumbent, slots, datas)
    sub = _Clock(min(10.0, 0.2 * max(clock.left(), 0.0)))
    routes, _, _ = _solve_master_ip(instance, slots, columns, objective, warm, sub, solver,
                                    None, stats)
    if routes is None:
        return None
    scored = evaluate(instance, Plan.from_indices(instance, routes), objective=objective)
    if not scored.feasible or scored.objective_s is None:
        return None
    return routes, float(scored.objective_s)


def _with_incumbent(columns: list[tuple[int, Route]], incumbent: list[list[int]] | None,
                    slots: list[Slot], datas: list[ClassData]
                    ) -> tuple[list[tuple[int, Route]], set[tuple[int, int]] | None]:
    """The columns with the incumbent's routes among them, and the incumbent's
    (slot, mask) pairs for the warm start (None without an incumbent)."""
    if incumbent is None:
        return columns, None
    inc = [(s, _route(datas[slots[s].cls], s, r, slots))
           for s, r in _incumbent_columns(incumbent, slots, datas)]
    return _merge(columns, inc), {(s, r.mask) for s, r in inc}


def _route(data: ClassData, slot: int, local: list[int], slots: list[Slot]) -> Route:
    mask = 0
    for b in local:
        mask |= 1 << b
    return Route(slots[slot].cls, tuple(int(data.tasks[b]) for b in local),
                 route_cost_s(data, local), mask)


def _add(lp: MasterLP, slot: int, data: ClassData, local: list[int]) -> None:
    route = _route(data, slot, local, lp.slots)
    lp.add(slot, route, np.asarray(route.tasks))


def _incumbent_columns(routes: list[list[int]], slots: list[Slot],
                       datas: list[ClassData]) -> list[tuple[int, list[int]]]:
    """The incumbent's routes as (slot, local task indices)."""
    out = []
    slot_of = {i: s for s, sl in enumerate(slots) for i in sl.uavs}
    for i, route in enumerate(routes):
        if not route:
            continue
        s = slot_of[i]
        local_of = {int(t): b for b, t in enumerate(datas[slots[s].cls].tasks)}
        out.append((s, [local_of[j] for j in route]))
    return out


def _price(lp: MasterLP, slots: list[Slot], datas: list[ClassData],
           tables: list[SubsetTable | None], ngs: list[NgRelaxation | None], pi: np.ndarray,
           mu: np.ndarray, weights: np.ndarray, clock: _Clock
           ) -> tuple[int, list[float] | None]:
    """One pricing round, exact for every slot: the subset table where the class is
    small, else the ng-route relaxation (a valid lower bound; its routes may repeat
    tasks) plus a label-limited elementary labeling for usable routes.

    Returns the number of columns added and each slot's most negative reduced cost
    (0 if none), or None for the latter if time ran out.
    """
    added = 0
    minima: list[float] = []
    for s, slot in enumerate(slots):
        data, table, ng = datas[slot.cls], tables[slot.cls], ngs[slot.cls]
        duals, mu_s, w = pi[data.tasks], float(mu[s]), float(weights[s])
        if table is not None:
            found = table.routes_below(slot.cls, duals, mu_s, w, -1e-7, limit=PRICE_COLUMNS)
        elif ng is not None:
            found = ng.price(slot.cls, duals, mu_s, w, limit=PRICE_COLUMNS)
            found += label_routes(data, slot.cls, duals, mu_s, weight=w, keep_per_node=6,
                                  deadline=clock.deadline())[:PRICE_COLUMNS]
            found.sort(key=lambda item: item[0])
        else:
            found = []
        minima.append(found[0][0] if found else 0.0)
        for _, route in found:
            added += lp.add(s, route, np.asarray(route.tasks))
        if clock.left() <= 0:
            return added, None
    return added, minima


def _enumerate(lp: MasterLP, slots: list[Slot], datas: list[ClassData],
               tables: list[SubsetTable | None], ngs: list[NgRelaxation | None], gap: float,
               upper: float, objective: Objective, clock: _Clock, limit: int | None = None
               ) -> list[tuple[int, Route]]:
    """Every route whose reduced cost is at most ``gap`` at the final duals; with
    ``limit``, only the ``limit`` cheapest of each subset-table slot (no proof)."""
    _, pi, mu, weights = lp.solve()
    out: list[tuple[int, Route]] = []
    max_cost = upper if objective == "makespan" else math.inf
    threshold = gap + 1e-9 * max(1.0, upper)
    for s, slot in enumerate(slots):
        data, table = datas[slot.cls], tables[slot.cls]
        if table is not None:
            found = table.routes_below(slot.cls, pi[data.tasks], float(mu[s]), float(weights[s]),
                                       threshold, limit=limit, max_cost_s=max_cost + 1e-9)
            if limit is None and len(out) + len(found) > ENUMERATION_COLUMNS:
                raise LabelLimit(f"more than {ENUMERATION_COLUMNS} routes within the gap")
            out.extend((s, route) for _, route in found)
            continue
        if limit is not None:
            continue
        ng = ngs[slot.cls]
        bounds = (ng.completion_bounds(pi[data.tasks], float(mu[s]), float(weights[s]))
                  if ng is not None else None)
        found = label_routes(data, slot.cls, pi[data.tasks], float(mu[s]),
                             weight=float(weights[s]), threshold=threshold,
                             enumerate_all=True, max_cost_s=max_cost + 1e-9,
                             max_labels=ENUMERATION_LABELS, deadline=clock.deadline(),
                             ng=ng, bounds=bounds)
        out.extend((s, route) for _, route in found)
        if clock.left() <= 0:
            raise LabelLimit("time limit during the enumeration")
    return out


def _merge(a: list[tuple[int, Route]], b: list[tuple[int, Route]]) -> list[tuple[int, Route]]:
    """Union of the usable columns; for one (slot, task set), the cheapest route."""
    best: dict[tuple[int, int], tuple[int, Route]] = {}
    for s, r in [*a, *b]:
        if not r.usable:
            continue
        key = (s, r.mask)
        if key not in best or r.cost_s < best[key][1].cost_s:
            best[key] = (s, r)
    return list(best.values())


def _solve_master_ip(instance: Instance, slots: list[Slot], columns: list[tuple[int, Route]],
                     objective: Objective, warm: set[tuple[int, int]] | None, clock: _Clock,
                     solver: str, drop_cost: float | None, stats: ExactStats
                     ) -> tuple[list[list[int]] | None, float | None, bool]:
    """Solve the integer route master with Pyomo, warm-started from the incumbent's
    task sets ``warm`` (slot, mask); returns (routes, bound, optimal)."""
    model = build_route_master_model(instance.n, instance.m, slots, columns, objective,
                                     drop_cost)
    if warm is not None:
        served: set[int] = set()
        for r, (s, route) in enumerate(columns):
            on = (s, route.mask) in warm
            model.x[r].set_value(1 if on else 0)
            if on:
                served.update(route.tasks)
        for j in model.J:
            if not model.dropped[j].fixed:
                model.dropped[j].set_value(0 if j in served else 1)
        if objective == "makespan":
            model.z.set_value(max((c.cost_s for r, (_, c) in enumerate(columns)
                                   if model.x[r].value == 1), default=0.0))
        stats.warm_start = True
    bound, optimal = _run_pyomo(model, solver, clock.left(), warm=warm is not None)
    if bound is None and not any(v.value is not None and v.value > 0.5
                                 for v in model.x.values()):
        return None, None, False
    routes: list[list[int]] = [[] for _ in range(instance.m)]
    used = {s: 0 for s in range(len(slots))}
    for r, (s, route) in enumerate(columns):
        value = model.x[r].value
        if value is not None and value > 0.5:
            routes[slots[s].uavs[used[s]]] = list(route.tasks)
            used[s] += 1
    return routes, bound, optimal


def _run_pyomo(model: pyo.ConcreteModel, solver: str, time_left_s: float, warm: bool
               ) -> tuple[float | None, bool]:
    """Solve an integer Pyomo model; returns (proven bound, optimal)."""
    limit = max(1.0, time_left_s)
    if solver == "appsi_highs":
        from pyomo.contrib.appsi.base import TerminationCondition

        opt = exact_highs()
        opt.config.time_limit = limit
        opt.config.warmstart = warm
        res = opt.solve(model)
        if res.best_feasible_objective is not None:
            res.solution_loader.load_vars()
        optimal = res.termination_condition == TerminationCondition.optimal
        bound = res.best_objective_bound
        return (None if bound is None or not math.isfinite(bound) else float(bound)), optimal
    opt = pyo.SolverFactory(solver)
    if not opt.available(exception_flag=False):
        from mdcopt.errors import SolverError

        raise SolverError(f"Pyomo solver {solver!r} is not available")
    kwargs = {"warmstart": True} if warm and opt.warm_start_capable() else {}
    res = opt.solve(model, load_solutions=False, **kwargs)
    if len(res.solution) > 0:
        model.solutions.load_from(res)
    optimal = res.solver.termination_condition == pyo.TerminationCondition.optimal
    lb = res.problem.lower_bound
    return (float(lb) if lb is not None and math.isfinite(lb) else None), optimal


def _finish(instance: Instance, objective: Objective, routes: list[list[int]] | None,
            lower: float, proven: bool, clock: _Clock, stats: ExactStats, drop_cost: float,
            drop: bool) -> Result:
    """Score the best plan; attach the bound (in objective units); say what was proven."""
    if routes is None:
        empty = evaluate(instance, Plan.from_indices(instance, [[] for _ in instance.uavs]),
                         objective=objective, method="exact", allow_drop=drop,
                         runtime_s=clock.elapsed(), message="; ".join(stats.notes))
        result = with_status(empty, "no_solution", "no plan found in the time limit")
    else:
        plan = Plan.from_indices(instance, routes)
        scored = evaluate(instance, plan, objective=objective, allow_drop=drop)
        bound: float | None = lower
        if drop:
            # The master's bound counts drop_cost per unserved task. It converts to a bound
            # on the objective only once the number served is proven best.
            bound = lower - drop_cost * len(scored.unserved) if proven else None
        # Every bound here is proven, so optimality is a matter of the evaluator's
        # objective meeting it (within 1e-9).
        result = evaluate(instance, plan, objective=objective, method="exact", allow_drop=drop,
                          bound_s=bound, proven_optimal=bound is not None,
                          runtime_s=clock.elapsed(), message="; ".join(stats.notes))
    return replace(result, extra=stats.to_dict())
