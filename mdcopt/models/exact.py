"""The exact solver: proven optima, or a plan with a proven bound and its gap.

:func:`solve_exact` checks the options, then runs the models in turn in one
:class:`mdcopt.models.context.SolveContext`, which holds the best plan and the best
bound any of them reached (``paper/exact.md`` has the method):

1. cheap infeasibility reasons (a task no UAV covers, a deadline no UAV meets flying
   straight there, a battery too small for every covering UAV's round trip);
2. a single UAV without deadlines or link limits: the TSP cutting-plane loop
   (:mod:`mdcopt.models.tsp`);
3. otherwise OR-Tools' plan for a small share of the time, and PyVRP's (for the mean
   where the limit leaves time for it; for the makespan by descending caps, in half of
   the share); then for ``makespan``, cap covers
   (:mod:`mdcopt.models.routes.cap_cover`: the route LP at caps below that plan,
   proven by a dual certificate); for ``avg`` where the deadlines bind, the timed
   route bound (:mod:`mdcopt.models.routes.time_bound`: the route LP with the
   deadlines in its pricing, reduced-cost fixing of legs for the arc model, and an
   enumeration that may prove the best plan optimal); then the *portfolio*: the
   route model (:mod:`mdcopt.models.routes`) where every UAV class can serve at most
   20 tasks, else the arc model (:mod:`mdcopt.models.arcs`); if the first ends without
   a proof and time is left, the other; then the compact model with what is left, so
   that an unproven solve uses its whole time limit.

Every figure of the result comes from the evaluator; ``bound_s`` is the best proven
bound, and the status is ``optimal`` only where the evaluator agrees with it to 1e-9.
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from typing import TextIO

import numpy as np

from mdcopt.errors import OptionError
from mdcopt.feasibility import alone_checks, infeasibility_reason, trivial_bound_s
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeUp
from mdcopt.models.classes import uav_classes
from mdcopt.models.context import Outcome, SolveContext
from mdcopt.models.highs import HIGHS
from mdcopt.models.routes.subset_table import SUBSET_DP_MAX_TASKS
from mdcopt.result import OBJECTIVES, Objective, Result

MODELS = ("auto", "routes", "arcs", "compact")
"""Formulations ``solve_exact`` takes (``model=``; ``--model`` in the CLI)."""

HIGHS_ONLY = {"arcs": "the arc model", "tsp": "the TSP loop"}
"""Paths that re-solve one persistent HiGHS model and read its callbacks."""


def solve_exact(instance: Instance, objective: Objective = "avg", time_limit_s: float = 60.0,
                solver: str = HIGHS, allow_drop: bool = False, model: str = "auto",
                verbose: bool | TextIO = False) -> Result:
    """Solve the paper's problem (15) exactly, within ``time_limit_s``.

    Parameters
    ----------
    instance, objective
        The problem and ``"avg"`` (eq. 15) or ``"makespan"``.
    time_limit_s
        Wall-clock limit for the whole solve. An unproven solve uses all of it and
        returns its best plan with the best bound it proved (status ``feasible``), or
        ``no_solution``. Ctrl-C ends the solve the same way, with message
        "interrupted".
    solver
        Pyomo solver for the integer models (``appsi_highs`` by default; ``gurobi``,
        ``cplex``, ``scip``, ``cbc`` where installed). The arc model and the TSP loop
        run on HiGHS only: ``model="arcs"`` with another solver is refused, and
        ``"auto"`` then uses the route and compact models.
    allow_drop
        Serve as many tasks as possible first, then minimise the objective.
    model
        ``"auto"`` (see the module docstring), ``"routes"``, ``"arcs"`` or
        ``"compact"`` (the teaching model); the latter three run that model alone.
    verbose
        Print one line per event (a plan, a bound) to stderr, or to this stream.

    Returns
    -------
    Result
        Scored by the evaluator, with ``bound_s``, ``gap`` and ``trace``; status
        ``optimal`` only when proven, ``infeasible`` only when proven.

    Raises
    ------
    OptionError
        For an unknown objective, model or solver, a limit that is not a positive
        number, or a combination no model can honour.
    """
    _check_options(objective, time_limit_s, solver, model, allow_drop)
    if instance.has_collection:
        from mdcopt.models.close_enough import solve_close_enough

        return solve_close_enough(instance, objective, time_limit_s, solver, allow_drop, model,
                                  verbose)
    ctx = SolveContext.create(instance, objective, time_limit_s, solver=solver,
                              allow_drop=allow_drop, verbose=verbose)
    with ctx.budget.catch_sigint():
        ctx.event("start")
        outcome, used = solve_models(ctx, model)
    return ctx.result(outcome, used)


def _check_options(objective: str, time_limit_s: float, solver: str, model: str,
                   allow_drop: bool) -> None:
    if objective not in OBJECTIVES:
        raise OptionError(f"must be one of {', '.join(OBJECTIVES)}, got {objective!r}",
                          "objective")
    if model not in MODELS:
        raise OptionError(f"must be one of {', '.join(MODELS)}, got {model!r}", "model")
    if isinstance(time_limit_s, bool) or not isinstance(time_limit_s, int | float) \
            or not time_limit_s > 0:
        raise OptionError(f"must be a number > 0, got {time_limit_s!r}", "time_limit_s")
    if model == "arcs" and allow_drop:
        raise OptionError("the arc model serves every task; drop tasks with model "
                          "'auto', 'routes' or 'compact'", "allow_drop")
    from mdcopt.models.mip import check_solver

    check_solver(solver)
    if solver != HIGHS and model in HIGHS_ONLY:
        raise OptionError(f"{HIGHS_ONLY[model]} runs on HiGHS only (it re-solves one "
                          f"persistent model); use model 'routes' or 'compact' with "
                          f"{solver!r}", "solver")


def solve_models(ctx: SolveContext, model: str) -> tuple[Outcome, str]:
    """Run the models; returns the last outcome and the models that ran."""
    instance = ctx.instance
    reason = infeasibility_reason(instance, ctx.shortened)
    if reason is not None:
        if not ctx.allow_drop:
            return Outcome(closed=True, infeasible=reason[0]), "checks"
        ctx.note(f"dropped (cannot be served): {reason[0]}")
    if instance.n == 0 or (reason is not None and len(reason[1]) == instance.n):
        ctx.offer([[] for _ in instance.uavs], "no task to serve")
        return Outcome(closed=True), "checks"
    ctx.raise_bound(trivial_bound_s(instance, ctx.objective, list(range(instance.n)),
                                    ctx.shortened), "the farthest task")
    portfolio = _portfolio(ctx, model)
    if portfolio != ["tsp"]:
        _incumbent(ctx)
        _route_bounds(ctx)
    outcome, used = Outcome(), []
    for name in portfolio:
        if ctx.budget.expired or ctx.gap_closed:
            break
        used.append(name)
        try:
            outcome = RUNNERS[name](ctx)
        except TimeUp:
            outcome = Outcome()
        except RuntimeError as exc:  # a solver status no loop expects: try the next model
            ctx.note(f"{name}: {exc}")
            outcome = Outcome()
        if outcome.closed:
            break
    if ctx.gap_closed:
        outcome = Outcome(closed=True)
    return outcome, "+".join(used) or portfolio[0]


def _portfolio(ctx: SolveContext, model: str) -> list[str]:
    """The models to run, in order."""
    if model != "auto":
        return [model]
    highs = ctx.solver == HIGHS
    # On shortened legs only the route and arc models apply (their leg data is shortened;
    # the TSP loop and the compact model work on the positions themselves).
    if highs and not ctx.allow_drop and not ctx.shortened and _is_tsp(ctx):
        return ["tsp"]
    if ctx.allow_drop or not highs:
        return ["routes"] if ctx.shortened else ["routes", "compact"]
    first, second = ("arcs", "routes") if _large_classes(ctx.instance) else ("routes", "arcs")
    return [first, second] if ctx.shortened else [first, second, "compact"]


def _is_tsp(ctx: SolveContext) -> bool:
    from mdcopt.models.tsp import is_plain_tsp

    return is_plain_tsp(ctx.instance)


def _large_classes(instance: Instance) -> bool:
    """Whether some UAV class can serve more tasks than the subset DP takes: there the
    route model's pricing is slow and its LP bound weak, and the arc model is better."""
    leaders = np.array([c[0] for c in uav_classes(instance)])
    # class_data serves exactly the tasks each class's first UAV could serve alone.
    return bool((alone_checks(instance, uavs=leaders).servable.sum(axis=1)
                 > SUBSET_DP_MAX_TASKS).any())


MAKESPAN_CAPS_SHARE = 0.5
"""Share of the makespan's plan time (:func:`mdcopt.models.routing.incumbent_budget_s`)
that PyVRP's descending caps get after OR-Tools (:func:`_incumbent`). Measured (n = 50,
seed 0, the nine cells, 60 s, ``benchmarks/incumbents.py --objective makespan``): see
``paper/exact.md``, section 5."""


def _incumbent(ctx: SolveContext) -> None:
    """Plans for a small share of the time: OR-Tools' from SC-MDC-TA-strict's plan and
    from its own first solution (:func:`mdcopt.models.routing.ortools_searches`); then,
    without drops, PyVRP's: for the mean where the limit leaves time for it, from
    SC-MDC-TA-strict's plan (:func:`mdcopt.models.pyvrp_search.pyvrp_budget_s`); for
    the makespan by descending caps from the best plan, in
    :data:`MAKESPAN_CAPS_SHARE` of the share (:func:`pyvrp_makespan_routes`). Neither
    code's plan is the better one everywhere (``paper/exact.md``, section 5). Each
    search with no task droppable also stops at a count of solutions or iterations for
    its share, so that where the count comes first the plans are the same on every run
    (the droppable search stays timed: :func:`mdcopt.models.routing.ortools_searches`)."""
    from mdcopt.models.pyvrp_search import pyvrp_budget_s, pyvrp_makespan_routes, pyvrp_routes
    from mdcopt.models.routing import heuristic_start, incumbent_budget_s, ortools_searches

    n, limit_s = ctx.instance.n, ctx.budget.limit_s
    share_s = incumbent_budget_s(n, limit_s, ctx.objective)
    caps = ctx.objective == "makespan" and not ctx.allow_drop
    ortools_s = share_s * (1.0 - MAKESPAN_CAPS_SHARE) if caps else share_s
    start = heuristic_start(ctx.instance)
    ctx.offer(start, "SC-MDC-TA-strict")
    for name, routes in ortools_searches(ctx.instance, ctx.objective,
                                         ctx.budget.share(ortools_s), start,
                                         ctx.allow_drop, counted=True):
        ctx.offer(routes, f"OR-Tools from {name}")
    if caps:
        ctx.offer(pyvrp_makespan_routes(ctx.instance, ctx.budget.share(share_s - ortools_s),
                                        ctx.routes, counted=True),
                  "PyVRP by descending caps")
    if ctx.objective == "avg" and not ctx.allow_drop:
        pyvrp_s = pyvrp_budget_s(n, limit_s)
        if pyvrp_s > 0.0:
            ctx.offer(pyvrp_routes(ctx.instance, ctx.budget.share(pyvrp_s), start,
                                   counted=True), "PyVRP")
    if not ctx.shortened and ctx.routes is not None:  # a relaxed value is not a plan's
        ctx.stats["incumbent_s"] = ctx.value_s


def _route_bounds(ctx: SolveContext) -> None:
    """Bounds from route LPs over grid walks: for ``makespan``, the cap covers
    (:mod:`mdcopt.models.routes.cap_cover`), then the caps above them settled by
    enumeration (:mod:`mdcopt.models.routes.cap_enumeration`); for ``avg`` where the
    deadlines bind, the timed route bound (:mod:`mdcopt.models.routes.time_bound`)."""
    from mdcopt.models.routes.cap_cover import route_cap_probes
    from mdcopt.models.routes.cap_enumeration import route_cap_enumeration
    from mdcopt.models.routes.time_bound import route_time_bound

    with contextlib.suppress(TimeUp):
        route_cap_probes(ctx)
        route_cap_enumeration(ctx)
        route_time_bound(ctx)


def _run_routes(ctx: SolveContext) -> Outcome:
    from mdcopt.models.routes import solve_routes

    return solve_routes(ctx, drop=ctx.allow_drop)


def _run_arcs(ctx: SolveContext) -> Outcome:
    from mdcopt.models.arcs import solve_arcs

    return solve_arcs(ctx)


def _run_compact(ctx: SolveContext) -> Outcome:
    from mdcopt.models.compact import solve_compact

    return solve_compact(ctx)


def _run_tsp(ctx: SolveContext) -> Outcome:
    from mdcopt.models.tsp import solve_tsp_model

    return solve_tsp_model(ctx)


RUNNERS: dict[str, Callable[[SolveContext], Outcome]] = {
    "routes": _run_routes, "arcs": _run_arcs, "compact": _run_compact, "tsp": _run_tsp}
