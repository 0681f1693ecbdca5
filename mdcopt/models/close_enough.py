"""The exact solver with collection radii: a proven bound and refined plans.

* **Lower bound.** Every leg between hover points p_a, p_b is at least
  max(0, d_ab - r_a - r_b) long (r = 0 at a depot). The route and arc models run on
  those shortened legs (``SolveContext.shortened``, :func:`mdcopt.models.classes.class_data`),
  with deadlines and battery checked on them: every real plan's image is feasible
  there at no more cost, so their optimum (or proven bound) bounds the close-enough
  optimum. If the shortened problem has no plan, neither has the real one.
* **Upper bound.** The plans the shortened solve found (its optimum, OR-Tools' plan) and
  the optimum with hover points above the tasks (a third of the time left), each with
  its hover points refined by the SOCP of :mod:`mdcopt.hover`; then, while
  that improves and time remains, the routing is solved again with the refined points
  as fixed task positions, and its routes refined again.
* **Status.** ``optimal`` only when the bound meets the refined objective (1e-9); else
  ``feasible`` with the gap. The time limit covers both phases: the shortened solve
  gets 60 % of it.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TextIO

import numpy as np

from mdcopt.errors import OptionError
from mdcopt.evaluator import evaluate, no_plan_result
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeBudget
from mdcopt.models.context import SolveContext
from mdcopt.plan import Plan
from mdcopt.result import Objective, Result

BOUND_SHARE = 0.6
"""The share of the time limit the shortened solve (the bound) gets."""


def solve_close_enough(instance: Instance, objective: Objective, time_limit_s: float,
                       solver: str, allow_drop: bool, model: str,
                       verbose: bool | TextIO) -> Result:
    """See the module docstring; options as :func:`mdcopt.models.exact.solve_exact`."""
    from mdcopt.models.exact import solve_models

    if model == "compact":
        raise OptionError("the compact model has no hover points; with a collection radius "
                          "use model 'auto', 'routes' or 'arcs'", "model")
    overall = TimeBudget(time_limit_s)
    ctx = SolveContext.create(instance, objective, time_limit_s, solver=solver,
                              allow_drop=allow_drop, verbose=verbose, shortened=True)
    ctx.budget = overall.share(BOUND_SHARE * time_limit_s)
    with overall.catch_sigint():
        ctx.event("start (shortened legs)")
        outcome, used = solve_models(ctx, model)
        bound = _bound(ctx, outcome.closed)
        if outcome.closed and ctx.routes is None:
            why = outcome.infeasible or "no plan exists"
            return no_plan_result(instance, objective=objective, method="exact",
                                  status="infeasible", allow_drop=allow_drop,
                                  runtime_s=overall.elapsed_s(),
                                  message=f"infeasible: {why} (on the shortened legs, so for "
                                          "any hover points)")
        candidates = [*ctx.candidates, *_centre_optimum(instance, objective, allow_drop,
                                                        overall)]
        best = _best_refined(instance, objective, allow_drop, candidates)
        if best is None:
            best = _toward_depots(instance, objective, allow_drop, overall)
        best = _alternate(instance, objective, allow_drop, best, overall)
    return _result(instance, objective, allow_drop, best, bound, overall, ctx, used)


def _centre_optimum(instance: Instance, objective: Objective, allow_drop: bool,
                    overall: TimeBudget) -> list[list[list[int]]]:
    """The routes of the problem with hover points above the tasks (radius 0), solved
    with a third of the time left: one more plan to refine."""
    from mdcopt.models.exact import solve_exact

    if overall.left_s() <= 1.0:
        return []
    centre = dataclasses.replace(instance, collection_radius_m=0.0, tasks=tuple(
        dataclasses.replace(t, collection_radius_m=None) for t in instance.tasks))
    result = _nested(solve_exact(centre, objective, time_limit_s=overall.left_s() / 3,
                                 allow_drop=allow_drop), overall)
    if not result.feasible:
        return []
    return [[[instance.task_index[t] for t in result.routes[u.id]] for u in instance.uavs]]


def _nested(result: Result, overall: TimeBudget) -> Result:
    """A nested exact solve caught the Ctrl-C meant for the whole solve: pass it on."""
    if result.extra.get("exact", {}).get("interrupted"):
        overall.interrupt()
    return result


def _bound(ctx: SolveContext, closed: bool) -> float | None:
    if ctx.allow_drop:
        return None
    if closed and ctx.routes is not None:
        return ctx.value_s
    return ctx.bound_s if math.isfinite(ctx.bound_s) else None


def _refined(instance: Instance, objective: Objective, allow_drop: bool,
             routes: list[list[int]]) -> Result:
    from mdcopt.hover import refine

    plan = Plan.from_indices(instance, routes)
    return refine(instance, plan, objective, method="exact") if not allow_drop else \
        evaluate(instance, plan, objective=objective, method="exact", allow_drop=True)


def _better(a: Result | None, b: Result) -> bool:
    """Whether ``b`` is a better plan than ``a`` (breaks nothing, serves more, faster)."""
    if not b.feasible or b.objective_s is None:
        return False
    if a is None:
        return True
    return (len(b.unserved), b.objective_s) < (len(a.unserved), a.objective_s or math.inf)


def _best_refined(instance: Instance, objective: Objective, allow_drop: bool,
                  candidates: list[list[list[int]]]) -> Result | None:
    best = None
    for routes in candidates[-4:]:  # the centre optimum and the shortened solve's best
        result = _refined(instance, objective, allow_drop, routes)
        if _better(best, result):
            best = result
    return best


def _alternate(instance: Instance, objective: Objective, allow_drop: bool,
               best: Result | None, overall: TimeBudget) -> Result | None:
    """Re-route with the refined points as fixed positions, refine again, while it
    improves and time remains."""
    from mdcopt.models.exact import solve_exact

    while best is not None and best.hover_points and overall.left_s() > 1.0:
        rerouted = _nested(solve_exact(_moved(instance, best), objective,
                                       time_limit_s=max(0.5, overall.left_s() / 2),
                                       allow_drop=allow_drop), overall)
        candidate = _rerouted(instance, objective, allow_drop, rerouted.routes)
        if candidate is None or not _improves(best, candidate):
            break
        best = candidate
    return _local_search(instance, objective, allow_drop, best, overall)


def _rerouted(instance: Instance, objective: Objective, allow_drop: bool,
              routes: dict[str, list[str]] | None) -> Result | None:
    if not routes:
        return None
    indices = [[instance.task_index[t] for t in routes.get(u.id, [])] for u in instance.uavs]
    return _refined(instance, objective, allow_drop, indices)


def _improves(best: Result, candidate: Result) -> bool:
    return _better(best, candidate) and (candidate.objective_s or 0.0) < (
        best.objective_s or 0.0) * (1 - 1e-9)


def _local_search(instance: Instance, objective: Objective, allow_drop: bool,
                  best: Result | None, overall: TimeBudget) -> Result | None:
    """The rest of the time: OR-Tools from the best routes, with the refined points as
    fixed positions, each plan refined again (the bound cannot move any more; the plan
    can)."""
    from mdcopt.models.routing import ortools_routes

    while best is not None and overall.left_s() > 0.5:
        moved = _moved(instance, best)
        start = [[instance.task_index[t] for t in best.routes.get(u.id, [])]
                 for u in instance.uavs]
        found = ortools_routes(moved, objective, allow_drop=allow_drop, initial=start,
                               budget=overall.share(min(10.0, overall.left_s())))
        if found is None:
            break
        candidate = _refined(instance, objective, allow_drop, found)
        if _improves(best, candidate):
            best = candidate
    return best


def _toward_depots(instance: Instance, objective: Objective, allow_drop: bool,
                   overall: TimeBudget) -> Result | None:
    """A first plan where the shortened solve's plans, refined, break a limit: the
    routing with each task moved by its radius toward its nearest depot, refined."""
    from mdcopt.models.exact import solve_exact

    if overall.left_s() <= 0.5:
        return None
    xy, depots, r = instance.task_xy, instance.depot_xy, instance.collection_m
    tasks = []
    for j, t in enumerate(instance.tasks):
        gap = depots - xy[j]
        dist = np.hypot(gap[:, 0], gap[:, 1])
        k = int(np.argmin(dist))
        step = min(r[j], float(dist[k])) / max(float(dist[k]), 1e-300)
        x, y = xy[j] + step * gap[k]
        tasks.append(dataclasses.replace(t, x=float(x), y=float(y), collection_radius_m=None))
    moved = dataclasses.replace(instance, tasks=tuple(tasks), collection_radius_m=0.0)
    rerouted = _nested(solve_exact(moved, objective,
                                   time_limit_s=max(0.5, overall.left_s() / 2),
                                   allow_drop=allow_drop), overall)
    candidate = _rerouted(instance, objective, allow_drop, rerouted.routes
                          if rerouted.feasible else None)
    return candidate if candidate is not None and candidate.feasible else None


def _moved(instance: Instance, result: Result) -> Instance:
    """The instance with each task at its hover point and no collection radius."""
    tasks = tuple(dataclasses.replace(t, x=result.hover_points.get(t.id, (t.x, t.y))[0],
                                      y=result.hover_points.get(t.id, (t.x, t.y))[1],
                                      collection_radius_m=None)
                  for t in instance.tasks)
    return dataclasses.replace(instance, tasks=tasks, collection_radius_m=0.0)


def _result(instance: Instance, objective: Objective, allow_drop: bool, best: Result | None,
            bound: float | None, overall: TimeBudget, ctx: SolveContext, used: str) -> Result:
    runtime = overall.elapsed_s()
    stopped = "interrupted" if overall.interrupted else "time limit" if overall.expired else ""
    note = (f"hover points within the collection radii; bound from the {used} model(s) on "
            "legs shortened by the radii")
    if best is None:  # no_solution only when the limit stopped the search
        return no_plan_result(instance, objective=objective, method="exact",
                              status="no_solution" if stopped else "error",
                              allow_drop=allow_drop, runtime_s=runtime,
                              message=f"no plan found ({stopped or 'search ended'}); {note}")
    plan = Plan.from_routes(instance, best.routes, best.hover_points)
    result = evaluate(instance, plan, objective=objective, method="exact",
                      allow_drop=allow_drop, bound_s=bound, proven_optimal=bound is not None,
                      runtime_s=runtime)
    head = ("proven optimal" if result.status == "optimal" else
            "interrupted" if overall.interrupted else f"stopped: {stopped or 'search ended'}")
    # The shortened solve's trace holds its proven bounds (its plans' values are the
    # relaxation's and were never shown); the refined plan closes it.
    ctx.progress.event(runtime, "end", result.objective_s, result.bound_s)
    extra = {"exact": {"model": used, "shortened_legs": True,
                       "interrupted": overall.interrupted, **ctx.stats},
             "trace": ctx.progress.trace}
    return dataclasses.replace(result, message=f"{head}; {note}", extra=extra)


__all__ = ["solve_close_enough"]
