"""The route model's solve: column generation, enumeration within the gap, integer master.

1. Column generation over the master LP (:class:`MasterLP`) with one
   :class:`ClassPricer` per class gives the LP bound LB; every round whose pricing
   is exact gives Lasdon's bound on the way.
2. Every route of a plan better than the best known one (or, with no plan, than the
   largest objective any plan can have) has reduced cost at most UB - LB at the final
   duals. Enumerating all of them and solving the integer master over them proves the
   optimum, or, if that master has no solution, that no plan exists.
3. If the enumeration is too large, the cheapest routes by reduced cost often hold a
   better plan, which shrinks the gap for another try.

Everything reported goes into the :class:`SolveContext`; plans are scored there by
the evaluator. The master's units include ``drop_cost`` per unserved task.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from mdcopt.feasibility import drop_cost_s, plan_cap_s
from mdcopt.models.budget import TimeUp
from mdcopt.models.classes import ClassData, class_data, uav_classes
from mdcopt.models.context import Outcome, SolveContext
from mdcopt.models.routes.labeling import LabelLimit, PricingQuery, Route, route_of
from mdcopt.models.routes.master import MasterLP, Slot, solve_master
from mdcopt.models.routes.pricer import ClassPricer
from mdcopt.tolerances import COMPARE_ATOL, proves

ENUMERATION_COLUMNS = 300_000
"""Routes an enumeration may return before the integer master would be too large."""


@dataclass
class RouteModel:
    """The route model of one solve: slots, class pricers, the master LP."""

    ctx: SolveContext
    slots: list[Slot]
    datas: list[ClassData]
    pricers: list[ClassPricer]
    lp: MasterLP
    drop_cost: float
    drop: bool

    @classmethod
    def build(cls, ctx: SolveContext, drop: bool) -> RouteModel:
        """Classes, pricers (the subset tables are built here) and the LP with the
        single-task routes and the incumbent's routes as first columns."""
        instance = ctx.instance
        classes = uav_classes(instance)
        datas = [class_data(instance, c, ctx.shortened) for c in classes]
        pricers = [ClassPricer(d, k, ctx.budget) for k, d in enumerate(datas)]
        for c, p in zip(classes, pricers, strict=True):
            ctx.note(f"class {c[0] + 1}: {p.data.size} tasks, {p.method}")
        if ctx.objective == "makespan":
            slots = [Slot(k, (i,)) for k, c in enumerate(classes) for i in c]
        else:
            slots = [Slot(k, tuple(c)) for k, c in enumerate(classes)]
        drop_cost = drop_cost_s(instance)
        lp = MasterLP(instance.n, slots, instance.m, ctx.objective, drop_cost, ctx.budget)
        model = cls(ctx, slots, datas, pricers, lp, drop_cost, drop)
        for s, slot in enumerate(slots):
            data = datas[slot.cls]
            for b in np.flatnonzero(data.out_ok).tolist():
                model._add(s, route_of(data, slot.cls, [b]))
        for s, route in model.incumbent_columns():
            model._add(s, route)
        return model

    def _add(self, slot: int, route: Route) -> bool:
        return self.lp.add(slot, route, np.asarray(route.tasks))

    # ----- plans in the master's terms --------------------------------------------------
    def incumbent_columns(self) -> list[tuple[int, Route]]:
        """The best plan's routes as (slot, route)."""
        if self.ctx.routes is None:
            return []
        slot_of = {i: s for s, sl in enumerate(self.slots) for i in sl.uavs}
        out = []
        for i, tasks in enumerate(self.ctx.routes):
            if tasks:
                s = slot_of[i]
                data = self.datas[self.slots[s].cls]
                local = data.local_of()
                out.append((s, route_of(data, self.slots[s].cls, [local[j] for j in tasks])))
        return out

    def upper_master(self) -> float:
        """The best plan's value in the master's units, or, without a plan, a value
        above every plan that serves every task."""
        if self.ctx.routes is None:
            return plan_cap_s(self.ctx.instance) + 1.0
        return self.ctx.value_s + self.drop_cost * self.ctx.unserved

    def routes_of(self, columns: list[tuple[int, Route]], chosen: list[int]
                  ) -> list[list[int]]:
        """A plan (task indices per UAV) from chosen columns."""
        routes: list[list[int]] = [[] for _ in range(self.ctx.instance.m)]
        used = {s: 0 for s in range(len(self.slots))}
        for r in chosen:
            s, route = columns[r]
            routes[self.slots[s].uavs[used[s]]] = list(route.tasks)
            used[s] += 1
        return routes

    # ----- the steps --------------------------------------------------------------------
    def column_generation(self) -> float | None:
        """Price until no route has negative reduced cost; returns the LP bound (master
        units) if it converged, else None. Lasdon's bound goes to the context every
        round whose pricing was complete."""
        while True:
            lp_value, pi, mu, weights = self.lp.solve()
            self.ctx.stats["cg_iterations"] = self.ctx.stats.get("cg_iterations", 0) + 1
            added, lasdon = 0, lp_value
            for s, slot in enumerate(self.slots):
                pricer = self.pricers[slot.cls]
                query = PricingQuery(pi[pricer.data.tasks], float(mu[s]), float(weights[s]))
                found = pricer.price(query, self.ctx.budget)
                lasdon += len(slot.uavs) * min(0.0, found[0][0] if found else 0.0)
                added += sum(self._add(s, route) for _, route in found)
            if not self.drop:
                self.ctx.raise_bound(lasdon, "route LP, Lasdon")
            if not added:
                self.ctx.stats["columns"] = len(self.lp.columns)
                if not self.drop:  # with drops the LP bounds the master's own units
                    self.ctx.stats["lp_bound_s"] = lp_value
                return lp_value

    def enumerate(self, gap: float, limit: int | None = None) -> list[tuple[int, Route]]:
        """Every route with reduced cost at most ``gap`` at the final duals; with
        ``limit``, only the ``limit`` cheapest of each table class (no proof)."""
        _, pi, mu, weights = self.lp.solve()
        upper = self.upper_master()
        max_cost = upper if self.ctx.objective == "makespan" else math.inf
        out: list[tuple[int, Route]] = []
        for s, slot in enumerate(self.slots):
            pricer = self.pricers[slot.cls]
            query = PricingQuery(pi[pricer.data.tasks], float(mu[s]), float(weights[s]),
                                 threshold=gap + 1e-9 * max(1.0, upper),
                                 max_cost_s=max_cost + COMPARE_ATOL)
            found = pricer.enumerate(query, self.ctx.budget, limit)
            out.extend((s, route) for route in found)
            if limit is None and len(out) > ENUMERATION_COLUMNS:
                raise LabelLimit(f"more than {ENUMERATION_COLUMNS} routes within the gap")
        return out

    def integer_master(self, columns: list[tuple[int, Route]], share_s: float = math.inf
                       ) -> tuple[bool, bool]:
        """Solve the integer master over ``columns`` (with the incumbent's) in at most
        ``share_s`` of the budget; offers its plan. Returns (optimal, infeasible)."""
        columns, warm = with_incumbent(columns, self.incumbent_columns())
        budget = self.ctx.budget.share(share_s)
        solution = solve_master(self.ctx.instance.n, self.ctx.instance.m, self.slots, columns,
                                self.ctx.objective, self.drop_cost if self.drop else None,
                                warm, self.ctx.solver, budget)
        if solution.chosen is not None:
            self.ctx.offer(self.routes_of(columns, solution.chosen), "route master")
        return solution.status.optimal, solution.status.infeasible


def with_incumbent(columns: list[tuple[int, Route]], incumbent: list[tuple[int, Route]]
                   ) -> tuple[list[tuple[int, Route]], list[int] | None]:
    """The usable columns (for one (slot, task set), the cheapest route) with the
    incumbent's among them, and the incumbent's column indices (None without one)."""
    best: dict[tuple[int, int], tuple[int, Route]] = {}
    for s, r in [*columns, *incumbent]:
        key = (s, r.mask)
        if r.usable and (key not in best or r.cost_s < best[key][1].cost_s):
            best[key] = (s, r)
    merged = list(best.values())
    if not incumbent:
        return merged, None
    index = {(s, r.mask): k for k, (s, r) in enumerate(merged)}
    return merged, [index[s, r.mask] for s, r in incumbent]


def solve_routes(ctx: SolveContext, drop: bool) -> Outcome:
    """The route model (see the module docstring) within the context's budget."""
    try:
        model = RouteModel.build(ctx, drop)
        lower = model.column_generation()
    except TimeUp:
        ctx.note("route model: time up in column generation")
        return Outcome()
    if lower is None:
        return Outcome()
    if not drop:
        ctx.raise_bound(lower, "route LP")
    try:
        return _prove(model, lower)
    except TimeUp:
        ctx.note("route model: time up in the enumeration or the master")
        return Outcome()


def _prove(model: RouteModel, lower: float) -> Outcome:
    """Steps 2 and 3 of the module docstring."""
    ctx = model.ctx
    # The master over the routes generated so far often beats OR-Tools (or finds a plan
    # where it found none); a better upper bound shrinks the enumeration.
    columns = list(model.lp.columns)
    model.integer_master(columns, share_s=min(10.0, 0.2 * ctx.budget.left_s()))
    for attempt in range(4):
        upper = model.upper_master()
        if ctx.routes is not None and proves(lower, upper):
            return Outcome(closed=True)
        try:
            enumerated = model.enumerate(upper - lower)
        except LabelLimit as exc:
            if attempt == 3:
                ctx.note(f"route enumeration stopped: {exc}")
                break
            cheapest = model.enumerate(upper - lower,
                                       limit=ENUMERATION_COLUMNS // (4 * len(model.slots)))
            before = model.upper_master()
            model.integer_master(columns + cheapest, share_s=min(10.0, 0.2 * ctx.budget.left_s()))
            if not model.upper_master() < before - 1e-9 * max(1.0, before):
                ctx.note(f"route enumeration stopped: {exc}; no better plan among the "
                         "cheapest routes")
                break
            continue
        ctx.stats["enumerated"] = len(enumerated)
        optimal, infeasible = model.integer_master(columns + enumerated)
        if infeasible and ctx.routes is None and not model.drop:
            return Outcome(closed=True, infeasible="no set of feasible routes serves every "
                           "task (route enumeration complete)")
        return Outcome(closed=optimal)
    # Without a complete enumeration, the master over the generated routes gives a plan
    # but proves nothing.
    model.integer_master(columns)
    return Outcome()
