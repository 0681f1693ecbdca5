"""Hover points within a collection radius: the evaluator's legs, the SOCP refinement."""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
from pathlib import Path

import numpy as np
import pytest

import mdcopt
from mdcopt import io
from mdcopt.cli import main
from mdcopt.evaluator import evaluate
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.hover import refine
from mdcopt.instance import Task, Uav
from mdcopt.models.exact import solve_exact
from mdcopt.plan import Plan
from mdcopt.registry import solve

from .conftest import make_instance

DATA = Path(__file__).parent / "data"


def line_instance(**task_kw):
    # Depot at the origin, 10 m/s; T1 at (100, 0) and T2 at (200, 0), radius 10 m.
    tasks = [Task("T1", 100.0, 0.0, 1.0, **task_kw), Task("T2", 200.0, 0.0, 2.0)]
    return make_instance([(0.0, 0.0)], tasks, collection_radius_m=10.0)


def test_two_tasks_on_a_line_solved_by_hand():
    inst = line_instance()
    result = refine(inst, Plan.from_routes(inst, {"U1": ["T1", "T2"]}))
    # The UAV flies out to T2's disc, 190 m, and back: 380 m at 10 m/s, plus 3 s of
    # transmission. T1's point lies on the segment, within 10 m of (100, 0).
    assert result.status == "feasible"
    assert result.objective_s == pytest.approx(38.0 + 3.0, abs=1e-5)
    p1, p2 = result.hover_points["T1"], result.hover_points["T2"]
    assert p2 == pytest.approx((190.0, 0.0), abs=1e-4)
    assert abs(p1[1]) < 1e-4 and 90 - 1e-4 <= p1[0] <= 110 + 1e-4
    centre = evaluate(inst, Plan.from_routes(inst, {"U1": ["T1", "T2"]}))
    assert centre.objective_s == pytest.approx(43.0)


def test_a_deadline_binds_in_the_socp():
    # T1 at (0, 100), radius 30; T2 at (100, 100). Without a deadline the shortest path's
    # point for T1 lies about 80 m from the depot; a deadline of 7.5 s at 10 m/s pulls it
    # to 75 m.
    tasks = [Task("T1", 0.0, 100.0, 0.0, deadline_s=7.5), Task("T2", 100.0, 100.0, 0.0)]
    inst = make_instance([(0.0, 0.0)], tasks, collection_radius_m=30.0)
    plan = Plan.from_routes(inst, {"U1": ["T1", "T2"]})
    assert [v.constraint for v in evaluate(inst, plan).violations] == ["deadline"]
    result = refine(inst, plan)
    assert result.status == "feasible"
    assert result.schedule["T1"].finish_s == pytest.approx(7.5, abs=1e-4)
    assert math.dist(result.hover_points["T1"], (0.0, 100.0)) <= 30.0 + 1e-6
    free = refine(dataclasses.replace(inst, tasks=(dataclasses.replace(tasks[0],
                                                                       deadline_s=None),
                                                   tasks[1])), plan)
    assert free.schedule["T1"].finish_s > 7.5 + 0.1
    assert free.objective_s < result.objective_s


def test_the_battery_binds_and_an_impossible_route_stays_violated():
    # T1 at (100, 0), radius 20: the round trip is 160 m with the point, 200 m without;
    # 87 W at 10 m/s is 8.7 J/m: 1392 J and 1740 J.
    def inst(battery):
        return make_instance([Uav("U1", 0, 0, speed_mps=10.0, battery_j=battery)],
                             [(100.0, 0.0, 0.0)], collection_radius_m=20.0)
    ok = inst(1500.0)
    plan = Plan.from_routes(ok, {"U1": ["T1"]})
    assert evaluate(ok, plan).status == "violated"
    assert refine(ok, plan).status == "feasible"
    hopeless = inst(1300.0)
    result = refine(hopeless, Plan.from_routes(hopeless, {"U1": ["T1"]}))
    assert result.status == "violated" and "no hover points meet every limit" in result.message
    assert result.hover_points == {}


def test_a_point_beyond_the_radius_is_a_collection_violation():
    inst = line_instance()
    plan = Plan.from_routes(inst, {"U1": ["T1", "T2"]}, {"T1": (100.0, 15.0)})
    result = evaluate(inst, plan)
    (v,) = [v for v in result.violations if v.constraint == "collection"]
    assert (v.task, v.unit) == ("T1", "m") and v.amount == pytest.approx(5.0)
    doc = result.to_dict()
    assert doc["hover_points"] == {"T1": [100.0, 15.0]}
    again = io.plan_from_dict(doc, inst)  # a result with hover points is a plan too
    assert again.hover_points == {"T1": (100.0, 15.0)}


@pytest.mark.parametrize("seed", range(3))
def test_refine_is_never_worse_than_the_centre_points(seed):
    inst = dataclasses.replace(generate(seed, ScenarioConfig(tasks=15, uavs=3)),
                               collection_radius_m=30.0)
    for method in ("sc-mdc-ta-strict", "cd-mdc-ta"):
        centre = solve(inst, method)
        refined = mdcopt.refine(inst, Plan.from_routes(inst, centre.routes))
        assert len(refined.violations) <= len(centre.violations)
        for u in inst.uavs:
            assert refined.completion_s[u.id] <= centre.completion_s[u.id] + 1e-9


def close_enough_truth(inst) -> float | None:
    """The optimum by enumerating every split of the tasks between the UAVs and every
    order, each route's hover points chosen by the SOCP (avg objective)."""
    from mdcopt.hover import route_points

    def route_time(i: int, order: tuple[int, ...]) -> float:
        if not order:
            return 0.0
        points = route_points(inst, i, list(order))
        if points is None:
            return math.inf
        plan = Plan.from_indices(inst, [list(order) if k == i else [] for k in range(inst.m)])
        hover = {inst.tasks[j].id: tuple(p) for j, p in zip(order, points, strict=True)}
        r = evaluate(inst, plan.with_points(hover), allow_drop=True)
        bad = [v for v in r.violations if v.uav == inst.uavs[i].id]
        return math.inf if bad else r.completion_s[inst.uavs[i].id]

    n, m = inst.n, inst.m
    best_subset: dict[tuple[int, int], float] = {}
    for i in range(m):
        for mask in range(1 << n):
            tasks = [j for j in range(n) if mask >> j & 1]
            best_subset[i, mask] = min(route_time(i, order)
                                       for order in itertools.permutations(tasks))
    full = (1 << n) - 1
    if m == 1:
        value = best_subset[0, full]
    else:
        value = min(best_subset[0, s] + best_subset[1, full ^ s] for s in range(1 << n))
    return None if math.isinf(value) else value / m


@pytest.mark.parametrize("seed", range(3))
def test_exact_bound_and_plan_against_the_enumerated_close_enough_optimum(seed):
    rng = np.random.default_rng(300 + seed)
    m, n = int(rng.integers(1, 3)), int(rng.integers(3, 5))
    uavs = [Uav(f"U{i + 1}", *map(float, rng.uniform(0, 500, 2)), speed_mps=10.0,
                battery_j=float(rng.uniform(0.8, 1.5) * 87 * 120)) for i in range(m)]
    tasks = [Task(f"T{j + 1}", *map(float, rng.uniform(0, 500, 2)),
                  transmission_s=float(rng.uniform(0, 5)),
                  deadline_s=float(rng.uniform(60, 150)) if rng.random() < 0.5 else None,
                  collection_radius_m=float(rng.uniform(0, 60)))
             for j in range(n)]
    inst = make_instance(uavs, tasks, coverage_radius_m=800.0)
    truth = close_enough_truth(inst)
    result = solve_exact(inst, "avg", time_limit_s=3.0)
    if truth is None:
        assert result.status in ("infeasible", "no_solution")
        return
    assert result.feasible, result.message
    assert result.bound_s is not None and result.bound_s <= truth + 1e-6
    assert result.objective_s <= truth * 1.01 + 1e-9
    assert result.objective_s >= truth - 1e-6


def test_exact_with_a_radius_reports_a_shortened_leg_bound():
    inst = dataclasses.replace(io.read_instance(DATA / "golden_1.json"),
                               collection_radius_m=25.0)
    centre = solve_exact(io.read_instance(DATA / "golden_1.json"), "avg", time_limit_s=30)
    result = solve_exact(inst, "avg", time_limit_s=3.0)
    assert result.feasible and result.objective_s < centre.objective_s
    assert result.bound_s is not None and 0 < result.bound_s <= result.objective_s
    assert result.extra["exact"]["shortened_legs"] and result.hover_points
    assert result.runtime_s >= 0.9 * 3.0 or result.status == "optimal"


def test_refine_command_and_bad_hover_points(tmp_path, capsys):
    inst_path = tmp_path / "inst.json"
    inst_path.write_text(io.dumps(io.instance_to_dict(line_instance())))
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"routes": {"U1": ["T1", "T2"]}}))
    assert main(["refine", str(inst_path), str(plan), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["objective_s"] == pytest.approx(41.0, abs=1e-5) and "T2" in doc["hover_points"]
    plan.write_text(json.dumps({"routes": {"U1": ["T1"]}, "hover_points": {"T9": [0, 0]}}))
    assert main(["evaluate", str(inst_path), str(plan)]) == 2
    assert "hover_points.T9" in capsys.readouterr().err
    plan.write_text(json.dumps({"routes": {"U1": ["T1"]}, "hover_points": {"T1": [0]}}))
    assert main(["evaluate", str(inst_path), str(plan)]) == 2
    assert "hover_points.T1" in capsys.readouterr().err


def test_negative_or_nan_radius_is_bad_input(tmp_path, capsys):
    doc = io.instance_to_dict(line_instance())
    for bad in (-1.0, "NaN"):
        text = json.dumps({**doc, "collection_radius_m": 0}).replace(
            '"collection_radius_m": 0', f'"collection_radius_m": {bad}')
        path = tmp_path / "bad.json"
        path.write_text(text)
        assert main(["info", str(path)]) == 2
        assert "collection_radius_m" in capsys.readouterr().err
