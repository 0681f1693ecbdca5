"""The arc model's solve: a root LP, then re-solves in branches on the number of routes.

HiGHS has no lazy-constraint callback, so the cuts go in between re-solves of one
persistent model (as in :mod:`mdcopt.models.tsp`), for each solve's final solution and
for the improving solutions HiGHS reported on the way
(:class:`mdcopt.models.highs.ImprovingSolutions`).

1. **Root.** The LP over every number of routes with every violated connectivity cut
   (separated exactly: islands, else max-flow), then the energy cuts it breaks
   (:class:`mdcopt.models.arcs.cuts.EnergySeparator`), then the rounded battery cuts
   (:mod:`mdcopt.models.arcs.battery_count_cuts`; every LP of the loop does the
   same): a bound for all branches, so the reported bound is
   never the trivial one once the root is solved (and an LP the time limit stops keeps
   its last round's bound). For ``avg``, its reduced costs fix the legs no plan as good
   as the best one flies (:meth:`ArcLoop._fix_by_reduced_costs`; more with each better
   plan). Where the deadlines bind (the best plan finishes half of its tasks late in
   their windows, :func:`mdcopt.models.classes.deadlines_bind`, and the root LP with
   them as time flows closes a quarter of its gap to the best plan), the flows stay in
   the model and no integer solution is late (:func:`ArcLoop._try_time_flows`). For
   ``makespan``, cap probes then raise the root bound with the route-time cuts at caps
   below the best plan (:mod:`mdcopt.models.arcs.cap_probes`).
2. **Branches** on the number of routes flown (``route_count``), for ``avg``; one
   branch for ``makespan`` (:func:`route_branches`). First every branch's LP with the
   connectivity cuts; then each round takes the open branch with the lowest bound,
   solves its LP again (with the cuts added since), then its integer model, and adds
   the cuts its integer solutions break. For ``makespan``, every LP round also adds
   the route-time cuts it breaks (:mod:`mdcopt.models.arcs.makespan_cuts`), capped at
   the best plan's makespan. An integer solve stops once its bound reaches the best
   plan (:class:`mdcopt.models.highs.BoundStop`). A branch closes when its bound
   reaches the best plan, when it has no solution, or when its optimum breaks no cut
   (then that optimum is a plan). Every model solved is a relaxation of its branch, so
   the bound is max(root bound, least bound over the branches).
3. **Late solutions.** An integer optimum that breaks a cut without flying a loop is
   mostly a plan late for one or two tasks of one class. For ``avg``, where it costs
   less than the best plan, PyVRP searches from it for :data:`REPAIR_S`
   (:meth:`ArcLoop._repair`; ``paper/exact.md``, section 4). A class late in
   :data:`LATE_SOLUTIONS` integer optima gets its deadlines as time flows, for it alone
   (:meth:`ArcLoop._flow_late_classes`); for ``avg`` with :data:`ENERGY_FLOWS_LEFT_S`
   left, a class over its battery in :data:`OVERSPENT_SOLUTIONS` integer optima gets
   its battery as energy flows (:meth:`ArcLoop._flow_overspent_classes`).
4. **The walk LP over the cuts.** For ``avg``, with :data:`WALK_CUTS_LEFT_S` left
   after the root, the timed walk LP with the root's cuts as rows
   (:mod:`mdcopt.models.arcs.walk_cuts`) starts on a second core, beside the loop
   (:mod:`mdcopt.models.arcs.walk_cut_run`). When it ends, its bound is the root's,
   and the legs its reduced costs bar go to 0 in every branch, as the root's fixing;
   an integer solve whose own bound is still below the walk LP's is stopped then, to
   start again on the legs left (:meth:`ArcLoop._walk_lifts`). The loop's bound, with
   the running integer solve's, goes to the walk LP as it rises: its rounds stop once
   its LP falls to it, since its bound could not pass the loop's then.

A solve that ends with a status the loop does not expect (neither optimal, infeasible
nor stopped by the budget) leaves its branch open and the loop goes on; a branch that
fails three times is given up, and then nothing is claimed for it.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

import numpy as np
import pyomo.environ as pyo
from pyomo.contrib.appsi.base import TerminationCondition

from mdcopt.models.arcs.battery_count_cuts import BatteryCountSeparator
from mdcopt.models.arcs.cap_probes import probe_caps
from mdcopt.models.arcs.cuts import (
    EnergySeparator,
    class_cut,
    cut_into,
    first_late,
    overspent,
    recorded_solution,
    solution_cuts,
    violated_class_sets,
    violated_sets,
)
from mdcopt.models.arcs.makespan_cuts import RouteTimeSeparator
from mdcopt.models.arcs.model import (
    DEPOT,
    ArcModelData,
    add_energy_flows,
    add_time_flows,
    build_arc_model,
    plan_cost_s,
    plan_of,
    read_solution,
    set_plan,
)
from mdcopt.models.arcs.walk_cut_run import BesideRun, WalkCutRun, WalkCutWatch
from mdcopt.models.arcs.walk_cuts import walk_cut_job
from mdcopt.models.budget import TimeBudget, TimeUp
from mdcopt.models.classes import BINDING_SHARE, ClassData, deadlines_bind
from mdcopt.models.context import Outcome, SolveContext
from mdcopt.models.highs import (
    BoundStop,
    ImprovingSolutions,
    exact_highs,
    interrupt_conditions,
    lp_reduced_costs,
    mip_dual_bound,
    primal_values,
    solve_appsi,
)
from mdcopt.result import Objective
from mdcopt.tolerances import OPTIMALITY_RTOL, proves, proving_bound

LP_CUT_ROUNDS = 200
"""Separation rounds of one LP before its integer solve."""

FAILURES_TO_GIVE_UP = 3

REPAIR_S = 0.5
"""Time of PyVRP's search from an integer solution that breaks a limit
(:meth:`ArcLoop._repair`), s (counted: :func:`mdcopt.models.pyvrp_search.pyvrp_routes`).
Measured (edge take-off, seed 5, 60 s): the integer solutions of the branches cost
125.83-126.01 and each was late for one or two tasks; 0.4-0.5 s from any of them
gave 126.485, against OR-Tools' 126.701, the plan of the whole solve without it (and
what PyVRP finds alone in 10 s)."""

REPAIR_FAILURES = 3
"""Searches in a row without a better plan after which :meth:`ArcLoop._repair` stops."""

LATE_SOLUTIONS = 2
"""Integer optima late for a class after which that class's deadlines go into the
model as time flows (:meth:`ArcLoop._flow_late_classes`). Measured (edge take-off,
seed 5, 60 s): each round's optimum was late on the same UAV in another order, and
each deadline cut forbids one order; the bound rose by 0.03-0.05 a round."""

OVERSPENT_SOLUTIONS = 2
"""Integer optima with a route of a class over its battery after which that class's
battery goes into the model as energy flows (:meth:`ArcLoop._flow_overspent_classes`).
Measured (centre take-off, seed 4, 400 s): every optimum of the 2- and 3-route
branches had one route 1-16 % over the battery, each on another task set; each
energy cut forbids one set, and 8 integer solves of 1-90 s left it at 0.18 %.
With the flows from the root (a prototype), the two branches' solves took 139 s and
94 s, and it was proven in 257 s; with them after the second such optimum (at 21-27 s),
in 340-449 s (``paper/exact.md``, section 4)."""

ENERGY_FLOWS_LEFT_S = 240.0
"""Seconds that must be left for :meth:`ArcLoop._flow_overspent_classes` to add the
flows: their integer solves are long (above), and on centre seed 9 at 60 s the one
with flows from the start ended at a bound of 116.19 against 119.03 without
(``paper/exact.md``, section 4)."""

FIXING_RTOL = 1e-5
"""A leg is fixed by its reduced cost only if that exceeds the gap by this share of the
best plan's value: the bound of a plan through the LP's duals holds up to HiGHS's
tolerances (1e-7 on each reduced cost, 1e-9 on the rows), summed over a plan's legs."""

WALK_CUTS_LEFT_S = 240.0
"""Seconds that must be left after the root for the walk LP over the cuts to start
(:meth:`ArcLoop._start_walk_cuts`); it may take all of them. Its column generation
took 50-130 s on the centre cell, so a shorter solve would not see its end."""

WALK_CUTS_RUN: type[WalkCutRun] = BesideRun
"""How the walk LP over the cuts runs: beside the loop, in a process of its own (only
where that is :meth:`possible`)."""

WALK_CUTS_POLL_S = 0.5
"""Seconds between two looks, from an integer solve's callback, at whether it ended."""

TIME_FLOW_GAP_SHARE = 0.25
"""Share of the root LP's gap to the best plan the time flows must close to stay in."""

TIME_FLOW_TRIAL_SHARE = 0.2
"""Share of the time left the root LP with the time flows may take at most..."""

TIME_FLOW_TRIAL_MIN_S = 2.0
"""... and the time it may take even after a quicker root LP, s."""

TIME_FLOW_BINDING_SHARE = BINDING_SHARE
"""The trial runs only where the deadlines bind (:func:`deadlines_bind` at this share,
on the best plan; always without a plan). Under the paper's deadlines it kept the
flows on none of 93 scenarios (n = 50, centre with 2-4 UAVs, edge; each lift under
a quarter of the gap) and took 1.8-6.3 s of a 60 s solve on the edge cell
(``paper/exact.md``, section 4; ``benchmarks/time_flow_trial.py``)."""


@dataclass
class Branch:
    """The solutions that fly ``fewest`` to ``most`` routes, and what is known of them."""

    fewest: int
    most: int
    bound_s: float = -math.inf
    closed: bool = False
    failures: int = 0
    lp_solved: bool = False  # its LP has been solved once (with the cuts of then)
    fixed: np.ndarray | None = None  # legs its own LP's reduced costs fixed (bool per leg)

    @property
    def given_up(self) -> bool:
        """Whether the loop stopped trying this branch (nothing proven for it)."""
        return self.failures >= FAILURES_TO_GIVE_UP


@dataclass
class RootFixing:
    """The root LP's value and reduced costs (legs in the order of ``model.A``), the
    legs they fixed, and the plan's value of the last fixing."""

    value_s: float
    reduced: np.ndarray
    fixed: np.ndarray  # bool per leg
    upper_s: float = math.inf


def route_branches(m: int, objective: Objective) -> list[Branch]:
    """One branch per number of routes for ``avg``, whose relaxation favours too few,
    overlong routes; one for every count for ``makespan``, where fewer routes only
    lengthen the longest. Measured (n = 50, the seven paper cells, 120 s): by count,
    makespan proved the corners hover-none cell (one branch: 3.8 %) but left the centre
    and edge cells at 41 % and 27 % (one branch: 14 % and 10 %)."""
    if objective == "avg":
        return [Branch(r, r) for r in range(1, m + 1)]
    return [Branch(1, m)]


class ArcLoop:
    """The state of one arc-model solve (see the module docstring)."""

    def __init__(self, ctx: SolveContext):
        self.ctx = ctx
        self.model, self.data = build_arc_model(ctx.instance, ctx.objective, ctx.shortened)
        _add_route_count(self.model, self.data, ctx.instance.m)
        self.below_s = _bar(self.model, ctx)
        self.opt = exact_highs()
        self.arcs = list(self.model.A)
        self.legs = list(self.model.x.values())  # in the order of self.arcs
        self.found: ImprovingSolutions | None = None
        self.stop: BoundStop | None = None
        self.branches = route_branches(ctx.instance.m, ctx.objective)
        self.root_bound = -math.inf
        self.rounds = self.cuts = self.stopped = 0
        # The makespan's route-time cuts compare legs with the best plan's makespan, a
        # value of the real legs: not of shortened ones.
        self.route_time = (RouteTimeSeparator(self.model, self.data)
                           if ctx.objective == "makespan" and not ctx.shortened else None)
        self.energy = EnergySeparator(self.model, self.data)
        # The tour bound is of the tasks' distances: not of shortened legs.
        self.battery_count = (None if ctx.shortened else
                              BatteryCountSeparator(self.model, self.data, ctx.instance,
                                                    ctx.budget))
        self.repairs = self.repair_failures = 0  # PyVRP's searches from late solutions
        self.late = [0] * len(self.data.datas)  # integer optima late, per class
        self.flowed: list[int] = []  # classes given time flows of their own, in order
        self.overspent = [0] * len(self.data.datas)  # integer optima over a battery
        self.energy_flowed: list[int] = []  # classes given energy flows, in order
        self.probe_cap_s: float | None = None  # the cap of the probe LP being solved
        self.probes = 0
        self.probe_opt: Any = None  # the probes' own HiGHS (see probing)
        self.walk: WalkCutWatch | None = None  # the walk LP over the cuts, once started
        self.walk_stopped = False  # the integer solve running was stopped for it
        self.solving: Branch | None = None  # the branch of the integer solve running
        self.walk_stops = 0  # integer solves stopped for it
        self.fixing: RootFixing | None = None  # legs fixed by the root's reduced costs
        # Legs at an upper bound of 0 in every branch (barred, or fixed at the root), and
        # those at 0 now (with the fixings of the branch solved last).
        self.shut = np.array([var.ub == 0 for var in self.legs], dtype=bool)
        self.at_zero = self.shut.copy()

    @property
    def time_flows(self) -> bool:
        """Whether the model holds the deadlines as time flows."""
        return self.model.component("deadline_15d_flows") is not None

    # ----- bounds -----------------------------------------------------------------------
    def bound_s(self, solving: Branch | None = None, dual_s: float = -math.inf) -> float:
        """max(root bound, least branch bound); inf when every branch is closed empty.
        With the branch ``solving`` now and its solve's dual bound so far ``dual_s``,
        the bound that gives."""
        least = min(max(b.bound_s, dual_s) if b is solving else b.bound_s
                    for b in self.branches)
        return max(self.root_bound, least)

    def _proven_s(self, solving: Branch | None = None, dual_s: float = -math.inf) -> float:
        # With barred legs the model holds only the plans below ``below_s``: its bound
        # says that every plan costs at least the smaller of the two.
        return min(self.bound_s(solving, dual_s), self.below_s)

    def _report_bound(self, source: str) -> None:
        bound = self._proven_s()
        if math.isfinite(bound):
            self.ctx.raise_bound(bound, source)
        if self.walk is not None:
            self.walk.floor(bound)

    def _reached(self, branch: Branch) -> bool:
        return self.ctx.routes is not None and proves(branch.bound_s, self.ctx.value_s)

    # ----- LPs --------------------------------------------------------------------------
    def set_relaxed(self, relaxed: bool) -> None:
        """Leg variables in [0, 1] (``relaxed``) or binary."""
        domain = pyo.UnitInterval if relaxed else pyo.Binary
        for var in self.model.x.values():
            var.domain = domain

    def lp_with_cuts(self, fewest: int, most: int, rounds: int = LP_CUT_ROUNDS,
                     budget: TimeBudget | None = None, opt: Any = None) -> float | None:
        """Solve the LP of route counts ``fewest..most`` with every violated
        connectivity cut (at most ``rounds`` separation rounds, within ``budget``,
        by default the solve's, with the persistent solver ``opt``, by default the
        loop's); returns its bound (inf: infeasible; None: stopped early)."""
        budget = budget or self.ctx.budget
        opt = opt or self.opt
        self.model.routes_min.set_value(fewest)
        self.model.routes_max.set_value(most)
        self.set_relaxed(True)
        opt.config.warmstart = False
        value = None
        try:
            for _ in range(rounds):
                res = solve_appsi(opt, self.model, budget, mip=False)
                if res.termination_condition == TerminationCondition.infeasible:
                    return math.inf
                if res.termination_condition != TerminationCondition.optimal:
                    budget.check()
                    return value
                value = float(res.best_objective_bound)
                if not self._separate_lp(primal_values(opt, res, self.legs)):
                    break
        except TimeUp:
            self._keep_lp_bound(fewest, most, value)
            raise
        return value

    def _separate_lp(self, values: np.ndarray) -> int:
        """Add the connectivity cuts the LP solution ``values`` (the legs in the order
        of ``model.A``) breaks (and for ``makespan`` the route-time cuts); once it
        breaks none, the energy cuts. Returns how many."""
        sets = violated_sets(self.model, self.ctx.instance.n, values)
        class_sets = violated_class_sets(self.model, self.data, values)
        for tasks in sets:
            cut_into(self.model, tasks)
        for c, nodes, t in class_sets:
            class_cut(self.model, c, nodes, t)
        added = len(sets) + len(class_sets) + self._separate_route_time(values)
        if not added:
            added = self.energy.separate(values)
        if not added and self.battery_count is not None:
            added = self.battery_count.separate(values)
        self.cuts += added
        return added

    def _separate_route_time(self, values: np.ndarray) -> int:
        """Makespan: the route-time cuts the LP solution breaks, with the best plan's
        makespan as the cap (a hair above it, so that float noise in the legs' sums
        never cuts off a plan as good)."""
        if self.route_time is None or self.ctx.routes is None:
            return 0
        if self.probe_cap_s is not None:
            return self.route_time.separate(values, self.probe_cap_s,
                                            self.model.route_time_probe_cuts)
        cap_s = self.ctx.value_s + OPTIMALITY_RTOL * max(1.0, self.ctx.value_s)
        return self.route_time.separate(values, cap_s)

    @contextmanager
    def probing(self) -> Iterator[None]:
        """The scope of the cap probes (:mod:`mdcopt.models.arcs.cap_probes`): they
        solve in a HiGHS of their own, and the connectivity cuts they add are removed
        after them, so that the loop's solver sees the model as it was: the integer
        solve after the probes is the one without them, started later. (With those
        cuts kept it was another search, whose outcome changed both ways: makespan,
        seed 0, 600 s, the uniform cell not proven against 237 s without probes, the
        clustered one proven in 500 s against 2.93 %.)"""
        last = max(self.model.subtour_cuts, default=0)
        self.probe_opt = exact_highs()
        try:
            yield
        finally:
            self.probe_opt = None
            for key in [k for k in self.model.subtour_cuts if k > last]:
                del self.model.subtour_cuts[key]

    def probe_lp(self, cap_s: float, budget: TimeBudget) -> float | None:
        """Within :meth:`probing`: the root LP with the route-time cuts at ``cap_s``,
        within ``budget``; its value (inf: infeasible; None: stopped early). Its
        route-time cuts are removed after it (they cut off plans above ``cap_s``)."""
        assert self.probe_opt is not None, "probe_lp runs within probing()"
        self.probe_cap_s = cap_s
        try:
            return self.lp_with_cuts(1, self.ctx.instance.m, budget=budget, opt=self.probe_opt)
        finally:
            self.probe_cap_s = None
            self.model.route_time_probe_cuts.clear()

    def _keep_lp_bound(self, fewest: int, most: int, value: float | None) -> None:
        """The last complete round's bound of an LP the time limit stopped: proven for
        route counts ``fewest..most`` (the root's when that is every count)."""
        if value is None:
            return
        if self.probe_cap_s is not None:  # the probe's cuts hold for plans within its cap
            value = min(value, self.probe_cap_s)
        for branch in self.branches:
            if fewest <= branch.fewest and branch.most <= most:
                branch.bound_s = max(branch.bound_s, value)
        if fewest <= 1 and most >= self.ctx.instance.m:
            self.root_bound = max(self.root_bound, value)
        self._report_bound("arc LP (stopped)")

    def root(self) -> None:
        """Step 1: the LP over every number of routes."""
        started = self.ctx.budget.elapsed_s()
        value = self.lp_with_cuts(1, self.ctx.instance.m)
        if value is None:
            return
        self.raise_root(value, "arc root LP")
        self._fix_by_reduced_costs()
        if self._deadlines_may_bind() and not self.ctx.gap_closed:
            self._try_time_flows(value, self.ctx.budget.elapsed_s() - started)
        self.probes = probe_caps(self)

    def raise_root(self, value: float, source: str) -> None:
        """Take ``value``, proven for every number of routes, as the root bound."""
        self.root_bound = max(self.root_bound, value)
        for branch in self.branches:
            branch.bound_s = max(branch.bound_s, value)
        self._report_bound(source)

    def _fix_by_reduced_costs(self) -> None:
        """Fix to 0 the legs whose reduced cost in the root LP just solved exceeds the
        gap between it and the best plan (for ``avg`` on the real legs), and keep the
        reduced costs to fix more when a better plan comes (:meth:`_fix_below`)."""
        ctx = self.ctx
        if ctx.routes is None or ctx.shortened or ctx.objective != "avg":
            return
        lp = lp_reduced_costs(self.opt, self.legs)
        if lp is not None:
            self.fixing = RootFixing(*lp, fixed=np.zeros(len(self.legs), dtype=bool))
            self._fix_below(ctx.value_s)

    def _fix_below(self, upper_s: float) -> None:
        """Fix the legs that no plan worth at most ``upper_s`` flies. By LP duality a
        plan is worth at least the root LP's value plus the reduced cost of any leg it
        flies; so the model keeps every plan worth at most ``upper_s``, and its bound
        holds below that value (``below_s``, as for the legs :func:`_bar` bars;
        ``paper/exact.md``, section 4)."""
        fixing = self.fixing
        assert fixing is not None
        new = self._shut_legs(fixing.value_s, fixing.reduced, upper_s, ~self.shut)
        fixing.fixed |= new
        fixing.upper_s = upper_s
        self.shut |= new

    def _shut_legs(self, value_s: float, reduced: np.ndarray, upper_s: float,
                   among: np.ndarray) -> np.ndarray:
        """Give an upper bound of 0 to the legs of ``among`` (a mask) whose reduced cost
        (in an LP of value ``value_s``) exceeds the gap to ``upper_s``; returns them."""
        room = upper_s - value_s + FIXING_RTOL * max(1.0, upper_s)
        new = (reduced > room) & among
        self._shut(new, upper_s)
        return new

    def _shut(self, new: np.ndarray, upper_s: float) -> None:
        """Give the legs of ``new`` (a mask) an upper bound of 0: no plan worth at most
        ``upper_s`` flies them."""
        for i in np.flatnonzero(new).tolist():
            self.legs[i].setub(0)
        self.at_zero |= new
        if new.any():
            self.below_s = min(self.below_s, upper_s)

    def _enter(self, branch: Branch) -> None:
        """Set the legs at 0 to those of every branch and ``branch``'s own."""
        want = self.shut if branch.fixed is None else self.shut | branch.fixed
        for i in np.flatnonzero(want != self.at_zero).tolist():
            self.legs[i].setub(0 if want[i] else None)
        self.at_zero = want.copy()

    def _fix_branch(self, branch: Branch) -> None:
        """Fix the legs whose reduced cost in the branch's LP just solved exceeds its gap
        to the best plan: as at the root (:meth:`_fix_below`), for the branch's plans."""
        if self.fixing is None or self.ctx.routes is None:
            return  # no fixing at the root (makespan, shortened legs), none here
        lp = lp_reduced_costs(self.opt, self.legs)
        if lp is not None:
            new = self._shut_legs(*lp, self.ctx.value_s, ~self.at_zero)
            branch.fixed = new if branch.fixed is None else branch.fixed | new

    @property
    def fixed(self) -> int:
        """Legs fixed to 0 by the root LP's reduced costs."""
        return 0 if self.fixing is None else int(self.fixing.fixed.sum())

    @property
    def branch_fixed(self) -> int:
        """The most legs a branch's own LP fixed."""
        return max((int(b.fixed.sum()) for b in self.branches if b.fixed is not None),
                   default=0)

    def _deadlines_may_bind(self) -> bool:
        """Whether a deadline can bind, and the best plan (if any) finishes close
        enough to the deadlines for the time flows to be worth their trial."""
        datas, routes = self.data.datas, self.ctx.routes
        if not any(cd.timed for cd in datas):
            return False
        return routes is None or deadlines_bind(datas, self.data.classes, routes,
                                                TIME_FLOW_BINDING_SHARE)

    def _try_time_flows(self, without: float, root_s: float) -> None:
        """Keep the deadlines as time flows (:func:`add_time_flows`) where they lift the
        root LP by at least :data:`TIME_FLOW_GAP_SHARE` of its gap to the best plan (by
        anything when there is no plan yet): there the deadlines bind, and the flows
        spare the integer solves their late routes; elsewhere they only slow every
        solve (``paper/exact.md``, section 4). The trial LP gets no more time than
        the root LP took (``root_s``, at least :data:`TIME_FLOW_TRIAL_MIN_S`) and at
        most :data:`TIME_FLOW_TRIAL_SHARE` of the time left."""
        add_time_flows(self.model, self.data)
        trial = self.ctx.budget.share(min(max(root_s, TIME_FLOW_TRIAL_MIN_S),
                                          TIME_FLOW_TRIAL_SHARE * self.ctx.budget.left_s()))
        try:
            # In a solver of its own: the loop's persistent one never sees flows that are
            # dropped (taking thousands of rows out of it again takes longer than the LP).
            value = self.lp_with_cuts(1, self.ctx.instance.m, rounds=1, budget=trial,
                                      opt=exact_highs())
        except TimeUp:
            if self.ctx.budget.expired:
                raise
            value = None
        keep = False
        if value is not None:
            self.raise_root(value, "arc root LP with time flows")  # proven either way
            lift = value - without
            keep = lift > 0 if self.ctx.routes is None else (
                lift >= TIME_FLOW_GAP_SHARE * (self.ctx.value_s - without))
        if not keep:
            self.model.del_component(self.model.deadline_15d_flows)

    # ----- branches ---------------------------------------------------------------------
    def step(self) -> bool:
        """One round on the open branch with the lowest bound; False when none is open."""
        if self._walk_cuts_due():
            self._start_walk_cuts()
        self._take_walk_cuts()
        if self.fixing is not None and self.ctx.value_s < self.fixing.upper_s:
            self._fix_below(self.ctx.value_s)  # a better plan: more legs can go
        for branch in self.branches:
            if not branch.closed and self._reached(branch):
                branch.closed = True
        open_ = [b for b in self.branches if not b.closed and not b.given_up]
        if not open_:
            return False
        # Every branch's LP first (cheap next to an integer solve, and each lifts the
        # bound of its branch above the root's), then the lowest branch's integer model.
        fresh = [b for b in open_ if not b.lp_solved]
        branch = fresh[0] if fresh else min(open_, key=lambda b: (b.bound_s, b.fewest))
        self._enter(branch)
        value = self.lp_with_cuts(branch.fewest, branch.most)
        if value is None:
            branch.failures += 1
            return True
        branch.lp_solved = True
        branch.bound_s = max(branch.bound_s, value)
        if math.isinf(value):
            branch.closed = True
        self._report_bound("arc branch LP")
        if not branch.closed and not self._reached(branch):
            self._fix_branch(branch)
            if not fresh:
                self._integer(branch)
        return True

    def _walk_cuts_due(self) -> bool:
        """Whether the walk LP over the cuts is to start now: once, for the mean with a
        plan on real legs, no drops, :data:`WALK_CUTS_LEFT_S` left, and where its run
        is possible (a second core)."""
        ctx = self.ctx
        return not (self.walk is not None or ctx.objective != "avg" or ctx.routes is None
                    or ctx.shortened or ctx.allow_drop or ctx.gap_closed
                    or ctx.budget.left_s() < WALK_CUTS_LEFT_S or not WALK_CUTS_RUN.possible())

    def _start_walk_cuts(self) -> None:
        """Start the walk LP over the model's cuts, with the time left; its rounds stop
        once its LP falls to the loop's bound (it could not lift it then)."""
        ctx = self.ctx
        job = walk_cut_job(ctx, self.model, self.data, ctx.budget.left_s(), ctx.bound_s)
        self.walk = WalkCutWatch(WALK_CUTS_RUN(job), WALK_CUTS_POLL_S, ctx.note)
        ctx.stats["arc_walk_cut_started_s"] = ctx.budget.elapsed_s()

    def _walk_lifts(self, event: Any) -> bool:
        """An interrupt condition of the integer solves: the walk LP has ended with a
        bound above the solve's own, which the solve would only climb to, on legs the
        walk LP bars. Looks at its run, and tells it the bound the loop has with this
        solve's so far, every :data:`WALK_CUTS_POLL_S` at most."""
        if self.walk is None:  # most solves: no walk LP, nothing to read from the poll
            return False
        dual = mip_dual_bound(event)
        if dual is None:
            return False
        if not self.walk.due():
            return self.walk_stopped
        self.walk.floor(self._proven_s(self.solving, dual))
        found = self.walk.result()
        if found is not None and found.bound_s > dual:
            self.walk_stopped = True
        return self.walk_stopped

    def _take_walk_cuts(self) -> None:
        """The walk LP's bound, proven for every number of routes, becomes the root's;
        the legs it bars go to 0 in every branch."""
        found = None if self.walk is None else self.walk.take()
        if found is None:
            return
        ctx = self.ctx
        self.raise_root(found.bound_s, "walk LP with the arc model's cuts")
        index = self.model.leg_index
        new = np.zeros(len(self.legs), dtype=bool)
        for c, legs in found.barred:
            mine = (index.cls == c) & (index.tail != DEPOT) & (index.head != DEPOT)
            new[mine] = legs[index.tail[mine] - 1, index.head[mine] - 1]
        new &= ~self.shut
        self._shut(new, found.below_s)
        self.shut |= new
        taken_s = ctx.budget.elapsed_s()
        ctx.stats.update(arc_walk_cut_bound_s=found.bound_s,
                         arc_walk_cut_barred=int(new.sum()), arc_walk_cut_taken_s=taken_s)
        stopped = ", the integer solve running then stopped" if self.walk_stopped else ""
        ctx.note(f"walk LP with the arc model's cuts: bound {found.bound_s:.6f} at "
                 f"{taken_s:.1f} s, {int(new.sum())} more legs barred{stopped}")

    def _integer(self, branch: Branch) -> None:
        self.set_relaxed(False)
        incumbent = self.ctx.routes
        fits = None if incumbent is None else sum(1 for r in incumbent if r)
        if incumbent is not None and fits is not None and branch.fewest <= fits <= branch.most:
            set_plan(self.model, self.data, incumbent)
            self.opt.config.warmstart = True
        if self.found is None:
            self.found = ImprovingSolutions(self.opt, self.legs)
            self.stop = BoundStop(self.opt)
            highs = getattr(self.opt, "_solver_model", None)
            if highs is not None:
                interrupt_conditions(highs).append(self._walk_lifts)
        self.found.take()
        self.walk_stopped = False
        self.solving = branch
        try:
            res = self._solve_to_the_best_plan()
        finally:
            self.solving = None
        self.rounds += 1
        if res.best_objective_bound is not None and math.isfinite(res.best_objective_bound):
            branch.bound_s = max(branch.bound_s, float(res.best_objective_bound))
        status = res.termination_condition
        if status == TerminationCondition.infeasible:
            branch.bound_s, branch.closed = math.inf, True
        elif status == TerminationCondition.optimal:
            self._separate(branch, res)
        else:  # stopped: the solutions it found on the way may still be plans
            self.cuts += self._recorded(set())
        # Before the budget's check: a solve the time limit stopped has proved its bound too.
        self._report_bound("arc branch MIP")
        if status not in (TerminationCondition.infeasible, TerminationCondition.optimal):
            self.ctx.budget.check()
            if self._reached(branch):  # the stop ended it: closed in step()
                self.stopped += 1
            elif self.walk_stopped:
                self.walk_stops += 1
            else:
                branch.failures += 1  # not stopped for the walk LP: a failure

    def _solve_to_the_best_plan(self) -> Any:
        """The integer solve, stopped once its bound proves the best plan optimal within
        the branch (:class:`BoundStop`): HiGHS would go on to the branch's own optimum,
        which no longer matters (``paper/exact.md``, section 4)."""
        assert self.stop is not None
        if self.ctx.routes is not None:
            self.stop.at_least = proving_bound(self.ctx.value_s)
        try:
            return solve_appsi(self.opt, self.model, self.ctx.budget, mip=True)
        finally:
            self.stop.at_least = math.inf

    def _separate(self, branch: Branch, res: Any) -> None:
        """Cuts for the final and the recorded solutions; a solution that breaks none
        is a plan (the final one is then optimal within its branch)."""
        res.solution_loader.load_vars()
        routes, loops = read_solution(self.model, self.data)
        seen: set[tuple[int, ...]] = set()
        added = solution_cuts(self.model, self.data, routes, loops, seen)
        if not added:
            plan = plan_of(self.ctx.instance, self.data, routes)
            self.ctx.offer(plan, "arc model")
            optimum = plan_cost_s(self.data, self.ctx.objective, plan)
            branch.bound_s, branch.closed = max(branch.bound_s, optimum), True
        elif not any(loops):
            self._repair(plan_of(self.ctx.instance, self.data, routes))
        if added:
            self._flow_late_classes(routes)
            self._flow_overspent_classes(routes)
        self.cuts += added + self._recorded(seen)

    def _flow_late_classes(self, routes: list[list[list[int]]]) -> None:
        """A class with a late route in :data:`LATE_SOLUTIONS` integer optima gets its
        deadlines as time flows (:func:`add_time_flows` on it alone): from then on no
        solution is late in it, instead of one order at a time cut off. The root's
        flows of every class make them needless."""
        if self.time_flows:
            return
        for c in _due(self.data.datas, routes, _late, self.late, self.flowed, LATE_SOLUTIONS):
            add_time_flows(self.model, self.data, classes=[c])
            self.flowed.append(c)

    def _flow_overspent_classes(self, routes: list[list[list[int]]]) -> None:
        """For ``avg`` on real legs with :data:`ENERGY_FLOWS_LEFT_S` left, a class with
        a route over its battery in :data:`OVERSPENT_SOLUTIONS` integer optima gets its
        battery as energy flows (:func:`add_energy_flows` on it alone): from then on no
        solution overflies it, instead of one task set at a time cut off."""
        ctx = self.ctx
        if (ctx.objective != "avg" or ctx.shortened
                or ctx.budget.left_s() < ENERGY_FLOWS_LEFT_S):
            return
        for c in _due(self.data.datas, routes, overspent, self.overspent, self.energy_flowed,
                      OVERSPENT_SOLUTIONS):
            add_energy_flows(self.model, self.data, classes=[c])
            self.energy_flowed.append(c)
            ctx.note(f"arc model: class {c}'s battery as energy flows from "
                     f"{ctx.budget.elapsed_s():.1f} s (over it in {self.overspent[c]} "
                     "integer optima)")

    def _repair(self, late: list[list[int]]) -> None:
        """PyVRP's search for :data:`REPAIR_S`, from an integer solution that serves
        every task on routes but breaks a limit (mostly a deadline), for ``avg``
        where that solution costs less than the best plan; its plan is offered. After
        :data:`REPAIR_FAILURES` searches in a row that find no better plan, no more."""
        ctx = self.ctx
        if (ctx.objective != "avg" or ctx.shortened or ctx.routes is None
                or self.repair_failures >= REPAIR_FAILURES
                or plan_cost_s(self.data, "avg", late) >= ctx.value_s):
            return
        from mdcopt.models.pyvrp_search import pyvrp_routes

        routes = pyvrp_routes(ctx.instance, ctx.budget.share(REPAIR_S), initial=late,
                              counted=True)
        self.repairs += 1
        if ctx.offer(routes, "PyVRP from the arc model's solution"):
            self.repair_failures = 0
        else:
            self.repair_failures += 1

    def _recorded(self, seen: set[tuple[int, ...]]) -> int:
        """Cuts for the improving solutions HiGHS reported during the last solve; those
        that break none are plans, offered. Returns how many cuts were added."""
        assert self.found is not None
        added = 0
        for values in self.found.take():
            other = recorded_solution(self.model, self.data, self.arcs, values)
            if other is None:
                continue
            new = solution_cuts(self.model, self.data, *other, seen)
            if not new and not any(other[1]):  # per class, its loops: none
                self.ctx.offer(plan_of(self.ctx.instance, self.data, other[0]),
                               "arc model, improving solution")
            added += new
        return added

    def close(self) -> None:
        """End the walk LP's run if it is still going."""
        if self.walk is not None:
            self.walk.close()

    def outcome(self) -> Outcome:
        """Closed when every branch is; infeasible when they all closed without a plan."""
        self.ctx.stats.update(arc_integer_solves=self.rounds, arc_cuts=self.cuts,
                              arc_stopped_at_plan=self.stopped,
                              arc_walk_cut_stops=self.walk_stops,
                              arc_fixed_legs=self.fixed,
                              arc_branch_fixed_legs=self.branch_fixed,
                              arc_deadline_cuts=len(self.model.deadline_15d_cuts),
                              arc_energy_cuts=len(self.model.energy_15c_cuts),
                              arc_battery_count_cuts=len(self.model.battery_15c_count_cuts),
                              arc_route_time_cuts=len(self.model.route_time_cuts),
                              arc_cap_probes=self.probes,
                              arc_repairs=self.repairs,
                              arc_time_flows=self.time_flows,
                              arc_flowed_classes=list(self.flowed),
                              arc_energy_flowed_classes=list(self.energy_flowed))
        if not all(b.closed for b in self.branches):
            return Outcome()
        if self.ctx.routes is None:
            return Outcome(closed=True, infeasible="no plan serves every task within the "
                           "limits (every branch of the arc model closed)")
        return Outcome(closed=True)


def _late(cd: ClassData, route: list[int]) -> bool:
    return first_late(cd, route) is not None


def _due(datas: list[ClassData], routes: list[list[list[int]]],
         breaks: Callable[[ClassData, list[int]], bool], counts: list[int],
         flowed: list[int], after: int) -> list[int]:
    """Count, per class not yet in ``flowed``, an integer optimum whose routes
    (``routes``, per class) break a limit (``breaks``); returns the classes whose
    count has reached ``after``."""
    due = []
    for c, class_routes in enumerate(routes):
        if c in flowed or not any(breaks(datas[c], r) for r in class_routes):
            continue
        counts[c] += 1
        if counts[c] >= after:
            due.append(c)
    return due


def _add_route_count(model: pyo.ConcreteModel, data: ArcModelData, m: int) -> None:
    flown = sum(model.x[arc] for c in range(len(data.datas)) for arc in model.out_of[c, DEPOT])
    model.routes_min = pyo.Param(initialize=0, mutable=True, doc="routes in the branch, min")
    model.routes_max = pyo.Param(initialize=m, mutable=True, doc="routes in the branch, max")
    model.route_count = pyo.Constraint(
        expr=pyo.inequality(model.routes_min, flown, model.routes_max),
        doc="the branch's number of routes")


def _bar(model: pyo.ConcreteModel, ctx: SolveContext) -> float:
    """Give the legs in ``ctx.barred`` an upper bound of 0; returns the value below
    which the model still holds every plan (inf: nothing barred). The arc model's
    classes are the context's for ``avg`` (:func:`arc_classes`)."""
    if ctx.barred is None or ctx.objective != "avg":
        return math.inf
    for c, legs in enumerate(ctx.barred.legs):
        for a, b in np.argwhere(legs).tolist():
            model.x[c, a + 1, b + 1].setub(0)
    return ctx.barred.below_s


def solve_arcs(ctx: SolveContext) -> Outcome:
    """The arc model (see the module docstring) within the context's budget; plans
    and bounds go to ``ctx``, the best plan there is its incumbent."""
    loop = ArcLoop(ctx)
    try:
        loop.root()
        while loop.step():
            pass
    except TimeUp:
        pass
    finally:
        loop.close()
    outcome = loop.outcome()
    ctx.note(f"arc model: {loop.rounds} integer solves ({loop.stopped} stopped at the best "
             f"plan), {loop.cuts} cuts, {loop.fixed} of {len(loop.legs)} legs fixed by the "
             f"root's reduced costs (up to {loop.branch_fixed} more in a branch)")
    return outcome
