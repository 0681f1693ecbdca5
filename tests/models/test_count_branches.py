"""Branches on the route counts: every plan is in one branch, a branch's bound and
room hold for its plans, and the tree with the enumeration in its branches never passes
the optimum and proves it."""

from __future__ import annotations

import itertools
from types import SimpleNamespace

import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import class_data, uav_classes
from mdcopt.models.context import SolveContext
from mdcopt.models.routes import time_bound
from mdcopt.models.routes.count_branches import count_branches
from mdcopt.models.routes.time_bound import _threshold, bar_legs, timed_bound, timed_rounds
from mdcopt.models.routes.walk_lp import RouteCounts, WalkLP, dual_bound

from .test_cap_cover import _instance
from .test_time_bound import _cases, _truth, _worse_start


def _inside(counts: RouteCounts, flown: tuple[int, ...]) -> bool:
    return all(f <= k <= u for f, k, u in zip(counts.fewest, flown, counts.most, strict=True))


@given(most=st.lists(st.integers(0, 3), min_size=1, max_size=4), data=st.data())
def test_split_puts_every_count_in_one_branch(most, data):
    fewest = [data.draw(st.integers(0, u)) for u in most]
    splittable = [c for c, (f, u) in enumerate(zip(fewest, most, strict=True)) if f < u]
    assume(splittable)
    counts = RouteCounts(tuple(fewest), tuple(most))
    every, fewer = counts.split(data.draw(st.sampled_from(splittable)))
    for flown in itertools.product(*(range(f, u + 1) for f, u in zip(fewest, most, strict=True))):
        assert _inside(every, flown) + _inside(fewer, flown) == 1


def _plans(n: int, routes: list[tuple[int, frozenset[int], float]], counts: RouteCounts):
    """Every set of routes that serves each of the n tasks once, within the counts."""
    for k in range(sum(counts.most) + 1):
        for pick in itertools.combinations(range(len(routes)), k):
            served = [j for r in pick for j in routes[r][1]]
            flown = tuple(sum(routes[r][0] == c for r in pick) for c in range(len(counts.most)))
            if sorted(served) == list(range(n)) and _inside(counts, flown):
                yield [routes[r] for r in pick]


@settings(max_examples=150, deadline=None)
@given(seed=st.integers(0, 10**6), sizes=st.sampled_from([(1, 1), (2, 1), (1, 1, 1), (2,)]),
       data=st.data())
def test_count_bound_and_room_hold_for_every_plan_of_the_branch(seed, sizes, data):
    # Claimed (walk_lp.dual_bound, time_bound._threshold): for any duals, mu of either
    # sign, the bound is at most every plan of the branch, and a plan below a target
    # flies only routes within the room of their class.
    rng = np.random.default_rng(seed)
    n, classes = 4, len(sizes)
    routes = [(int(rng.integers(classes)),
               frozenset(rng.choice(n, size=int(rng.integers(1, n + 1)), replace=False).tolist()),
               float(rng.uniform(1.0, 10.0))) for _ in range(8)]
    fewest = tuple(data.draw(st.integers(0, s)) for s in sizes)
    most = tuple(data.draw(st.integers(f, s)) for f, s in zip(fewest, sizes, strict=True))
    counts = RouteCounts(fewest, most)
    pi, mu = rng.normal(2.0, 2.0, n), rng.normal(0.0, 3.0, classes)
    reduced = [cost - pi[list(tasks)].sum() - mu[c] for c, tasks, cost in routes]
    least = [min((r for (c, _, _), r in zip(routes, reduced, strict=True) if c == k),
                 default=np.inf) for k in range(classes)]
    bound = dual_bound(pi, mu, counts, least)
    costs = [sum(cost for _, _, cost in plan) for plan in _plans(n, routes, counts)]
    assume(costs)
    assert bound <= min(costs) + 1e-9
    below = bound + float(rng.uniform(0.0, 2.0)) * (max(costs) - bound + 1.0)
    rounds = SimpleNamespace(duals=(SimpleNamespace(mu=mu), least), best=bound,
                             route_counts=counts)
    for plan in _plans(n, routes, counts):
        if sum(cost for _, _, cost in plan) < below:
            for c, tasks, cost in plan:
                assert cost - pi[list(tasks)].sum() - mu[c] <= _threshold(below, rounds, c)


def test_a_branch_lp_asking_for_a_route_it_has_not_stays_feasible():
    # The class rows' phantom routes: asked for a route of a class with no walk yet,
    # the LP pays the price of a task left out instead of being infeasible.
    lp = WalkLP(2, [1, 1], 100.0, TimeBudget(30))
    lp.add(0, np.array([0, 1]), 5.0)
    lp.set_counts(RouteCounts((0, 1), (1, 1)))
    value, duals = lp.solve_duals()
    assert value == pytest.approx(105.0)
    assert duals.mu[1] == pytest.approx(100.0)  # a row that asks for routes: not clipped
    assert lp.usage().tolist() == pytest.approx([1.0, 1.0])
    lp.set_counts(RouteCounts((0, 0), (1, 1)))
    assert lp.solve_duals()[0] == pytest.approx(5.0)


def _flown(plan: list[list[int]], classes: list[list[int]]) -> tuple[int, ...]:
    return tuple(sum(1 for i in uavs if plan[i]) for uavs in classes)


def _grown(start_ctx: SolveContext):
    classes = uav_classes(start_ctx.instance)
    datas = [class_data(start_ctx.instance, c) for c in classes]
    rounds = timed_rounds(start_ctx, classes, datas)
    bounded = bar_legs(start_ctx, datas, rounds)
    tree = count_branches(start_ctx, datas, rounds, [(b.c, b.walks) for b in bounded])
    return classes, tree


def _starts():
    for kind, seed in _cases():
        optimum, plan = _truth(kind, seed)
        ctx = SolveContext.create(_instance(kind, seed), "avg", 30.0)
        assert ctx.offer(plan, "the optimum")
        yield optimum, plan, ctx
        worse = _worse_start(kind, seed, optimum)
        if worse is not None:
            yield optimum, plan, worse


def test_the_tree_keeps_the_optimum_in_an_open_branch_below_it():
    # Every branch the tree closed holds no plan below the best one, so from a worse
    # plan the optimum's counts are in an open branch whose bound is at most the
    # optimum; and the solve's bound never passes the optimum. Not vacuous: the tree
    # splits on several instances.
    split = 0
    for optimum, plan, ctx in _starts():
        classes, tree = _grown(ctx)
        assert ctx.bound_s <= optimum * (1 + 1e-9) + 1e-9
        split += tree.solved > 0
        if ctx.value_s > optimum * (1 + 1e-6):
            holding = [b for b in tree.open if _inside(b.counts, _flown(plan, classes))]
            assert len(holding) == 1
            assert holding[0].bound_s <= optimum * (1 + 1e-9) + 1e-9
    assert split >= 5


def test_enumeration_in_the_branches_proves_the_optimum_from_a_worse_plan(monkeypatch):
    # With the enumeration made to run in the branches wherever the tree split (the
    # solver does so where they lift its bound enough), it finds the optimum from a
    # worse plan and proves it, each branch with its own duals, room and counts.
    monkeypatch.setattr(time_bound, "BRANCH_LIFT_SHARE", 0.0)
    in_branches: list[bool] = []
    enumerate_better = time_bound.enumerate_better

    def spy(ctx, classes, datas, rounds, bounded):
        in_branches.append(rounds.counts is not None)
        return enumerate_better(ctx, classes, datas, rounds, bounded)

    monkeypatch.setattr(time_bound, "enumerate_better", spy)
    proven = 0
    for kind, seed in _cases():
        optimum, _ = _truth(kind, seed)
        ctx = _worse_start(kind, seed, optimum)
        if ctx is None:
            continue
        in_branches.clear()
        classes = uav_classes(ctx.instance)
        timed_bound(ctx, classes, [class_data(ctx.instance, c) for c in classes])
        assert ctx.bound_s <= optimum * (1 + 1e-9) + 1e-9
        if ctx.gap_closed and any(in_branches):
            assert ctx.value_s == pytest.approx(optimum, rel=1e-9)
            proven += 1
    assert proven >= 3
