"""Route pricing machinery: the subset DP, the ng-route relaxation, the labeling."""

import numpy as np
import pytest

from mdcopt.generator import ScenarioConfig, generate
from mdcopt.models.classes import class_data, route_usable, uav_classes
from mdcopt.models.routes.labeling import Labeling, PricingQuery
from mdcopt.models.routes.ng import NgRelaxation
from mdcopt.models.routes.subset_table import SubsetTable


def _class(seed: int, tasks: int, **kw):
    inst = generate(seed, ScenarioConfig(tasks=tasks, uavs=2, takeoff="center", **kw))
    return class_data(inst, uav_classes(inst)[0])


def _start_bound(ng, data, pi, mu, w):
    start = np.where(data.out_ok, w * (data.out_s + data.tran_s) - pi, np.inf)
    return float((start + ng.completion_bounds(pi, mu, w)[:, ng.alone]).min())


@pytest.mark.parametrize("seed", range(3))
def test_ng_with_every_task_in_memory_is_elementary(seed):
    data = _class(seed, 8, deadline_slack="none", battery_j=None)
    table, ng = SubsetTable(data), NgRelaxation(data, size=data.size)
    rng = np.random.default_rng(seed)
    pi, mu, w = rng.uniform(0, 60, data.size), -3.0, 0.5
    exact = float(table.reduced_costs(pi, mu, w).min())
    best = ng.price(0, pi, mu, w, threshold=1e9, limit=1)[0]
    assert best[0] == pytest.approx(exact, abs=1e-9)
    assert best[1].usable
    assert _start_bound(ng, data, pi, mu, w) == pytest.approx(exact, abs=1e-9)


@pytest.mark.parametrize("seed", range(3))
def test_ng_bounds_never_exceed_the_elementary_optimum(seed):
    data = _class(seed, 12)  # deadlines and battery as generated
    table, ng = SubsetTable(data), NgRelaxation(data, size=4)
    rng = np.random.default_rng(10 + seed)
    for _ in range(3):
        pi, mu, w = rng.uniform(0, 40, data.size), -2.0, 0.25
        exact = float(table.reduced_costs(pi, mu, w).min())
        assert ng.price(0, pi, mu, w, threshold=1e9, limit=1)[0][0] <= exact + 1e-9
        assert _start_bound(ng, data, pi, mu, w) <= exact + 1e-9


def test_ng_pruned_enumeration_finds_every_set_within_the_threshold():
    data = _class(4, 11)
    table, ng = SubsetTable(data), NgRelaxation(data, size=5)
    rng = np.random.default_rng(7)
    pi, mu, w = rng.uniform(5, 30, data.size), -1.0, 0.25
    rc = table.reduced_costs(pi, mu, w)
    threshold = float(np.sort(rc[np.isfinite(rc)])[40])  # the 41 cheapest sets
    expected = {s for s in np.flatnonzero(rc <= threshold).tolist()}
    found = Labeling(data, 0, PricingQuery(pi, mu, w, threshold=threshold),
                     same_set_only=True, ng=ng, ng_bounds=ng.completion_bounds(pi, mu, w)).run()
    assert {r.mask for _, r in found} == expected
    assert all(route_usable(data, [int(np.flatnonzero(data.tasks == t)[0]) for t in r.tasks])
               for _, r in found)


@pytest.mark.parametrize("size", [1, 3, 5])
def test_ng_memories_are_every_set_of_neighbours_with_the_task_in(size):
    # A memory index stands for a set of a task's neighbours other than itself: walk
    # the moves and check each index against the memory rule on explicit sets.
    data = _class(1, 9, deadline_slack="none", battery_j=None)
    ng = NgRelaxation(data, size=size)
    assert ng.to.shape == (data.size, data.size, 1 << (size - 1))

    def held(b: int, mem: int) -> set[int]:
        return {b} | {int(ng.hood[b, i]) for i in range(1, ng.g) if mem >> (i - 1) & 1}

    rng = np.random.default_rng(size)
    for _ in range(200):
        a, mem = int(rng.integers(data.size)), int(rng.integers(ng.memories))
        for b in np.flatnonzero(data.leg_ok[a]).tolist():
            before, after = held(a, mem), int(ng.to[a, b, mem])
            if b in before:
                assert after == -1
            else:
                assert held(b, after) == {b} | (before & set(ng.hood[b].tolist()))
