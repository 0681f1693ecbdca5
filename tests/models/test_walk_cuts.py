"""The walk LP over the arc model's cuts: its leg rows price walks as its columns say,
its bound never passes the optimum, the legs it bars are flown by no better plan, it
gives the same beside the loop as in line, and the arc loop runs it once without
changing what it proves."""

from __future__ import annotations

import contextlib
import dataclasses
import itertools
import math
import os
import time
from types import SimpleNamespace

import highspy
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.models.arcs import driver
from mdcopt.models.arcs.driver import ArcLoop, solve_arcs
from mdcopt.models.arcs.walk_cut_run import (
    BesideRun,
    InlineRun,
    WalkCutWatch,
    child_niceness,
    read_floor,
)
from mdcopt.models.arcs.walk_cuts import (
    ROW_FAMILIES,
    WalkCutBound,
    WalkCutJob,
    leg_rows,
    run_job,
    walk_cut_job,
)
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
        found = run_job(walk_cut_job(ctx, loop.model, loop.data, 30.0))
        assert found is not None
        assert found.bound_s <= optimum * (1 + 1e-9) + 1e-9
        assert found.below_s == pytest.approx(worse, rel=1e-12)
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
    """A context on a clock the test sets (``t[0]``), with a plan worse than the optimum."""
    instance = _instance("shared", 2)
    ctx = SolveContext.create(instance, "avg", limit_s)
    ctx.budget = TimeBudget(limit_s, clock=lambda: t[0])
    optimum, _ = _truth("shared", 2)
    worse = _worse_start("shared", 2, optimum)
    assert worse is not None and worse.routes is not None
    assert ctx.offer(worse.routes, "a worse plan")
    return ctx


def test_walk_lp_starts_once_with_enough_time_left(monkeypatch):
    monkeypatch.setattr(driver, "WALK_CUTS_RUN", InlineRun)
    t = [0.0]
    loop = ArcLoop(_context_at(t, 600.0))
    t[0] = 600.0 - driver.WALK_CUTS_LEFT_S - 1.0
    assert loop._walk_cuts_due()
    loop._start_walk_cuts()
    assert not loop._walk_cuts_due()  # once
    t[0] = 0.0
    short = ArcLoop(_context_at(t, 600.0))
    t[0] = 600.0 - driver.WALK_CUTS_LEFT_S + 1.0
    assert not short._walk_cuts_due()  # too little left: it would not end in time
    makespan = _context_at([0.0], 600.0)
    makespan.objective = "makespan"
    assert not ArcLoop(makespan)._walk_cuts_due()


def _found(bound_s: float) -> WalkCutBound:
    return WalkCutBound(bound_s, math.inf, [])


def _poll(dual: float | None) -> SimpleNamespace:
    """An interrupt callback's event: a MIP poll with this dual bound, or a simplex one."""
    kind = highspy.cb.HighsCallbackType
    return SimpleNamespace(
        callback_type=kind.kCallbackSimplexInterrupt if dual is None
        else kind.kCallbackMipInterrupt,
        data_out=SimpleNamespace(mip_dual_bound=0.0 if dual is None else dual))


class _Given:
    """A run that has ended with the given result."""

    failure = None

    def __init__(self, found: WalkCutBound):
        self.found = found

    def ready(self) -> bool:
        return True

    def take(self) -> WalkCutBound:
        return self.found

    def floor(self, bound_s: float) -> None:
        pass

    def close(self) -> None:
        pass


def test_integer_solve_stops_for_a_walk_bound_above_its_own():
    loop = ArcLoop(_context_at([0.0], 600.0))
    assert not loop._walk_lifts(_poll(5.0))  # nothing started
    loop.walk = WalkCutWatch(_Given(_found(10.0)), 0.0, loop.ctx.note)
    assert not loop._walk_lifts(_poll(None))  # a simplex poll carries no MIP bound
    assert not loop._walk_lifts(_poll(10.5))  # the solve knows more: let it run
    assert loop._walk_lifts(_poll(9.5)) and loop.walk_stopped
    loop._take_walk_cuts()
    assert loop.walk.result() is None and loop.root_bound == 10.0  # taken once
    assert loop.ctx.stats["arc_walk_cut_bound_s"] == 10.0


class _Floors(_Given):
    """A run still going that records the bounds the loop tells it."""

    def __init__(self):
        super().__init__(_found(0.0))
        self.floors: list[float] = []

    def ready(self) -> bool:
        return False

    def floor(self, bound_s: float) -> None:
        self.floors.append(bound_s)


def test_integer_solve_polls_tell_the_walk_lp_the_loop_bound_with_their_own():
    # The running solve's dual bound counts for its branch only: the loop's bound is
    # the least over the branches, and at most the value below which the bars hold.
    loop = ArcLoop(_context_at([0.0], 600.0))
    run = _Floors()
    loop.walk = WalkCutWatch(run, 0.0, loop.ctx.note)
    for branch, bound_s in zip(loop.branches, [math.inf, 8.0, 9.0], strict=False):
        branch.bound_s = bound_s
    loop.root_bound = 7.0
    loop.solving = loop.branches[1]
    loop._walk_lifts(_poll(8.5))
    assert run.floors[-1] == pytest.approx(min(8.5, *(b.bound_s for b in loop.branches[2:])))
    loop.below_s = 8.2
    loop._walk_lifts(_poll(8.5))
    assert run.floors[-1] == pytest.approx(8.2)
    loop.solving = None
    loop._report_bound("a test")
    assert run.floors[-1] == pytest.approx(min(8.0, 8.2, *(b.bound_s for b in loop.branches[2:])))


def test_walk_lp_gives_no_bound_once_the_loop_has_passed_its_lp():
    # Told a loop bound above its LP's value, the walk LP stops (no bound of its own
    # could pass it); told nothing, it gives the bound the run in line gives.
    job = _job()
    told = run_job(job, floor=lambda: math.inf)
    untold = run_job(job, floor=lambda: -math.inf)
    inline = InlineRun(job).take()
    assert told is None and untold is not None and inline is not None
    assert untold.bound_s == pytest.approx(inline.bound_s, rel=1e-9)


def test_run_beside_stops_at_the_loop_bound_it_is_told():
    beside = BesideRun(_job())
    try:
        beside.floor(1e12)  # read at the child's first round, long after this
        _wait(beside)
        found = beside.take()
    finally:
        beside.close()
    assert beside.failure is None and found is None
    assert read_floor(beside._floor) == -math.inf  # gone with its folder


class _LateRun(InlineRun):
    """The job run at once, but ready only at the ``late``-th look: as a run beside
    the loop whose result comes while an integer solve runs."""

    late = 3

    def __init__(self, job):
        super().__init__(job)
        self.looks = 0

    def ready(self) -> bool:
        self.looks += 1
        return self.looks >= self.late


@pytest.mark.parametrize("run", [InlineRun, _LateRun])
def test_solve_with_the_walk_lp_proves_the_brute_force_optimum(monkeypatch, run):
    # Started at once, the walk LP's bound and bars leave the loop's proofs as they were,
    # also where its result stops an integer solve.
    monkeypatch.setattr(driver, "WALK_CUTS_LEFT_S", 0.0)
    monkeypatch.setattr(driver, "WALK_CUTS_POLL_S", 0.0)
    monkeypatch.setattr(driver, "WALK_CUTS_RUN", run)
    ran = 0
    for optimum, _, ctx in _worse_starts():
        outcome = solve_arcs(ctx)
        assert outcome.closed
        assert ctx.value_s == pytest.approx(optimum, rel=1e-9)
        if "arc_walk_cut_bound_s" in ctx.stats:
            ran += 1
            assert ctx.stats["arc_walk_cut_bound_s"] <= optimum * (1 + 1e-9) + 1e-9
    assert ran >= 3


class _DuringRun:
    """A run whose result, a bound of the given value, comes while an integer solve runs."""

    failure = None

    def __init__(self, loop: ArcLoop, bound_s: float):
        self.bound_s, self.inside = bound_s, False
        solve = loop._solve_to_the_best_plan

        def watched():
            self.inside = True
            try:
                return solve()
            finally:
                self.inside = False

        loop._solve_to_the_best_plan = watched

    def ready(self) -> bool:
        return self.inside

    def take(self) -> WalkCutBound:
        return _found(self.bound_s)

    def floor(self, bound_s: float) -> None:
        pass

    def close(self) -> None:
        pass


def test_integer_solve_stopped_for_the_walk_lp_is_no_failure():
    # A walk LP result of the optimum's value (a valid bound) comes while the first
    # integer solve runs: that solve stops at its next MIP poll below it, is not
    # counted against its branch, and the loop still proves the optimum.
    stops = 0
    for optimum, _, ctx in _worse_starts():
        loop = ArcLoop(ctx)
        loop.root()
        if ctx.gap_closed:
            continue
        loop.walk = WalkCutWatch(_DuringRun(loop, optimum * (1 - 1e-12)), 0.0, ctx.note)
        with contextlib.suppress(TimeUp):
            while loop.step():
                pass
        stops += loop.walk_stops
        assert loop.outcome().closed
        assert all(b.failures == 0 for b in loop.branches)
        assert ctx.value_s == pytest.approx(optimum, rel=1e-9)
    assert stops >= 1


def _job() -> WalkCutJob:
    optimum, _ = _truth("shared", 2)
    ctx = _worse_start("shared", 2, optimum)
    assert ctx is not None
    loop = _loop_with_cuts(ctx)
    return walk_cut_job(ctx, loop.model, loop.data, 60.0)


def _wait(run: BesideRun, limit_s: float = 120.0) -> None:
    deadline = time.monotonic() + limit_s
    while not run.ready():
        assert time.monotonic() < deadline, "the child did not end"
        time.sleep(0.05)


def test_run_beside_gives_what_the_run_in_line_gives():
    job = _job()
    inline = InlineRun(job).take()
    beside = BesideRun(job)
    try:
        if hasattr(os, "getpriority"):  # below the loop, which keeps its share of the cores
            assert os.getpriority(os.PRIO_PROCESS, beside._child.pid) == child_niceness()
            assert child_niceness() > os.getpriority(os.PRIO_PROCESS, 0)
        _wait(beside)
        found = beside.take()
    finally:
        beside.close()
    assert beside.failure is None and inline is not None and found is not None
    assert found.bound_s == pytest.approx(inline.bound_s, rel=1e-9)
    assert [c for c, _ in found.barred] == [c for c, _ in inline.barred]
    for (_, a), (_, b) in zip(found.barred, inline.barred, strict=True):
        assert np.array_equal(a, b)


def test_run_beside_that_fails_says_why_and_one_closed_ends_its_child():
    job = _job()
    broken = BesideRun(dataclasses.replace(job, routes=[[0, 0], *job.routes[1:]]))
    try:
        _wait(broken)
        assert broken.take() is None
    finally:
        broken.close()
    assert broken.failure is not None and "SolverError" in broken.failure
    running = BesideRun(dataclasses.replace(job, share_s=600.0))
    folder = running._job.parent
    running.close()
    assert running.ready() and not folder.exists()
