"""The integer route master: its makespan is the longest route chosen, also where a
slot holds several interchangeable UAVs, in highspy and through Pyomo alike."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.models.budget import TimeBudget
from mdcopt.models.highs import HIGHS
from mdcopt.models.mip import run_mip
from mdcopt.models.routes.labeling import Route
from mdcopt.models.routes.master import Slot, build_route_master_model, solve_master


def _columns(seed: int, n: int, slots: list[Slot], count: int) -> list[tuple[int, Route]]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        size = int(rng.integers(1, n + 1))
        tasks = tuple(int(j) for j in rng.choice(n, size=size, replace=False))
        s = int(rng.integers(len(slots)))
        mask = sum(1 << j for j in tasks)
        out.append((s, Route(slots[s].cls, tasks, float(rng.uniform(10, 100)), mask)))
    return out


def _brute(n: int, slots: list[Slot], columns: list[tuple[int, Route]],
           objective: str, m: int) -> float | None:
    best = None
    for k in range(1, m + 1):
        for pick in itertools.combinations(range(len(columns)), k):
            tasks = sorted(j for r in pick for j in columns[r][1].tasks)
            per = [sum(columns[r][0] == s for r in pick) for s in range(len(slots))]
            if tasks != list(range(n)) or any(not sl.fewest <= p <= len(sl.uavs)
                                              for p, sl in zip(per, slots, strict=True)):
                continue
            costs = [columns[r][1].cost_s for r in pick]
            value = max(costs) if objective == "makespan" else sum(costs) / m
            best = value if best is None else min(best, value)
    return best


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), shape=st.sampled_from([(2,), (3,), (2, 1), (1, 1, 1)]),
       objective=st.sampled_from(["makespan", "avg"]), solver=st.sampled_from([HIGHS, "pyomo"]),
       fewest=st.lists(st.integers(0, 2), min_size=3, max_size=3) | st.just([0, 0, 0]))
def test_master_optimum_is_the_best_selection(seed, shape, objective, solver, fewest):
    # With a branch's fewest routes per slot too (none by default).
    n, m = 4, sum(shape)
    first = np.cumsum((0, *shape))
    slots = [Slot(c, tuple(range(first[c], first[c] + size)), min(f, size))
             for c, (size, f) in enumerate(zip(shape, fewest, strict=False))]
    columns = _columns(seed, n, slots, 9)
    truth = _brute(n, slots, columns, objective, m)
    if solver == HIGHS:
        solution = solve_master(n, m, slots, columns, objective, None, None, HIGHS,
                                TimeBudget(30))
        status, chosen = solution.status, solution.chosen
    else:  # the Pyomo model, solved by HiGHS through Pyomo
        model = build_route_master_model(n, m, slots, columns, objective)
        status = run_mip(model, HIGHS, TimeBudget(30), False)
        chosen = [r for r in model.R if (model.x[r].value or 0.0) > 0.5]
    if truth is None:
        assert status.infeasible
        return
    assert status.optimal and chosen is not None
    costs = [columns[r][1].cost_s for r in chosen]
    value = max(costs) if objective == "makespan" else sum(costs) / m
    assert value == pytest.approx(truth, rel=1e-9)
