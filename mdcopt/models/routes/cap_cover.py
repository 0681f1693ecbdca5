"""Cap covers: a makespan bound from the route LP at a cap, proven by a certificate.

A plan has makespan at most T exactly when its routes, each within T, at most ``|c|``
of each UAV class c, serve every task once. Take any duals pi (tasks) and mu_c <= 0
(classes), and let rho_c be the least reduced cost ``-sum of pi over a route - mu_c``
over a relaxation of class c's routes within T (:mod:`mdcopt.models.routes.cap_walks`).
For a plan within T, with n_c routes of class c::

    sum_j pi_j = sum over its routes of (-rho_r - mu_c)
              <= -sum_c n_c (min(0, rho_c) + mu_c) <= -sum_c |c| (min(0, rho_c) + mu_c)

So ``sum_j pi_j + sum_c |c| (mu_c + min(0, rho_c)) > 0`` proves that no plan is within
T: every plan's makespan is above T. The duals need not be optimal for anything; they
come from the covering LP (phase 1: the fewest tasks left out, routes free), grown by
column generation until the certificate holds or the LP covers every task.

:func:`route_cap_probes` bisects T between the best bound and the best plan, on a
coarse grid first and then on a finer one (``paper/exact.md``, section 4). Where the
LP covers a cap, the integer cover over the elementary walks the probes generated looks
for a plan better than the best one (the evaluator scores what it finds).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mdcopt.models.budget import TimeBudget, TimeUp
from mdcopt.models.classes import ClassData, class_data, uav_classes
from mdcopt.models.context import SolveContext
from mdcopt.models.routes.cap_walks import CapWalks, least_leg_s
from mdcopt.models.routes.ng import NgRelaxation, memory_count
from mdcopt.models.routes.walk_lp import RouteCounts, WalkLP, dual_bound, plan_of_walks

GRID_STAGES = ((1500, 5), (6000, 6))
"""(grid steps over the best plan's makespan, ng neighbourhood size) of each bisection:
a coarse, quick one, then a finer, stronger one from where it stopped. Neighbourhoods
of 8 in the fine stage prove more on one probe (3 UAVs from the centre, cap 180.0:
proven with 8 at 3000 steps in 13.5 s, not with 6 at 6000 or 12000 steps), but under
the memory cap their grid is coarser, and end to end (seed 0, 600 s) they did better
on two cells (3 UAVs 1.80 % against 2.24 %, clustered 1.96 % against 2.15 %) and worse
on four (centre 0.20 % against 0.12 %, 2 UAVs 1.05 % against 0.87 %, edge 2.68 %
against 2.24 %, hover 10-30 1.65 % against 1.33 %)."""

MAX_GRID_CELLS = 40_000_000
"""States of the classes' DPs of one probe together, at most (8 bytes each: 320 MB); a
coarser grid above that."""

PROBE_TIME_SHARE = 0.3
"""Share of the time left that the probes may take together."""

MAX_PROBES = 8
"""Probes of one bisection, at most."""

PROBE_RTOL = 2e-4
"""A bisection stops when the bound and the cap still to try are this close (relative
to the best plan)."""

CERTIFICATE_TOL = 1e-6
"""The certificate must exceed this (in tasks) to count: far above the float noise of
the DP's sums of duals."""

WALKS_PER_ROUND = 30
"""New columns per class and round of column generation."""

MAX_ROUNDS = 300
"""Rounds of column generation of one probe, at most."""

PLAN_TIME_S = 10.0
"""Time of one integer cover over a probe's walks, at most, s."""


@dataclass(frozen=True)
class CoverProbe:
    """One probe's end: whether the cap is proven, and the walks its LP was given
    (class, local task indices), from which a plan within the best one may be built."""

    proven: bool
    walks: list[tuple[int, list[int]]]


@dataclass(frozen=True)
class CapCover:
    """The covering LP of one instance's classes on one grid (see the module)."""

    classes: list[list[int]]  # the UAVs of each class
    datas: list[ClassData]
    ngs: list[NgRelaxation | None]  # None for a class that serves no task
    step_s: float

    def probe(self, cap_s: float, n: int, budget: TimeBudget) -> CoverProbe:
        """Whether the certificate proves that no plan is within ``cap_s`` (not proven
        when the LP covers every task, or column generation did not settle)."""
        sizes = [len(c) for c in self.classes]
        counts = RouteCounts.free(sizes)
        lp = WalkLP(n, sizes, 1.0, budget)  # phase 1: the fewest tasks left out
        walks: list[tuple[int, CapWalks]] = []
        given: list[tuple[int, list[int]]] = []
        for c, (data, ng) in enumerate(zip(self.datas, self.ngs, strict=True)):
            if ng is None:
                continue
            w = CapWalks(data, ng, cap_s, self.step_s)
            walks.append((c, w))
            for b in np.flatnonzero(w.starts).tolist():
                lp.add(c, data.tasks[[b]])
                given.append((c, [b]))
        for _ in range(MAX_ROUNDS):
            value, pi, mu = lp.solve()
            least = [np.inf] * len(sizes)
            added = 0
            for c, w in walks:
                data = self.datas[c]
                reduced = w.least(pi[data.tasks], float(mu[c]), budget)
                least[c] = float(reduced.min())
                for walk in w.walks(reduced, WALKS_PER_ROUND, below=-1e-9):
                    if lp.add(c, data.tasks[walk]):
                        added += 1
                        given.append((c, walk))
            if dual_bound(pi, mu, counts, least) > CERTIFICATE_TOL:
                return CoverProbe(True, given)
            if not added or value <= CERTIFICATE_TOL:
                break
        return CoverProbe(False, given)

    def plan_from(self, walks: list[tuple[int, list[int]]], below_s: float, n: int,
                  m: int, solver: str, budget: TimeBudget) -> list[list[int]] | None:
        """A plan of the probes' walks below ``below_s`` (:func:`plan_of_walks`)."""
        return plan_of_walks(self.classes, self.datas, walks, below_s, n, m, solver, budget)


def route_cap_probes(ctx: SolveContext) -> int:
    """Raise the makespan bound by cap covers (see the module), within
    :data:`PROBE_TIME_SHARE` of the time left; returns how many probes ran."""
    if ctx.objective != "makespan" or ctx.routes is None or ctx.allow_drop \
            or ctx.gap_closed:
        return 0
    classes = uav_classes(ctx.instance)
    datas = [class_data(ctx.instance, c, ctx.shortened) for c in classes]
    budget = ctx.budget.share(PROBE_TIME_SHARE * ctx.budget.left_s())
    probes = 0
    try:
        for steps, ng_size in GRID_STAGES:
            cover = cover_of(ctx, classes, datas, steps, ng_size)
            if cover is None:
                ctx.note("cap covers: a leg too short for a grid within memory; none run")
                break
            probes += _bisect(ctx, cover, budget)
    except TimeUp:
        if ctx.budget.expired:
            raise
    except RuntimeError as exc:  # a status no step expects: the covers stop, claiming nothing
        ctx.note(str(exc))
    ctx.stats["route_cap_probes"] = probes
    return probes


def cover_of(ctx: SolveContext, classes: list[list[int]], datas: list[ClassData],
             steps: int, ng_size: int) -> CapCover | None:
    """The cover of one grid stage: ``steps`` steps over the best plan's makespan, fewer
    where the classes' DPs would hold more than :data:`MAX_GRID_CELLS` states together,
    and a step no longer than the shortest leg (None where that breaks the memory cap)."""
    cells = sum(d.size * memory_count(ng_size, d.size) for d in datas if d.size)
    fewest_s = ctx.value_s * cells / MAX_GRID_CELLS
    least_s = min((least_leg_s(d) for d in datas if d.size), default=np.inf)
    if not least_s >= fewest_s:
        return None
    step_s = min(least_s, max(ctx.value_s / steps, fewest_s))
    ngs = [NgRelaxation(d, ng_size) if d.size else None for d in datas]
    return CapCover(classes, datas, ngs, step_s)


def _bisect(ctx: SolveContext, cover: CapCover, budget: TimeBudget) -> int:
    """Bisect the cap between the best bound and the best plan; returns the probes. A
    cap the LP covers may hold a better plan among the walks of the probes so far: the
    integer cover over them looks for one."""
    n, m = ctx.instance.n, ctx.instance.m
    low, high = max(ctx.bound_s, 0.0), ctx.value_s
    probes = 0
    pool: dict[tuple[int, tuple[int, ...]], list[int]] = {}  # every probe's walks
    while probes < MAX_PROBES and high - low > PROBE_RTOL * high and not ctx.gap_closed:
        cap_s = (low + high) / 2
        probes += 1
        probe = cover.probe(cap_s, n, budget)
        if probe.proven:
            ctx.raise_bound(cap_s, "route cap cover")
            low = cap_s
            continue
        high = cap_s
        pool.update(((c, tuple(w)), w) for c, w in probe.walks)
        plan = cover.plan_from([(c, w) for (c, _), w in pool.items()], ctx.value_s, n, m,
                               ctx.solver,
                               budget.share(min(PLAN_TIME_S, budget.left_s())))
        if ctx.offer(plan, "route cap cover, integer cover"):
            high = min(high, ctx.value_s)
    return probes
