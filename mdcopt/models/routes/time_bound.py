"""The timed route bound: the mean's route LP with the deadlines in its pricing.

The route model's ng pricing and the arc model's LP leave the deadlines to branching,
so where they bind, both bounds are weak (tight deadlines: ``paper/exact.md``,
section 4). Here the mean's master LP (eq. 15, ``min (1/m) sum c_r x_r``, every task
once, at most ``|c|`` routes of class c) is priced over a class's grid ng-walks
(:class:`mdcopt.models.routes.cap_walks.CapWalks` with the weight 1/m on the walk's
time), which keep every deadline on the grid.

Which routes the walks must stand for: those of a plan with a mean of at most U (the
best plan's). Its routes each take at most m U, and each ends at most at the largest
``deadline + flight home`` of its class. So a class's walks run within the smaller
of the two, and for any duals, :func:`mdcopt.models.routes.walk_lp.dual_bound` with the
walks' least reduced costs is at most the mean of every plan at most U: a lower bound
on the optimum (Lasdon's bound, on a relaxation of the routes).

It runs before the models, for the mean without drops, where the deadlines bind
(:func:`mdcopt.models.classes.deadlines_bind`); the plans it finds on the way (the
integer cover over its elementary walks) go to the evaluator. Then, at the best bound's
duals, the same inequality route by route: a backward run of the DP bars the legs that
no route of a plan below U flies (:func:`bar_legs`, for the arc model); where a class's
LP flies fewer routes than it may, branches on the classes' route counts raise the bound
(:mod:`mdcopt.models.routes.count_branches`); and in each open branch the routes that
may be in a plan below U are enumerated, pruned by the grid's completion bounds, for an
integer master that proves the best plan optimal (:func:`enumerate_better`).
"""

from __future__ import annotations

import contextlib
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from mdcopt.models.budget import TimeBudget, TimeUp
from mdcopt.models.classes import (
    ClassData,
    class_data,
    deadlines_bind,
    route_cost_s,
    uav_classes,
)
from mdcopt.models.context import BarredLegs, SolveContext
from mdcopt.models.routes.cap_walks import CapWalks, least_leg_s
from mdcopt.models.routes.count_branches import count_branches
from mdcopt.models.routes.driver import with_incumbent
from mdcopt.models.routes.labeling import LabelLimit, PricingQuery, Route, route_of
from mdcopt.models.routes.master import ENUMERATED_MASTER_RULES_OFF, Slot, solve_master
from mdcopt.models.routes.ng import NgRelaxation, memory_count
from mdcopt.models.routes.walk_lp import (
    RouteCounts,
    WalkDuals,
    WalkLP,
    count_term,
    dual_bound,
    plan_of_columns,
    plan_of_walks,
)
from mdcopt.tolerances import proves

GRID_STEPS = (3000, 24000)
"""Grid steps over the longest class horizon of each stage: a coarse grid that the
column generation converges on quickly, then as fine a one as the memory cap allows
(fewer steps there), from the coarse one's columns."""

NG_SIZE = 8
"""ng neighbourhood size of the walks."""

MAX_GRID_CELLS = 40_000_000
"""States of the classes' DPs together, at most (8 bytes each: 320 MB)."""

TIME_SHARE = 0.3
"""Share of the time left the bound may take."""

MAX_ROUNDS = 300
"""Rounds of column generation, at most."""

WALKS_PER_ROUND = 30
"""New columns per class and round."""

BAR_TIME_SHARE = 0.1
"""Share of the time left that the reduced-cost fixing may take."""

ENUMERATION_TIME_SHARE = 0.3
"""Share of the time left that the enumeration may take. (0.7 was tried on edge
take-off, ``--deadline-slack 0.1-0.4``, seed 0: proven in 390 s in one run, 0.88 %
in the next, against 0.80 % at 0.3; ``paper/exact.md``, section 4.)"""

MASTER_TIME_SHARE = 0.5
"""Share of the time left that the integer master over the enumerated routes may take
(the arc model, with the barred legs, gets the rest)."""

BAR_SLACK = 1e-7
"""A leg is barred only when its walks' least reduced cost exceeds the room by this
(relative to the best plan): far above the float noise of the DP's sums."""

FIRST_SHARE = 1.0 / 16.0
"""Share of the gap below which the enumeration tries first (:func:`enumerate_better`):
the routes it needs grow steeply with the room, so it climbs to the whole gap."""

ENUMERATION_LABELS = 10_000_000
"""Labels one enumeration may create before it stops (:data:`ENUMERATION_COLUMNS`
says why more than the route model's
:data:`mdcopt.models.routes.pricer.ENUMERATION_LABELS`)."""

ENUMERATION_COLUMNS = 1_500_000
"""Routes one enumeration may return for the integer master, at most. More than the
route model's :data:`mdcopt.models.routes.driver.ENUMERATION_COLUMNS`: on 2 UAVs from
the centre with ``--deadline-slack 0.1-0.4`` (seed 1) the whole gap holds 343,934
routes, which the master proves optimal (``paper/exact.md``, section 4). Memory: the
solves of the tight-deadline runs peaked at 5.3 GB (edge take-off seed 0, whose whole
gap holds 979,989 routes; 0.5-0.8 GB where the enumeration stays small)."""

BRANCH_LIFT_SHARE = 0.25
"""Share of the root's gap the branches on the route counts must close for the
enumeration to run in them; else it runs at the root, whose completion bounds are
already worked out (one such pass per branch took some 10 s on the centre cell). The
branches closed 86 % on tight clustered seed 0 (proven only so), 14 % on tight centre
seed 0 and 0.8 % on tight edge seed 0, whose proof at the root (979,989 routes) stopped
at its time share in the branch (``paper/exact.md``, section 4)."""

MAX_STOPS = 3
"""Times the enumeration may stop at its limits before the models get the time left."""

PLAN_TIME_S = 10.0
"""Time of the integer cover over the walks at the end, at most, s."""

def route_time_bound(ctx: SolveContext) -> float | None:
    """Raise the mean's bound by the timed route LP (see the module) within
    :data:`TIME_SHARE` of the time left; returns the bound it proved (None: it did
    not run)."""
    if ctx.objective != "avg" or ctx.routes is None or ctx.allow_drop or ctx.gap_closed:
        return None
    classes = uav_classes(ctx.instance)
    datas = [class_data(ctx.instance, c, ctx.shortened) for c in classes]
    if not deadlines_bind(datas, classes, ctx.routes):
        return None
    return timed_bound(ctx, classes, datas)


def timed_bound(ctx: SolveContext, classes: list[list[int]], datas: list[ClassData]
                ) -> float | None:
    """The timed route LP's bound on the mean (:func:`timed_rounds`), the integer
    cover over its walks offered, then the legs it bars (:func:`bar_legs`); needs a
    plan. Returns the bound (None: the grid does not fit in memory, or no round ended
    in time)."""
    rounds = timed_rounds(ctx, classes, datas)
    _offer_plan(ctx, classes, datas, rounds.given)
    if rounds.duals is None:
        return None
    with contextlib.suppress(TimeUp):
        bounded = bar_legs(ctx, datas, rounds)
        if bounded:
            enumerate_in_branches(ctx, classes, datas, rounds, bounded)
    ctx.stats["timed_route_bound_s"] = rounds.best
    return rounds.best


def enumerate_in_branches(ctx: SolveContext, classes: list[list[int]],
                          datas: list[ClassData], rounds: TimedRounds,
                          bounded: list[Bounded]) -> None:
    """The branches on the route counts grown from the root's LP
    (:func:`mdcopt.models.routes.count_branches.count_branches`), then the proof by
    enumeration in each open one, least bound first; at the root instead where the
    branches closed less than :data:`BRANCH_LIFT_SHARE` of its gap."""
    walks = [(b.c, b.walks) for b in bounded]
    tree = count_branches(ctx, datas, rounds, walks)
    if tree.bound_s() - rounds.best < BRANCH_LIFT_SHARE * (ctx.value_s - rounds.best):
        enumerate_better(ctx, classes, datas, rounds, bounded)
        return
    for branch in sorted(tree.open, key=lambda b: b.bound_s):
        # A plan found in an earlier branch may have closed this one.
        if ctx.gap_closed or branch.rounds is None or proves(branch.bound_s, ctx.value_s):
            continue
        own = bounded if branch.rounds is rounds else bounded_legs(ctx, datas, branch.rounds,
                                                                  walks)
        enumerate_better(ctx, classes, datas, branch.rounds, own)


def timed_rounds(ctx: SolveContext, classes: list[list[int]], datas: list[ClassData]
                 ) -> TimedRounds:
    """Column generation on the grids of :data:`GRID_STEPS` in turn, within
    :data:`TIME_SHARE` of the time left, each round's bound raised in ``ctx``."""
    budget = ctx.budget.share(TIME_SHARE * ctx.budget.left_s())
    lp = WalkLP(ctx.instance.n, [len(c) for c in classes], 2.0 * ctx.value_s, budget)
    rounds = TimedRounds(ctx, datas, lp, 1.0 / ctx.instance.m)
    with contextlib.suppress(TimeUp):
        for steps in GRID_STEPS:
            walks = grid_walks(ctx, datas, steps)
            if walks is None:
                ctx.note("timed route bound: a leg too short for a grid within memory")
                break
            rounds.run(walks, budget)
            if ctx.gap_closed:
                break
    return rounds


@dataclass
class TimedRounds:
    """Column generation over the walks of one grid after another, into one LP; the
    best bound, with its duals, and the walks given to the LP.

    With ``smoothing`` alpha > 0 each round prices at ``alpha`` times the best bound's
    duals plus ``1 - alpha`` times the LP's (Wentges' smoothing: the LP's duals jump
    between rounds, the mix converges in fewer), and at the LP's own where the mix
    finds no walk; any duals give a bound (:func:`dual_bound`).

    The LP's value bounds every bound its duals can give from above (the full LP's
    optimum is at most the restricted one's), so once it is at most ``useful_above``
    the rounds stop: no bound of theirs could pass it. ``floor``, if given, is asked
    every round for a bound proven since (by a solve running beside), which raises
    ``useful_above``.

    ``counts``: the branch on the route counts the LP is in (None: the root, any count
    up to one route per UAV); its bounds hold for the plans of the branch, and go to
    ``report`` (by default the solve's bound, ``ctx.raise_bound``)."""

    ctx: SolveContext
    datas: list[ClassData]
    lp: WalkLP
    weight: float
    source: str = "timed route LP"
    smoothing: float = 0.0
    useful_above: float = -np.inf
    floor: Callable[[], float] | None = None
    counts: RouteCounts | None = None
    report: Callable[[float, str], None] | None = None
    best: float = -np.inf
    value: float = np.inf
    """The LP's last value."""
    given: list[tuple[int, list[int]]] = field(default_factory=list)
    duals: tuple[WalkDuals, list[float]] | None = None
    """The duals of the best bound and each class's least reduced cost there."""

    @property
    def route_counts(self) -> RouteCounts:
        """The routes each class may fly in the branch (:attr:`counts`)."""
        if self.counts is None:
            return RouteCounts.free([len(d.uavs) for d in self.datas])
        return self.counts

    @property
    def closed(self) -> bool:
        """Whether the bound proves that no plan of the branch beats the best plan."""
        return self.ctx.gap_closed or (self.ctx.routes is not None
                                       and proves(self.best, self.ctx.value_s))

    def raise_bound(self, bound_s: float, source: str) -> None:
        """A bound proven for the plans of the branch, to :attr:`report`."""
        (self.report or self.ctx.raise_bound)(bound_s, source)

    def add(self, c: int, walk: list[int]) -> bool:
        """A walk of class c (local tasks) at its real time; False if known."""
        data = self.datas[c]
        if not self.lp.add(c, data.tasks[walk], self.weight * route_cost_s(data, walk), walk):
            return False
        self.given.append((c, walk))
        return True

    def prices(self, c: int, duals: WalkDuals) -> NDArray[np.float64] | None:
        """What the leg rows' duals take off class c's legs (None: the LP has none)."""
        if not self.lp.rows.count:
            return None
        return self.lp.rows.prices(c, duals.legs, self.datas[c].size)

    def run(self, walks: list[tuple[int, CapWalks]], budget: TimeBudget) -> None:
        """Price on these walks until no walk is new, raising the bound every round
        (the single tasks a walk can serve are the first columns)."""
        for c, w in walks:
            for first in np.flatnonzero(w.starts).tolist():
                self.add(c, [first])
        for _ in range(MAX_ROUNDS):
            self.value, duals = self.lp.solve_duals()
            if self.floor is not None:
                self.useful_above = max(self.useful_above, self.floor())
            if self.value <= self.useful_above:
                return
            added = 0
            if self.smoothing > 0.0 and self.duals is not None:
                added = self._price(walks, self.duals[0].toward(duals, self.smoothing), budget)
            if not added:
                added = self._price(walks, duals, budget)
            self.raise_bound(self.best, self.source)
            if not added or self.closed:
                return

    def _price(self, walks: list[tuple[int, CapWalks]], duals: WalkDuals,
               budget: TimeBudget) -> int:
        """One pricing round at ``duals``: its bound kept if the best, its walks of
        negative reduced cost added; returns how many."""
        least = [np.inf] * len(self.datas)
        added = 0
        for c, w in walks:
            reduced = w.least(duals.pi[self.datas[c].tasks], float(duals.mu[c]), budget,
                              self.weight, self.prices(c, duals))
            least[c] = float(reduced.min())
            added += sum(self.add(c, walk)
                         for walk in w.walks(reduced, WALKS_PER_ROUND, below=-1e-9))
        bound = dual_bound(duals.pi, duals.mu, self.route_counts, least,
                           self.lp.rows.term(duals.legs))
        if bound > self.best:
            self.best, self.duals = bound, (duals, least)
        return added


def bar_legs(ctx: SolveContext, datas: list[ClassData], rounds: TimedRounds
             ) -> list[Bounded]:
    """Reduced-cost fixing: the legs through which every walk's reduced cost, at the
    best bound's duals, leaves no room for a plan below the best one go to
    ``ctx.barred`` (on the coarse grid: any grid is a relaxation). Returns each
    class's coarse walks with their completion bounds (:meth:`CapWalks.ahead`) and
    least reduced cost through each leg."""
    walks = grid_walks(ctx, datas, GRID_STEPS[0])
    out = [] if walks is None else bounded_legs(ctx, datas, rounds, walks)
    if not out:
        return []
    legs = tuple(barred_by(datas[b.c], b, ctx.value_s, rounds) for b in out)
    ctx.barred = BarredLegs(ctx.value_s, legs)
    barred, flown = sum(int(b.sum()) for b in legs), sum(int(d.leg_ok.sum()) for d in datas)
    ctx.stats["barred_legs"] = barred
    ctx.note(f"timed route bound: {barred} of {flown} legs barred by reduced cost")
    return out


def bounded_legs(ctx: SolveContext, datas: list[ClassData], rounds: TimedRounds,
                 walks: list[tuple[int, CapWalks]]) -> list[Bounded]:
    """Each class's ``walks`` with their completion bounds (:meth:`CapWalks.ahead`)
    and least reduced cost through each leg, at the best bound's duals (none without
    them); within :data:`BAR_TIME_SHARE` of the time left."""
    if rounds.duals is None or ctx.gap_closed:
        return []
    at = rounds.duals[0]
    budget = ctx.budget.share(BAR_TIME_SHARE * ctx.budget.left_s())
    out = []
    for c, w in walks:
        duals, mu, prices = at.pi[datas[c].tasks], float(at.mu[c]), rounds.prices(c, at)
        ahead = w.ahead(duals, mu, rounds.weight, budget, prices)
        through = w.leg_least(duals, mu, rounds.weight, ahead, budget, prices)
        out.append(Bounded(c, w, ahead, through))
    return out


def barred_by(data: ClassData, bounded: Bounded, below_s: float, rounds: TimedRounds
              ) -> NDArray[np.bool_]:
    """The legs between tasks of the class that no route of a plan with a mean below
    ``below_s`` flies, by their least reduced cost (:func:`_threshold`)."""
    return _barred(data, bounded, _threshold(below_s, rounds, bounded.c))


@dataclass(frozen=True)
class Bounded:
    """One class's coarse walks at the best bound's duals: the least reduced cost from
    each grid state home (``ahead``) and through each leg (``through``)."""

    c: int
    walks: CapWalks
    ahead: NDArray[np.float64]
    through: NDArray[np.float64]


def _threshold(below_s: float, rounds: TimedRounds, c: int) -> float:
    """The reduced cost above which no route of class c is in a plan with a mean below
    ``below_s`` (plus :data:`BAR_SLACK`, against the float noise of the sums).

    Why: a plan's cost is at least the bound B of the duals (:func:`dual_bound`) plus,
    for each route r of class c, ``rho_r - min(0, rho_c)``, plus what its k_c routes of
    class c add to ``k_c s_c`` above the bound's term; a plan that flies r has k_c >= 1.
    With f_c = 0 and mu_c <= 0 that last part is 0 and the room is ``below_s - B +
    min(0, rho_c)``."""
    assert rounds.duals is not None
    counts = rounds.route_counts
    fewest, most = counts.fewest[c], counts.most[c]
    mu, least = float(rounds.duals[0].mu[c]), rounds.duals[1][c]
    flying = count_term(max(1, fewest), most, mu, least) - count_term(fewest, most, mu, least)
    return (below_s - rounds.best + min(0.0, least) - flying
            + BAR_SLACK * max(1.0, below_s))


def _barred(data: ClassData, bounded: Bounded, threshold: float) -> NDArray[np.bool_]:
    """The class's legs whose least reduced cost is above ``threshold``."""
    return data.leg_ok & (bounded.through > threshold)


def enumerate_better(ctx: SolveContext, classes: list[list[int]], datas: list[ClassData],
                     rounds: TimedRounds, bounded: list[Bounded]) -> bool:
    """The proof by enumeration, below a share of the gap at a time
    (:func:`enumerate_below`): from :data:`FIRST_SHARE`, doubling while each raises
    the bound to its target, halving the step when the enumeration stops at its limits
    (at most :data:`MAX_STOPS` times), until one proves the best plan optimal (returns
    True) or the master stops at its share of the time (False)."""
    if rounds.duals is None or not bounded or ctx.gap_closed:
        return False
    done, share, stops = 0.0, FIRST_SHARE, 0
    while stops <= MAX_STOPS and share > done:
        below_s = rounds.best + share * (ctx.value_s - rounds.best)
        outcome = enumerate_below(ctx, classes, datas, rounds, bounded, below_s)
        if outcome == "proven":
            return True
        if outcome == "master stopped":
            return False
        if outcome == "raised":
            done, share = share, min(1.0, 2.0 * share)
        else:
            stops += 1
            share = (done + share) / 2.0
    return False


Enumerated = Literal["proven", "raised", "enumeration stopped", "master stopped"]


def enumerate_below(ctx: SolveContext, classes: list[list[int]], datas: list[ClassData],
                    rounds: TimedRounds, bounded: list[Bounded], below_s: float
                    ) -> Enumerated:
    """Every elementary route that keeps its limits and leaves room, by its reduced
    cost at the best bound's duals, for a plan with a mean below ``below_s``, over the
    legs its reduced cost does not bar, pruned by the grid's completion bounds; then
    the integer master over them and the best plan's routes. Every plan below
    ``below_s`` flies only these routes, so the master's bound, capped at ``below_s``,
    is a bound, and a master's optimum at most ``below_s`` is the optimum.

    Returns
    -------
    str
        ``"proven"`` (the best plan is optimal), ``"raised"`` (no plan below
        ``below_s``: the bound is raised to it), ``"enumeration stopped"`` (at its
        label, route or time limit) or ``"master stopped"`` (at its time share; its
        bound, capped at ``below_s``, is raised).
    """
    assert rounds.duals is not None and not rounds.lp.rows.count, "the routes' own duals"
    pi, mu = rounds.duals[0].pi, rounds.duals[0].mu
    budget = ctx.budget.share(ENUMERATION_TIME_SHARE * ctx.budget.left_s())
    columns: list[tuple[int, Route]] = []
    try:
        for b in bounded:
            if not rounds.route_counts.most[b.c]:
                continue  # the branch flies none of its routes
            query = PricingQuery(pi[datas[b.c].tasks], float(mu[b.c]), rounds.weight,
                                 threshold=_threshold(below_s, rounds, b.c))
            columns.extend((b.c, route) for route in b.walks.enumerate(
                b.c, query, b.ahead, b.through, budget, ENUMERATION_LABELS))
            if len(columns) > ENUMERATION_COLUMNS:
                raise LabelLimit(f"more than {ENUMERATION_COLUMNS} routes")
    except (LabelLimit, TimeUp) as exc:
        ctx.note(f"timed route enumeration below {below_s:.6f} stopped: {exc}")
        return "enumeration stopped"
    ctx.stats["timed_enumerated"] = len(columns)
    outcome = _integer_master(ctx, classes, datas, rounds, columns, below_s)
    ctx.note(f"timed route enumeration below {below_s:.6f}: {len(columns)} routes, {outcome}")
    return outcome


def _integer_master(ctx: SolveContext, classes: list[list[int]], datas: list[ClassData],
                    rounds: TimedRounds, columns: list[tuple[int, Route]], below_s: float
                    ) -> Enumerated:
    """The integer master over the enumerated routes and the best plan's, within the
    branch of ``rounds``; its plan is offered, and an optimal (or infeasible) master at
    most ``below_s`` proves that no plan of the branch beats the best one (see
    :func:`enumerate_below`)."""
    counts = rounds.route_counts
    slots = [Slot(c, tuple(uavs[:counts.most[c]]), counts.fewest[c])
             for c, uavs in enumerate(classes)]
    incumbent: list[tuple[int, Route]] = []
    for c, uavs in enumerate(classes):
        local = datas[c].local_of()
        incumbent.extend((c, route_of(datas[c], c, [local[j] for j in ctx.routes[i]]))
                         for i in uavs if ctx.routes is not None and ctx.routes[i])
    merged, warm = with_incumbent(columns, incumbent)
    n, m = ctx.instance.n, ctx.instance.m
    budget = ctx.budget.share(MASTER_TIME_SHARE * ctx.budget.left_s())
    solution = solve_master(n, m, slots, merged, "avg", None, warm, ctx.solver, budget,
                            presolve_rules_off=ENUMERATED_MASTER_RULES_OFF)
    status = solution.status
    # Every plan of the branch below below_s flies only enumerated routes: the master's
    # bound holds for them (an infeasible master: there is none), and an optimal master
    # found the best of them.
    bound = np.inf if status.infeasible else status.bound
    if bound is not None:
        rounds.raise_bound(min(bound, below_s), "timed route master")
    if solution.chosen is not None:
        ctx.offer(plan_of_columns(classes, m, merged, solution.chosen),
                  "timed route enumeration")
    if not (status.optimal or status.infeasible):
        return "master stopped"
    if ctx.value_s > below_s * (1.0 + BAR_SLACK):
        return "raised"
    rounds.raise_bound(ctx.value_s, "timed route enumeration")
    return "proven"


def grid_walks(ctx: SolveContext, datas: list[ClassData], steps: int
           ) -> list[tuple[int, CapWalks]] | None:
    """Each serving class's walks within its horizon (see the module), on one grid of
    ``steps`` steps over the longest horizon, coarser within the memory cap, never
    longer than the shortest leg (None where that breaks the cap)."""
    m = ctx.instance.m
    horizons = [min(m * ctx.value_s, float(np.max(d.finish_cap_s + d.back_s)))
                if d.size else 0.0 for d in datas]
    longest = max(horizons)
    cells = sum(d.size * memory_count(NG_SIZE, d.size) for d in datas if d.size)
    fewest_s = longest * cells / MAX_GRID_CELLS
    least_s = min(least_leg_s(d) for d in datas if d.size)
    if not least_s >= fewest_s:
        return None
    step_s = min(least_s, max(longest / steps, fewest_s))
    return [(c, CapWalks(d, NgRelaxation(d, NG_SIZE), h, step_s))
            for c, (d, h) in enumerate(zip(datas, horizons, strict=True)) if d.size]


def _offer_plan(ctx: SolveContext, classes: list[list[int]], datas: list[ClassData],
                walks: list[tuple[int, list[int]]]) -> None:
    """The integer cover over the elementary walks, offered to the evaluator."""
    if ctx.budget.expired or ctx.gap_closed:
        return
    share = ctx.budget.share(min(PLAN_TIME_S, 0.1 * ctx.budget.left_s()))
    with contextlib.suppress(TimeUp):
        plan = plan_of_walks(classes, datas, walks, np.inf, ctx.instance.n, ctx.instance.m,
                             ctx.solver, share)
        ctx.offer(plan, "timed route LP, integer cover")
