"""Cap enumeration: the makespan's caps between bound and plan, settled by enumeration.

Where the cap covers' LP covers a cap T (:mod:`mdcopt.models.routes.cap_cover`), what
is left is its integrality gap. Here the covering LP gets a cost per walk,
``ALPHA + BETA t / V`` (t its time, V the best plan's makespan when the climb starts):
mostly the number of routes, a little of their time. A plan within T has at most
``|c|`` routes of class c, each within T, so it costs at most
``C(T) = m (ALPHA + BETA T / V)``. For the LP's duals (pi, mu <= 0) and rho_c, the least
reduced cost of class c's walks within T on the grid (a relaxation of its routes),
``LB = sum pi + sum_c |c| (mu_c + min(0, rho_c))`` is at most every such plan's cost
(Lasdon's bound, as in :mod:`mdcopt.models.routes.walk_lp`). So

* ``LB > C(T)``: no plan is within T;
* otherwise every route of a plan within T has a reduced cost of at most
  ``C(T) - LB + min(0, rho_c)`` (the others' reduced costs are at least min(0, rho)),
  and so has the cheapest route of its task set (no longer, so no more reduced cost,
  and still within T). The labeling enumerates them all, pruned by the grid's
  completion bounds (as :mod:`mdcopt.models.routes.time_bound` does for the mean).
  The makespan master over them finds the best plan within T, or proves that there
  is none: either the optimum (its plan goes to the evaluator) or a bound of T.

The room ``C(T) - LB`` grows with T, and the routes within it steeply, so the caps
climb from the bound: a share of the gap at a time, doubling while each is settled,
halving the step where the enumeration stops at its limits (``paper/exact.md``,
section 4).
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from mdcopt.models.budget import TimeBudget, TimeUp
from mdcopt.models.classes import class_data, route_cost_s, uav_classes
from mdcopt.models.context import SolveContext
from mdcopt.models.routes.cap_cover import GRID_STAGES, CapCover, cover_of
from mdcopt.models.routes.cap_walks import CapWalks
from mdcopt.models.routes.driver import ENUMERATION_COLUMNS
from mdcopt.models.routes.labeling import LabelLimit, PricingQuery, Route
from mdcopt.models.routes.master import ENUMERATED_MASTER_RULES_OFF, Slot, solve_master
from mdcopt.models.routes.pricer import ENUMERATION_LABELS
from mdcopt.models.routes.walk_lp import RouteCounts, WalkLP, dual_bound, plan_of_columns

GRID = (GRID_STAGES[-1][0], 8)
"""(grid steps over the best plan's makespan, ng neighbourhood size): the cap covers'
fine stage's steps (fewer under the memory cap), with neighbourhoods of 8, not the
covers' 6: their stronger LP leaves less room at a cap, and so fewer routes to
enumerate (seed 0, 600 s: clustered 0.70 % against 1.39 % with 6; ``paper/exact.md``,
section 4)."""

ALPHA = 1.0
"""A walk's cost per route."""

BETA = 1e-3
"""A walk's cost per time, in the best plan's makespans: small, so the LP counts
routes, but positive, so each task set's enumerated route is its shortest."""

TIME_SHARE = 0.8
"""Share of the time left the climb may take (the arc model gets the rest)."""

FIRST_SHARE = 1.0 / 8.0
"""Share of the gap the first cap lies above the bound."""

MAX_STOPS = 2
"""Times the enumeration may stop at its limits before the climb ends."""

ENUMERATION_TIME_SHARE = 0.5
"""Share of the climb's time left that one cap's enumeration may take."""

MASTER_TIME_SHARE = 0.7
"""Share of the climb's time left that one cap's master may take."""

WALKS_PER_ROUND = 30
"""New columns per class and round of column generation."""

MAX_ROUNDS = 300
"""Rounds of column generation of one cap, at most."""

TOL = 1e-7
"""Relative slack on the LP's certificate and the enumeration's threshold: far above
the float noise of the DP's sums."""

Settled = Literal["proven", "above", "enumeration stopped", "master stopped"]


def route_cap_enumeration(ctx: SolveContext) -> bool:
    """Climb the makespan's caps from the bound (see the module) within
    :data:`TIME_SHARE` of the time left; returns whether it proved the best plan
    optimal."""
    if ctx.objective != "makespan" or ctx.routes is None or ctx.allow_drop \
            or ctx.gap_closed:
        return False
    classes = uav_classes(ctx.instance)
    datas = [class_data(ctx.instance, c, ctx.shortened) for c in classes]
    cover = cover_of(ctx, classes, datas, *GRID)
    if cover is None:
        ctx.note("cap enumeration: a leg too short for a grid within memory")
        return False
    budget = ctx.budget.share(TIME_SHARE * ctx.budget.left_s())
    with contextlib.suppress(TimeUp):
        return _climb(ctx, cover, budget)
    return False


def _climb(ctx: SolveContext, cover: CapCover, budget: TimeBudget) -> bool:
    """The caps in turn: doubling the share of the gap after each settled cap, halving
    it after a stop, until a cap proves the best plan optimal."""
    lp = CountLP.create(ctx, cover, budget)
    share, stops = FIRST_SHARE, 0
    while stops <= MAX_STOPS and not ctx.gap_closed:
        low = max(ctx.bound_s, 0.0)
        cap_s = low + share * (ctx.value_s - low)
        settled = settle_cap(ctx, cover, lp, cap_s, budget)
        if settled == "proven":
            return True
        if settled == "master stopped":
            return False
        if settled == "above":
            share = min(1.0, 2.0 * share)
        else:
            stops += 1
            share /= 2.0
            lp = CountLP.create(ctx, cover, budget)  # its walks may be above the cap now
    return False


@dataclass
class CountLP:
    """The covering LP with a walk's cost ``ALPHA + BETA t / V`` (see the module)."""

    lp: WalkLP
    cover: CapCover
    per_s: float  # BETA / V

    @classmethod
    def create(cls, ctx: SolveContext, cover: CapCover, budget: TimeBudget) -> CountLP:
        """An LP with no walks yet (a task left out costs more than any route)."""
        sizes = [len(c) for c in cover.classes]
        return cls(WalkLP(ctx.instance.n, sizes, 10.0 * (ALPHA + BETA), budget), cover,
                   BETA / ctx.value_s)

    def cost_cap(self, cap_s: float) -> float:
        """The most a plan within ``cap_s`` costs: C(T)."""
        return sum(len(c) for c in self.cover.classes) * (ALPHA + self.per_s * cap_s)

    def add(self, c: int, walk: list[int]) -> bool:
        """A walk of class c (local tasks); False if known."""
        data = self.cover.datas[c]
        return self.lp.add(c, data.tasks[walk], ALPHA + self.per_s * route_cost_s(data, walk))

    def price(self, walks: list[tuple[int, CapWalks]], budget: TimeBudget) -> Priced:
        """Column generation over the walks within one cap until none is new (or
        :data:`MAX_ROUNDS`); the best bound with its duals."""
        datas, sizes = self.cover.datas, [len(c) for c in self.cover.classes]
        counts = RouteCounts.free(sizes)
        for c, w in walks:
            for first in np.flatnonzero(w.starts).tolist():
                self.add(c, [first])
        best: Priced | None = None
        for _ in range(MAX_ROUNDS):
            _, pi, mu = self.lp.solve()
            least = [np.inf] * len(sizes)
            added = 0
            for c, w in walks:
                reduced = w.least(pi[datas[c].tasks], float(mu[c]) - ALPHA, budget,
                                  self.per_s)
                least[c] = float(reduced.min())
                added += sum(self.add(c, walk)
                             for walk in w.walks(reduced, WALKS_PER_ROUND, below=-1e-9))
            bound = dual_bound(pi, mu, counts, least)
            if best is None or bound > best.bound:
                best = Priced(bound, pi, mu, least)
            if not added:
                break
        assert best is not None
        return best


@dataclass(frozen=True)
class Priced:
    """The count LP's best bound at one cap, with its duals and each class's least
    reduced cost."""

    bound: float
    pi: NDArray[np.float64]
    mu: NDArray[np.float64]
    least: list[float]


def settle_cap(ctx: SolveContext, cover: CapCover, lp: CountLP, cap_s: float,
               budget: TimeBudget) -> Settled:
    """Whether a plan is within ``cap_s`` (see the module).

    Returns
    -------
    str
        ``"proven"`` (the best plan within it is optimal, and is the best plan now),
        ``"above"`` (no plan is within it: the bound is raised to it),
        ``"enumeration stopped"`` (at its label, route or time limit) or
        ``"master stopped"`` (at its time share; its bound, capped at ``cap_s``, is
        raised).
    """
    walks = [(c, CapWalks(d, ng, cap_s, cover.step_s))
             for c, (d, ng) in enumerate(zip(cover.datas, cover.ngs, strict=True))
             if ng is not None]
    priced = lp.price(walks, budget)
    most = lp.cost_cap(cap_s)
    if priced.bound > most + TOL * most:
        ctx.raise_bound(cap_s, "cap enumeration LP")
        return "above"
    columns = _enumerate(ctx, cover, lp, walks, priced, cap_s, most, budget)
    if columns is None:
        return "enumeration stopped"
    settled = _master(ctx, cover, columns, cap_s, budget)
    ctx.note(f"cap enumeration at {cap_s:.6f}: {len(columns)} routes, {settled}")
    return settled


def _enumerate(ctx: SolveContext, cover: CapCover, lp: CountLP,
               walks: list[tuple[int, CapWalks]], priced: Priced, cap_s: float,
               most: float, budget: TimeBudget) -> list[tuple[int, Route]] | None:
    """Every class's routes within ``cap_s`` whose reduced cost leaves room for a plan
    within it, over the legs the room does not bar (None: it stopped at a limit)."""
    share = budget.share(ENUMERATION_TIME_SHARE * budget.left_s())
    columns: list[tuple[int, Route]] = []
    try:
        for c, w in walks:
            data = cover.datas[c]
            duals, mu = priced.pi[data.tasks], float(priced.mu[c]) - ALPHA
            threshold = most - priced.bound + min(0.0, priced.least[c]) + TOL * most
            ahead = w.ahead(duals, mu, lp.per_s, share)
            through = w.leg_least(duals, mu, lp.per_s, ahead, share)
            query = PricingQuery(duals, mu, lp.per_s, threshold=threshold, max_cost_s=cap_s)
            columns.extend((c, route) for route in w.enumerate(
                c, query, ahead, through, share, ENUMERATION_LABELS))
            if len(columns) > ENUMERATION_COLUMNS:
                raise LabelLimit(f"more than {ENUMERATION_COLUMNS} routes")
    except (LabelLimit, TimeUp) as exc:
        if ctx.budget.expired:
            raise
        ctx.note(f"cap enumeration at {cap_s:.6f} stopped: {exc}")
        return None
    return columns


def _master(ctx: SolveContext, cover: CapCover, columns: list[tuple[int, Route]],
            cap_s: float, budget: TimeBudget) -> Settled:
    """The makespan master over the enumerated routes: every plan within ``cap_s``
    flies only them."""
    n, m = ctx.instance.n, ctx.instance.m
    slots = [Slot(c, tuple(uavs)) for c, uavs in enumerate(cover.classes)]
    share = budget.share(MASTER_TIME_SHARE * budget.left_s())
    solution = solve_master(n, m, slots, columns, "makespan", None, None, ctx.solver, share,
                            presolve_rules_off=ENUMERATED_MASTER_RULES_OFF)
    if solution.status.infeasible:
        ctx.raise_bound(cap_s, "cap enumeration")
        return "above"
    if solution.chosen is not None:
        ctx.offer(plan_of_columns(cover.classes, m, columns, solution.chosen),
                  "cap enumeration")
    if solution.status.optimal and solution.chosen is not None \
            and ctx.value_s <= cap_s * (1.0 + TOL):
        ctx.raise_bound(ctx.value_s, "cap enumeration")
        return "proven"
    if solution.status.bound is not None:
        ctx.raise_bound(min(solution.status.bound, cap_s), "cap enumeration master")
    return "master stopped"
