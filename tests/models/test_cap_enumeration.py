"""The cap enumeration: a cap below the makespan's optimum is proven above it, one at
or above it gives the optimum, proven; the climb proves the optimum from a worse plan."""

from __future__ import annotations

import functools
import itertools

import pytest

from mdcopt.models.classes import class_data, uav_classes
from mdcopt.models.context import SolveContext
from mdcopt.models.routes import cap_enumeration
from mdcopt.models.routes.cap_cover import cover_of
from mdcopt.models.routes.cap_enumeration import (
    GRID,
    CountLP,
    route_cap_enumeration,
    settle_cap,
)
from mdcopt.models.routes.master import ENUMERATED_MASTER_RULES_OFF, solve_master
from mdcopt.models.routing import heuristic_start

from .brute_force import brute_force
from .test_cap_cover import _instance, _makespan_truth


def _cases() -> list[tuple[str, int]]:
    return [(k, s) for k, s in itertools.product(["shared", "tiny"], range(10))
            if _makespan_truth(k, s) is not None]


@functools.cache
def _avg_truth(kind: str, seed: int) -> tuple[float, list[list[int]]] | None:
    return brute_force(_instance(kind, seed), "avg")


def _start(kind: str, seed: int) -> SolveContext:
    """A makespan context from the mean's optimum, or else SC-MDC-TA-strict's plan
    (either may be the makespan's optimum)."""
    instance = _instance(kind, seed)
    ctx = SolveContext.create(instance, "makespan", 30.0)
    avg = _avg_truth(kind, seed)
    if not ctx.offer(None if avg is None else avg[1], "the mean's optimum"):
        ctx.offer(heuristic_start(instance), "SC-MDC-TA-strict")
    return ctx


def _settle(ctx: SolveContext, cap_s: float) -> str:
    classes = uav_classes(ctx.instance)
    datas = [class_data(ctx.instance, c) for c in classes]
    cover = cover_of(ctx, classes, datas, *GRID)
    assert cover is not None
    lp = CountLP.create(ctx, cover, ctx.budget)
    return settle_cap(ctx, cover, lp, cap_s, ctx.budget)


@pytest.mark.parametrize("ratio", [0.9, 0.99])
def test_a_cap_below_the_optimum_is_above_it(ratio):
    # Below the optimum no plan is within the cap: proven, and the bound stays below
    # the optimum.
    settled = 0
    for kind, seed in _cases():
        optimum, _ = _makespan_truth(kind, seed)
        ctx = _start(kind, seed)
        if ctx.routes is None:
            continue
        assert _settle(ctx, ratio * optimum) == "above"
        assert ratio * optimum * (1 - 1e-9) <= ctx.bound_s <= optimum * (1 + 1e-9)
        settled += 1
    assert settled >= 6


def test_a_cap_at_or_above_the_optimum_proves_it():
    # From a plan above the optimum (where the mean's optimum is), a cap between the
    # two finds the optimum and proves it; at the optimum itself too.
    proven = 0
    for kind, seed in _cases():
        optimum, _ = _makespan_truth(kind, seed)
        ctx = _start(kind, seed)
        if ctx.routes is None or not ctx.value_s > optimum * (1 + 1e-6):
            continue
        cap_s = (optimum + ctx.value_s) / 2
        assert _settle(ctx, cap_s) == "proven"
        assert ctx.value_s == pytest.approx(optimum, rel=1e-9)
        assert ctx.gap_closed and ctx.plan_source == "cap enumeration"
        proven += 1
    for kind, seed in _cases()[:6]:
        optimum, _ = _makespan_truth(kind, seed)
        ctx = _start(kind, seed)
        if ctx.routes is not None:
            assert _settle(ctx, optimum * (1 + 1e-9)) == "proven"
            assert ctx.value_s == pytest.approx(optimum, rel=1e-9)
    assert proven >= 3


def test_the_climb_proves_the_optimum_and_never_passes_it(monkeypatch):
    # The whole climb from SC-MDC-TA-strict's plan proves the brute-force optimum; with
    # a label limit that stops it, the bound it reaches stays at most the optimum.
    for kind, seed in _cases():
        optimum, _ = _makespan_truth(kind, seed)
        ctx = _start(kind, seed)
        if ctx.routes is None:
            continue
        assert route_cap_enumeration(ctx)
        assert ctx.value_s == pytest.approx(optimum, rel=1e-9) and ctx.gap_closed
    raised = 0
    monkeypatch.setattr(cap_enumeration, "ENUMERATION_LABELS", 10)
    for kind, seed in _cases():
        optimum, _ = _makespan_truth(kind, seed)
        ctx = _start(kind, seed)
        if ctx.routes is None:
            continue
        before = ctx.bound_s
        route_cap_enumeration(ctx)
        assert ctx.bound_s <= optimum * (1 + 1e-9)
        raised += ctx.bound_s > before and not ctx.gap_closed
    assert raised >= 1


def test_it_runs_for_the_makespan_with_a_plan_only():
    ctx = SolveContext.create(_instance("shared", 0), "avg", 30.0)
    ctx.offer(heuristic_start(ctx.instance), "SC-MDC-TA-strict")
    assert not route_cap_enumeration(ctx) and ctx.bound_s == float("-inf")
    empty = SolveContext.create(_instance("shared", 0), "makespan", 30.0)
    assert not route_cap_enumeration(empty)


def test_its_master_runs_without_the_presolve_that_overruns_limits(monkeypatch):
    # HiGHS's probing and enumeration presolve ignore the time limit on big masters
    # (ENUMERATED_MASTER_RULES_OFF): the cap's master must switch them off, and still prove.
    masks = []

    def spy(*args, presolve_rules_off=0, **kwargs):
        masks.append(presolve_rules_off)
        return solve_master(*args, presolve_rules_off=presolve_rules_off, **kwargs)

    monkeypatch.setattr(cap_enumeration, "solve_master", spy)
    kind, seed = _cases()[0]
    optimum, _ = _makespan_truth(kind, seed)
    ctx = _start(kind, seed)
    assert _settle(ctx, optimum * (1 + 1e-9)) == "proven"
    assert masks and set(masks) == {ENUMERATED_MASTER_RULES_OFF}
