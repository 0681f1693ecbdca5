"""The UAV classes' derived data: the earliest completion of each task (reach_s), and
the gate that says where the deadlines bind."""

import dataclasses
import itertools
import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.instance import Instance, Task, Uav
from mdcopt.models.classes import ClassData, class_data, deadlines_bind, uav_classes
from mdcopt.models.context import SolveContext

from ..conftest import make_instance
from .brute_force import brute_force
from .test_arc_cuts import shared_depot


def _path_s(cd: ClassData, path: tuple[int, ...]) -> float:
    """Completion time of a path's last task (local indices) from the depot; inf if a
    leg of it is not allowed."""
    if not cd.out_ok[path[0]]:
        return math.inf
    t = cd.out_s[path[0]] + cd.tran_s[path[0]]
    for a, b in itertools.pairwise(path):
        if not cd.leg_ok[a, b]:
            return math.inf
        t += cd.leg_s[a, b] + cd.tran_s[b]
    return float(t)


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 10**6), shorten=st.booleans())
def test_reach_is_the_earliest_completion_over_every_path(seed, shorten):
    # Every path from the depot, with links that may forbid legs and radii that may
    # break the triangle inequality: none completes a task before reach_s.
    rng = np.random.default_rng(seed)
    tasks = [Task(f"T{j + 1}", *map(float, rng.uniform(0, 600, 2)),
                  transmission_s=float(rng.uniform(0, 5)),
                  collection_radius_m=float(rng.uniform(0, 150)))
             for j in range(int(rng.integers(1, 6)))]
    inst = make_instance([(300.0, 300.0)], tasks, coverage_radius_m=2000.0,
                         comm_radius_m=float(rng.uniform(150, 1000)))
    cd = class_data(inst, [0], shorten)
    best = [min(_path_s(cd, (*mid, b)) for k in range(cd.size)
                for mid in itertools.permutations([a for a in range(cd.size) if a != b], k))
            for b in range(cd.size)]
    np.testing.assert_allclose(cd.reach_s, best)


def test_reach_goes_round_a_direct_leg_the_radii_make_longer():
    # Depot at 0, T1 at 100 m with a 95 m radius, T2 at 200 m with none: shortened,
    # the direct leg is 200 m and the way through T1 5 + 5 m.
    uav = Uav("U1", 0.0, 0.0, altitude_m=0.0, speed_mps=10.0)
    tasks = [Task("T1", 100.0, 0.0, 1.0, collection_radius_m=95.0),
             Task("T2", 200.0, 0.0, 1.0, collection_radius_m=0.0)]
    cd = class_data(make_instance([uav], tasks, coverage_radius_m=2000.0), [0], shorten=True)
    assert cd.out_s[1] + cd.tran_s[1] == 20.0 + 1.0
    assert cd.reach_s[1] == _path_s(cd, (0, 1)) == 0.5 + 1.0 + 0.5 + 1.0


def _with_deadlines(instance: Instance, deadlines: list[float | None]) -> Instance:
    tasks = tuple(dataclasses.replace(t, deadline_s=d)
                  for t, d in zip(instance.tasks, deadlines, strict=True))
    return dataclasses.replace(instance, tasks=tasks)


def test_deadlines_bind_only_near_the_plan_finish_times():
    # The gate of the timed route bound and of the arc model's time flows: no deadlines
    # never bind; deadlines at 1.2 times the optimum's finish times do.
    instance = shared_depot(1)
    _, plan = brute_force(instance, "avg")
    ctx = SolveContext.create(instance, "avg", 30.0)
    assert ctx.offer(plan, "the optimum")
    classes = uav_classes(instance)
    finish = {t.id: v.finish_s for t, v in zip(instance.tasks,
                                               ctx_schedule(instance, plan), strict=True)}
    loose = _with_deadlines(instance, [None] * instance.n)
    tight = _with_deadlines(instance, [1.2 * finish[t.id] for t in instance.tasks])
    for case, expect in ((loose, False), (tight, True)):
        datas = [class_data(case, c) for c in classes]
        assert deadlines_bind(datas, classes, plan) is expect


def ctx_schedule(instance: Instance, plan: list[list[int]]):
    from mdcopt.evaluator import evaluate
    from mdcopt.plan import Plan

    schedule = evaluate(instance, Plan.from_indices(instance, plan)).schedule
    return [schedule[t.id] for t in instance.tasks]
