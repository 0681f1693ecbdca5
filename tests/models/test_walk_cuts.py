"""The walk LP over the arc model's cuts: its leg rows price walks as its columns say,
its bound never passes the optimum, the legs it bars are flown by no better plan, and
the arc loop runs it once, late, without changing what it proves."""

from __future__ import annotations

import contextlib
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.models.arcs import driver
from mdcopt.models.arcs.driver import ArcLoop, solve_arcs
from mdcopt.models.arcs.walk_cuts import ROW_FAMILIES, leg_rows, walk_cut_bound
from mdcopt.models.budget import TimeBudget, TimeUp
from mdcopt.models.classes import class_data, route_cost_s, uav_classes
from mdcopt.models.context import SolveContext
from mdcopt.models.routes.ng import NgRelaxation
from mdcopt.models.routes.walk_lp import LegRows

from .test_cap_cover import _instance
from .test_time_bound import _cases, _truth, _worse_start


def _random_rows(rng: np.random.Generator, size: int, count: int) -> LegRows:
    """``count`` rows over random legs of one class of ``size`` tasks."""
    entries = int(rng.integers(1, 4 * count + 2))
    rows = rng.integers(0, count, entries)
    a, b = rng.integers(0, size + 1, entries), rng.integers(0, size + 1, entries)
    return LegRows(rng.uniform(-3, 0, count), rng.uniform(0, 3, count),
                   [(rows, a, b, rng.uniform(-2, 2, entries))])


@settings(max_examples=60, deadline=None)
@given(kind=st.sampled_from(["shared", "tiny"]), seed=st.integers(0, 9),
       rows_seed=st.integers(0, 10_000), length=st.integers(1, 8),
       weight=st.floats(0.05, 2.0))
def test_leg_prices_take_off_what_the_column_says(kind, seed, rows_seed, length, weight):
    # Claimed (walk_lp, ng): with the rows' duals y taken off the legs, a walk's
    # summed leg costs are its reduced cost ``weight c - sum pi - y . column``.
    instance = _instance(kind, seed)
    data = class_data(instance, uav_classes(instance)[0])
    rng = np.random.default_rng(rows_seed)
    rows = _random_rows(rng, data.size, int(rng.integers(1, 6)))
    y, duals = rng.uniform(-4, 4, rows.count), rng.uniform(-5, 20, data.size)
    walk = [int(b) for b in rng.integers(0, data.size, length)]
    start, arc, end = NgRelaxation(data, 2).leg_costs(duals, weight,
                                                      rows.prices(0, y, data.size))
    legs = [start[walk[0]], *(arc[a, b] for a, b in itertools.pairwise(walk)), end[walk[-1]]]
    if not np.all(np.isfinite(legs)):
        return  # a leg the class may not fly: no cost to compare
    column = rows.column(0, walk)
    expected = (weight * route_cost_s(data, walk) - duals[walk].sum()
                - sum(y[k] * v for k, v in column.items()))
    assert sum(legs) == pytest.approx(expected, abs=1e-9)


def test_rows_term_is_at_most_the_rows_of_any_point_within_them():
    # LegRows.term: y times any row activity within [lower, upper] is at least it.
    rng = np.random.default_rng(3)
    rows = _random_rows(rng, 4, 30)
    for _ in range(200):
        y = rng.uniform(-2, 2, rows.count) * (rng.random(rows.count) < 0.7)
        inside = rng.uniform(rows.lower, rows.upper)
        assert rows.term(y) <= float(y @ inside) + 1e-12
    one_sided = LegRows(np.array([-np.inf]), np.array([1.0]), rows.entries)
    assert one_sided.term(np.array([1.0])) == -np.inf  # a dual at a missing bound
    assert one_sided.term(np.array([-1.0])) == -1.0
    assert one_sided.term(np.array([0.0])) == 0.0


def _loop_with_cuts(ctx: SolveContext) -> ArcLoop:
    """The arc loop after its root and a few rounds (cuts of every family it finds)."""
    loop = ArcLoop(ctx)
    with contextlib.suppress(TimeUp):
        loop.root()
        for _ in range(4):
            if not loop.step():
                break
    return loop


def _worse_starts():
    """Per test instance with a plan above the mean's optimum: the optimum, its plan,
    and a context holding the worse plan."""
    for kind, seed in _cases():
        optimum, plan = _truth(kind, seed)
        ctx = _worse_start(kind, seed, optimum)
        if ctx is not None:
            yield optimum, plan, ctx


def test_bound_never_passes_the_optimum_and_bars_no_better_plan():
    # From a plan above the mean's optimum: the bound is at most the optimum, and no
    # route of the optimum flies a leg it bars.
    checked = rows = barred = 0
    for optimum, plan, ctx in _worse_starts():
        loop = _loop_with_cuts(ctx)
        if ctx.gap_closed:
            continue
        worse = ctx.value_s
        found = walk_cut_bound(ctx, loop.model, loop.data, 30.0)
        assert found is not None
        assert found.bound_s <= optimum * (1 + 1e-9) + 1e-9
        if worse > optimum * (1 + 1e-6):
            for c, legs in found.barred:
                local = loop.data.datas[c].local_of()
                for i in loop.data.classes[c]:
                    assert not any(legs[local[a], local[b]]
                                   for a, b in itertools.pairwise(plan[i]))
                barred += int(legs.sum())
        rows += leg_rows(loop.model, len(loop.data.datas)).count
        checked += 1
    assert checked >= 3 and rows > 0  # not vacuous
    print(checked, rows, barred)


def test_rows_are_the_families_every_plan_keeps():
    # The rows come from ROW_FAMILIES alone: not the branch's route count.
    instance = _instance("shared", 1)
    ctx = SolveContext.create(instance, "avg", 30.0)
    loop = _loop_with_cuts(ctx)
    expected = sum(sum(1 for con in loop.model.component(name).values() if con.active)
                   for name in ROW_FAMILIES if loop.model.component(name) is not None)
    assert leg_rows(loop.model, len(loop.data.datas)).count == expected > 0


def _context_at(t: list[float], limit_s: float) -> SolveContext:
    """A context on a clock the test sets (``t[0]``), with SC-MDC-TA-strict's plan."""
    instance = _instance("shared", 2)
    ctx = SolveContext.create(instance, "avg", limit_s)
    ctx.budget = TimeBudget(limit_s, clock=lambda: t[0])
    optimum, _ = _truth("shared", 2)
    worse = _worse_start("shared", 2, optimum)
    assert worse is not None and worse.routes is not None
    assert ctx.offer(worse.routes, "a worse plan")
    return ctx


def test_loop_cuts_the_integer_solve_short_for_the_walk_lp_only_when_it_will_run():
    t = [0.0]
    loop = ArcLoop(_context_at(t, 600.0))
    t[0] = 50.0
    assert not loop._walk_cuts_due(0.0)
    assert loop._integer_budget().left_s() == pytest.approx(driver.WALK_CUTS_AFTER_S - 50.0)
    t[0] = driver.WALK_CUTS_AFTER_S + 1.0
    assert loop._walk_cuts_due(0.0)
    assert loop._integer_budget() is loop.ctx.budget
    loop.walk_cuts_run = True
    assert not loop._walk_cuts_due(0.0)
    t[0] = 0.0
    short = ArcLoop(_context_at(t, driver.WALK_CUTS_AFTER_S + 100.0))
    t[0] = 50.0
    assert not short._walk_cuts_due(1e9)  # too little left at the time: never
    assert short._integer_budget() is short.ctx.budget


def test_solve_with_the_walk_lp_proves_the_brute_force_optimum(monkeypatch):
    # Run at once, the walk LP's bound and bars leave the loop's proofs as they were.
    monkeypatch.setattr(driver, "WALK_CUTS_AFTER_S", 0.0)
    monkeypatch.setattr(driver, "WALK_CUTS_LEFT_S", 0.0)
    ran = 0
    for optimum, _, ctx in _worse_starts():
        outcome = solve_arcs(ctx)
        assert outcome.closed
        assert ctx.value_s == pytest.approx(optimum, rel=1e-9)
        if "arc_walk_cut_bound_s" in ctx.stats:
            ran += 1
            assert ctx.stats["arc_walk_cut_bound_s"] <= optimum * (1 + 1e-9) + 1e-9
    assert ran >= 3
