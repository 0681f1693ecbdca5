"""The timed route bound: its walks bound every route within the horizon at the mean's
reduced costs, and its bound never passes the optimum."""

from __future__ import annotations

import dataclasses
import functools
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.models.classes import class_data, route_cost_s, uav_classes
from mdcopt.models.context import SolveContext
from mdcopt.models.routes import time_bound
from mdcopt.models.routes.cap_walks import CapWalks, least_leg_s
from mdcopt.models.routes.ng import NgRelaxation
from mdcopt.models.routes.time_bound import (
    bar_legs,
    enumerate_below,
    enumerate_better,
    route_time_bound,
    timed_bound,
    timed_rounds,
)
from mdcopt.models.routing import heuristic_start

from .brute_force import brute_force
from .test_arc_cuts import shared_depot
from .test_cap_cover import _instance, _routes_within, random_walks


@functools.cache
def _truth(kind: str, seed: int, objective: str = "avg"
           ) -> tuple[float, list[list[int]]] | None:
    return brute_force(_instance(kind, seed), objective)


@settings(max_examples=60, deadline=None)
@given(kind=st.sampled_from(["shared", "tiny"]), seed=st.integers(0, 9),
       ratio=st.floats(0.2, 1.2), grid=st.sampled_from([1.0, 0.3, 0.05]),
       ng_size=st.integers(1, 6), weight=st.floats(0.05, 2.0), dual_seed=st.integers(0, 1000))
def test_timed_walks_bound_every_route_within_the_horizon(kind, seed, ratio, grid, ng_size,
                                                          weight, dual_seed):
    # Claimed (cap_walks): with a weight on the time, the DP's least reduced cost is at
    # most ``weight * time - duals - mu`` of every elementary route within the cap.
    drawn = random_walks(kind, seed, ratio, grid, ng_size, dual_seed, 60.0)
    if drawn is None:
        return
    data, cap_s, duals, mu, walks = drawn
    least = walks.least(duals, mu, weight=weight)
    truth = [weight * route_cost_s(data, r) - duals[r].sum() - mu
             for r in _routes_within(data, cap_s)]
    if truth:
        assert least.min() <= min(truth) + 1e-9
    # Each walk it returns costs what the DP charged it: the legs' real times.
    for walk in walks.walks(least, 10, below=np.inf):
        real = weight * route_cost_s(data, walk) - duals[walk].sum() - mu
        assert np.isclose(least[walk[-1]], real, rtol=0, atol=1e-9).any()


@settings(max_examples=40, deadline=None)
@given(kind=st.sampled_from(["shared", "tiny"]), seed=st.integers(0, 9),
       grid=st.sampled_from([1.0, 0.3, 0.05]), weight=st.floats(0.05, 2.0),
       dual_seed=st.integers(0, 1000))
def test_timed_walks_cost_exactly_what_the_routes_cost(kind, seed, grid, weight, dual_seed):
    # With no limit to round (no deadline, a cap above every route) and a memory of
    # every task, the grid's walks are the routes, at their real times: the DP's
    # least reduced cost is that of the best route, not below it. (Legs charged at
    # their grid times, rounded down, would fall below it.)
    drawn = random_walks(kind, seed, 50.0, grid, 6, dual_seed, 60.0)
    if drawn is None:
        return
    data, cap_s, duals, mu, _ = drawn
    free = dataclasses.replace(data, finish_cap_s=np.full(data.size, np.inf))
    walks = CapWalks(free, NgRelaxation(free, free.size), cap_s, grid * least_leg_s(free))
    truth = [weight * route_cost_s(free, r) - duals[r].sum() - mu
             for r in _routes_within(free, cap_s)]
    assert truth
    assert walks.least(duals, mu, weight=weight).min() == pytest.approx(min(truth), abs=1e-9)


def _bound_from(kind: str, seed: int, start: list[list[int]]) -> tuple[float | None, float]:
    instance = _instance(kind, seed)
    ctx = SolveContext.create(instance, "avg", 30.0)
    assert ctx.offer(start, "a plan")
    classes = uav_classes(instance)
    return timed_bound(ctx, classes, [class_data(instance, c) for c in classes]), ctx.value_s


def _cases() -> list[tuple[str, int]]:
    return [(k, s) for k, s in itertools.product(["shared", "tiny"], range(10))
            if _truth(k, s) is not None]


def test_bound_never_passes_the_optimum():
    # From the mean's optimum and from a worse plan (the makespan's optimum, whose
    # horizon m x its mean is longer), the bound stays at most the optimum.
    checked = 0
    for kind, seed in _cases():
        optimum, plan = _truth(kind, seed)
        starts = [plan]
        other = _truth(kind, seed, "makespan")
        if other is not None:
            starts.append(other[1])
        for start in starts:
            bound, _ = _bound_from(kind, seed, start)
            assert bound is not None
            assert bound <= optimum * (1 + 1e-9) + 1e-9
            checked += 1
    assert checked >= 20


def test_bound_is_close_to_the_optimum_where_deadlines_bite():
    # Not vacuous: on most instances the bound is within 5 % of the optimum.
    close = 0
    cases = _cases()
    for kind, seed in cases:
        optimum, plan = _truth(kind, seed)
        bound, _ = _bound_from(kind, seed, plan)
        close += bound >= 0.95 * optimum
    assert len(cases) >= 10 and close >= 0.7 * len(cases)


def test_bound_runs_for_the_mean_with_a_plan_only():
    instance = shared_depot(1)
    assert route_time_bound(SolveContext.create(instance, "avg", 30.0)) is None
    ctx = SolveContext.create(instance, "makespan", 30.0)
    ctx.offer(brute_force(instance, "makespan")[1], "the optimum")
    assert route_time_bound(ctx) is None


@settings(max_examples=40, deadline=None)
@given(kind=st.sampled_from(["shared", "tiny"]), seed=st.integers(0, 9),
       ratio=st.floats(0.3, 1.2), grid=st.sampled_from([1.0, 0.3]),
       ng_size=st.integers(1, 6), weight=st.floats(0.05, 2.0), dual_seed=st.integers(0, 1000))
def test_leg_least_bounds_every_route_through_the_leg(kind, seed, ratio, grid, ng_size,
                                                      weight, dual_seed):
    # Claimed (cap_walks.leg_least): per leg, at most the reduced cost of every
    # elementary route within the cap that flies it.
    drawn = random_walks(kind, seed, ratio, grid, ng_size, dual_seed, 60.0)
    if drawn is None:
        return
    data, cap_s, duals, mu, walks = drawn
    through = walks.leg_least(duals, mu, weight, walks.ahead(duals, mu, weight))
    for route in _routes_within(data, cap_s):
        reduced = weight * route_cost_s(data, route) - duals[route].sum() - mu
        for a, b in itertools.pairwise(route):
            assert through[a, b] <= reduced + 1e-9


def test_barred_legs_are_not_flown_by_a_better_plan():
    # From a plan above the optimum (the makespan's optimum), the legs the bound bars
    # are flown by no plan below it: not by the mean's optimum.
    barred = checked = 0
    for kind, seed in _cases():
        optimum, plan = _truth(kind, seed)
        other = _truth(kind, seed, "makespan")
        if other is None:
            continue
        instance = _instance(kind, seed)
        ctx = SolveContext.create(instance, "avg", 30.0)
        assert ctx.offer(other[1], "a worse plan")
        if not ctx.value_s > optimum * (1 + 1e-9):
            continue
        classes = uav_classes(instance)
        datas = [class_data(instance, c) for c in classes]
        rounds = timed_rounds(ctx, classes, datas)
        bar_legs(ctx, datas, rounds)
        assert ctx.barred is not None and rounds.duals is not None
        checked += 1
        # Every route that could be in a plan below the best one (its reduced cost
        # within the room the bound leaves) flies no barred leg.
        at, least = rounds.duals
        pi, mu = at.pi, at.mu
        room = ctx.value_s - rounds.best
        for c, data in enumerate(datas):
            for route in _routes_within(data, np.inf):
                reduced = (route_cost_s(data, route) / instance.m
                           - pi[data.tasks[route]].sum() - mu[c])
                if reduced - min(0.0, least[c]) <= room:
                    assert not any(ctx.barred.legs[c][a, b]
                                   for a, b in itertools.pairwise(route))
        for c, uavs in enumerate(classes):
            local = datas[c].local_of()
            for i in uavs:
                for a, b in itertools.pairwise(plan[i]):
                    assert not ctx.barred.legs[c][local[a], local[b]]
        barred += sum(int(legs.sum()) for legs in ctx.barred.legs)
    print(checked, barred)
    assert checked >= 3 and barred > 0  # not vacuous


def _worse_start(kind: str, seed: int, optimum: float) -> SolveContext | None:
    """A context whose best plan is above the mean's optimum: the makespan's optimum,
    or else SC-MDC-TA-strict's plan (None: both are optimal for the mean too)."""
    instance = _instance(kind, seed)
    other = _truth(kind, seed, "makespan")
    for start in (None if other is None else other[1], heuristic_start(instance)):
        ctx = SolveContext.create(instance, "avg", 30.0)
        if ctx.offer(start, "a worse plan") and ctx.value_s > optimum * (1 + 1e-6):
            return ctx
    return None


def _bounded_starts():
    """Per instance with a plan above the mean's optimum: the optimum, and the context
    with its classes, timed LP rounds and barred legs."""
    for kind, seed in _cases():
        optimum, _ = _truth(kind, seed)
        ctx = _worse_start(kind, seed, optimum)
        if ctx is None:
            continue
        classes = uav_classes(ctx.instance)
        datas = [class_data(ctx.instance, c) for c in classes]
        rounds = timed_rounds(ctx, classes, datas)
        yield optimum, ctx, classes, datas, rounds, bar_legs(ctx, datas, rounds)


def test_enumeration_finds_and_proves_the_optimum_from_a_worse_plan():
    # From a plan above the optimum (the integer cover of the walks left out), the
    # enumeration over the legs not barred finds the optimum and proves it.
    proven = 0
    for optimum, ctx, classes, datas, rounds, bounded in _bounded_starts():
        if enumerate_better(ctx, classes, datas, rounds, bounded):
            proven += 1
            assert ctx.value_s == pytest.approx(optimum, rel=1e-9)
            assert ctx.plan_source == "timed route enumeration"
        assert ctx.bound_s <= optimum * (1 + 1e-9)
    assert proven >= 8


def test_enumeration_below_a_target_bounds_or_proves():
    # Below a target under the optimum, the enumeration proves no plan optimal and
    # raises the bound to the target at most; below one between the optimum and the
    # best plan, it finds the optimum and proves it.
    raised = proven = 0
    for optimum, ctx, classes, datas, rounds, bounded in _bounded_starts():
        if rounds.best >= optimum * (1 - 1e-6):
            continue
        low = (rounds.best + optimum) / 2
        assert enumerate_below(ctx, classes, datas, rounds, bounded, low) == "raised"
        assert ctx.bound_s <= low * (1 + 1e-9)
        raised += ctx.bound_s >= low * (1 - 1e-9)
        high = (optimum + ctx.value_s) / 2
        assert enumerate_below(ctx, classes, datas, rounds, bounded, high) == "proven"
        assert ctx.value_s == pytest.approx(optimum, rel=1e-9)
        proven += 1
    assert raised >= 3 and proven >= 3


def test_enumeration_stopped_at_its_limit_still_raises_the_bound(monkeypatch):
    # With a label limit too small for the whole gap, the climb stops short of a proof
    # but keeps the targets it reached: the bound rises, never past the optimum.
    raised = 0
    for optimum, ctx, classes, datas, rounds, bounded in _bounded_starts():
        monkeypatch.setattr(time_bound, "ENUMERATION_LABELS", 10)
        before = ctx.bound_s
        enumerate_better(ctx, classes, datas, rounds, bounded)
        monkeypatch.undo()
        assert ctx.bound_s <= optimum * (1 + 1e-9)
        raised += ctx.bound_s > before and not ctx.gap_closed
    assert raised >= 2


def test_enumeration_past_its_route_limit_stops_and_claims_nothing(monkeypatch):
    # The master's route limit is the module's own: past it the enumeration stops
    # without a master, so neither the bound nor the plan moves.
    stopped = 0
    for _, ctx, classes, datas, rounds, bounded in _bounded_starts():
        monkeypatch.setattr(time_bound, "ENUMERATION_COLUMNS", 0)
        before = (ctx.bound_s, ctx.value_s)
        outcome = enumerate_below(ctx, classes, datas, rounds, bounded, ctx.value_s)
        monkeypatch.undo()
        assert outcome in ("enumeration stopped", "proven")
        stopped += outcome == "enumeration stopped"
        if outcome == "enumeration stopped":
            assert (ctx.bound_s, ctx.value_s) == before
    assert stopped >= 3
