"""Cap covers: the grid's ng-walks bound every route within the cap, and the certificate
never proves a cap that a plan meets."""

from __future__ import annotations

import dataclasses
import functools
import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.instance import Instance
from mdcopt.models.classes import (
    ClassData,
    class_data,
    route_cost_s,
    route_usable,
    uav_classes,
)
from mdcopt.models.context import SolveContext
from mdcopt.models.routes.cap_cover import CapCover, route_cap_probes
from mdcopt.models.routes.cap_walks import CapWalks, least_leg_s
from mdcopt.models.routes.ng import NgRelaxation

from .brute_force import brute_force
from .test_arc_cuts import shared_depot
from .test_exact import tiny


def _instance(kind: str, seed: int) -> Instance:
    return shared_depot(seed) if kind == "shared" else tiny(seed, n_max=6)


@functools.cache
def _makespan_truth(kind: str, seed: int) -> tuple[float, list[list[int]]] | None:
    return brute_force(_instance(kind, seed), "makespan")


def _routes_within(data, cap_s: float) -> list[list[int]]:
    """Every elementary route of the class (local indices) that keeps its limits,
    battery aside, and finishes within ``cap_s``."""
    free = dataclasses.replace(data, battery_j=float("inf"), battery_cap_j=float("inf"))
    out = []
    for size in range(1, data.size + 1):
        for route in itertools.permutations(range(data.size), size):
            local = list(route)
            if route_usable(free, local) and route_cost_s(data, local) <= cap_s:
                out.append(local)
    return out


def random_walks(kind: str, seed: int, ratio: float, grid: float, ng_size: int,
                 dual_seed: int, dual_high: float
                 ) -> tuple[ClassData, float, np.ndarray, float, CapWalks] | None:
    """The first class of a test instance (2-6 tasks), a cap ``ratio`` times half its
    longest single-task route per task, random duals and its walks on a grid of
    ``grid`` times the shortest leg (None for a class of another size)."""
    instance = _instance(kind, seed)
    data = class_data(instance, uav_classes(instance)[0])
    if data.size < 2 or data.size > 6:
        return None
    longest = max(route_cost_s(data, [b]) for b in range(data.size))
    cap_s = ratio * longest * data.size / 2
    rng = np.random.default_rng(dual_seed)
    duals, mu = rng.uniform(-5, dual_high, data.size), float(-rng.uniform(0, 30))
    walks = CapWalks(data, NgRelaxation(data, ng_size), cap_s, grid * least_leg_s(data))
    return data, cap_s, duals, mu, walks


@settings(max_examples=60, deadline=None)
@given(kind=st.sampled_from(["shared", "tiny"]), seed=st.integers(0, 9),
       ratio=st.floats(0.2, 1.2), grid=st.sampled_from([1.0, 0.3, 0.05]),
       ng_size=st.integers(1, 6), dual_seed=st.integers(0, 1000))
def test_walks_bound_every_route_within_the_cap(kind, seed, ratio, grid, ng_size, dual_seed):
    # Claimed (cap_walks): the DP's least reduced cost is at most that of every
    # elementary route within the cap, for any duals, on any grid.
    drawn = random_walks(kind, seed, ratio, grid, ng_size, dual_seed, 20.0)
    if drawn is None:
        return
    data, cap_s, duals, mu, walks = drawn
    least = walks.least(duals, mu)
    truth = [-duals[r].sum() - mu for r in _routes_within(data, cap_s)]
    if truth:
        assert least.min() <= min(truth) + 1e-9
    # The walks it returns are walks of the class: a first leg from the depot, then
    # allowed legs, at the reduced cost it reported.
    for walk in walks.walks(least, 10, below=np.inf):
        assert data.out_ok[walk[0]]
        assert all(data.leg_ok[a, b] for a, b in itertools.pairwise(walk))


@settings(max_examples=40, deadline=None)
@given(kind=st.sampled_from(["shared", "tiny"]), seed=st.integers(0, 9),
       over=st.floats(0.0, 0.3), grid=st.sampled_from([1.0, 0.2]))
def test_certificate_never_proves_a_cap_a_plan_meets(kind, seed, over, grid):
    # A plan within T satisfies every row of the cover LP with nothing left out, so no
    # certificate can hold at T >= the optimum.
    truth = _makespan_truth(kind, seed)
    if truth is None:
        return
    cover = _cover_of(_instance(kind, seed), grid)
    ctx = SolveContext.create(_instance(kind, seed), "makespan", 30.0)
    assert not cover.probe(truth[0] * (1 + over), ctx.instance.n, ctx.budget).proven


def _cover_of(instance: Instance, grid: float, ng_size: int = 6) -> CapCover:
    classes = uav_classes(instance)
    datas = [class_data(instance, c) for c in classes]
    step_s = grid * min(least_leg_s(d) for d in datas)
    ngs = [NgRelaxation(d, ng_size) if d.size else None for d in datas]
    return CapCover(classes, datas, ngs, step_s)


def test_certificates_prove_caps_below_the_optimum():
    # Not vacuous: at 97 % of the optimum, the fine grid proves most caps.
    proven = tried = 0
    for kind, seed in itertools.product(["shared", "tiny"], range(10)):
        truth = _makespan_truth(kind, seed)
        if truth is None:
            continue
        instance = _instance(kind, seed)
        ctx = SolveContext.create(instance, "makespan", 30.0)
        tried += 1
        proven += _cover_of(instance, 0.1).probe(0.97 * truth[0], instance.n, ctx.budget).proven
    assert tried >= 10 and proven >= tried // 2


def test_probes_raise_the_bound_and_stay_below_the_optimum():
    # From a plan above the optimum (the exhaustive search's for the mean), the
    # bisection raises the bound and never passes the optimum.
    raised = 0
    for seed in range(8):
        truth = _makespan_truth("shared", seed)
        avg = brute_force(shared_depot(seed), "avg")
        if truth is None or avg is None:
            continue
        ctx = SolveContext.create(shared_depot(seed), "makespan", 30.0)
        assert ctx.offer(avg[1], "the optimum of avg")
        ctx.raise_bound(0.5 * truth[0], "a low bound")
        assert route_cap_probes(ctx) > 0
        raised += ctx.bound_s > 0.5 * truth[0]
        assert ctx.bound_s <= truth[0] * (1 + 1e-9)
    assert raised >= 4


def test_probes_need_a_plan_and_the_makespan():
    instance = shared_depot(0)
    ctx = SolveContext.create(instance, "avg", 30.0)
    assert route_cap_probes(ctx) == 0
    ctx = SolveContext.create(instance, "makespan", 30.0)
    assert route_cap_probes(ctx) == 0  # no plan yet: nothing to bisect below


def test_grid_step_longer_than_a_leg_is_refused():
    data = class_data(shared_depot(0), [0])
    with pytest.raises(ValueError, match="grid step"):
        CapWalks(data, NgRelaxation(data, 3), 100.0, 2 * least_leg_s(data))


def test_integer_cover_finds_better_plans_the_evaluator_accepts():
    # At the incumbent's own makespan the LP covers every task; among its walks the
    # integer cover finds plans, and every one it returns is a plan the evaluator
    # scores below the incumbent.
    from mdcopt.evaluator import evaluate
    from mdcopt.plan import Plan

    found = 0
    for seed in range(8):
        instance = shared_depot(seed)
        truth, avg = _makespan_truth("shared", seed), brute_force(instance, "avg")
        if truth is None or avg is None:
            continue
        ctx = SolveContext.create(instance, "makespan", 30.0)
        assert ctx.offer(avg[1], "the optimum of avg")
        cover = _cover_of(instance, 0.2)
        probe = cover.probe(ctx.value_s, instance.n, ctx.budget)
        assert not probe.proven
        plan = cover.plan_from(probe.walks, ctx.value_s, instance.n, instance.m,
                               ctx.solver, ctx.budget)
        if plan is None:
            continue
        scored = evaluate(instance, Plan.from_indices(instance, plan), objective="makespan")
        assert scored.feasible and scored.objective_s < ctx.value_s
        assert scored.objective_s >= truth[0] * (1 - 1e-9)
        found += 1
    assert found >= 2


def test_a_leg_of_no_time_gets_no_grid_and_no_claim():
    # Two tasks at one point with no transmission: a move of no time, which the grid
    # cannot step; the probes do not run rather than run on a wrong grid.
    from ..conftest import make_instance

    instance = make_instance([(0.0, 0.0)], [(300.0, 0.0, 0.0), (300.0, 0.0, 0.0),
                                            (0.0, 400.0, 2.0)])
    ctx = SolveContext.create(instance, "makespan", 30.0)
    assert ctx.offer([[0, 1, 2]], "by hand")
    assert route_cap_probes(ctx) == 0
    assert any("grid" in note for note in ctx.notes)
