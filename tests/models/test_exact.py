"""The exact solver against an exhaustive search, and its honesty about what it proved."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import pytest

from mdcopt import io
from mdcopt.feasibility import infeasibility_reason
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.heuristics.cd_mdc_ta import solve_cd_mdc_ta
from mdcopt.heuristics.sc_mdc_ta import solve_sc_mdc_ta
from mdcopt.instance import Instance, Task, Uav
from mdcopt.models.exact import solve_exact
from mdcopt.result import Result

from ..conftest import make_instance
from .brute_force import brute_force

DATA = Path(__file__).parent.parent / "data"
GOLDEN = json.loads((DATA / "golden_optima.json").read_text())


def tiny(seed: int, n_max: int = 6) -> Instance:
    """A random tiny instance whose coverage, link, deadlines and battery all bite."""
    rng = np.random.default_rng(seed)
    m = int(rng.integers(1, 4))
    n = int(rng.integers(3, n_max + 1))
    uavs = [Uav(f"U{i + 1}", *map(float, rng.uniform(0, 1000, 2)), altitude_m=20.0,
                speed_mps=float(rng.uniform(10, 20)),
                battery_j=float(rng.uniform(0.6, 1.2) * 87 * 2400 / 15),
                coverage_radius_m=float(rng.uniform(600, 900)) if rng.random() < 0.5 else None)
            for i in range(m)]
    tasks = [Task(f"T{j + 1}", *map(float, rng.uniform(0, 1000, 2)),
                  transmission_s=float(rng.uniform(0, 15)),
                  deadline_s=float(rng.uniform(40, 160)) if rng.random() < 0.5 else None)
             for j in range(n)]
    return make_instance(uavs, tasks, coverage_radius_m=750.0, comm_radius_m=650.0,
                         name=f"tiny-{seed}")


@pytest.mark.parametrize("objective", ["avg", "makespan"])
@pytest.mark.parametrize("seed", range(10))
def test_exact_matches_exhaustive_search(seed, objective):
    check_against_brute_force(tiny(seed, n_max=7 if seed < 2 else 6), objective)


def check_against_brute_force(instance: Instance, objective: str, **options) -> Result:
    """The exact solver proves the exhaustive search's optimum (or finds no plan);
    returns its result."""
    truth = brute_force(instance, objective)
    result = solve_exact(instance, objective, time_limit_s=60, **options)
    if truth is None:
        assert result.status in ("infeasible", "no_solution"), result.message
        return result
    assert result.status == "optimal", (result.message, result.extra)
    assert result.objective_s == pytest.approx(truth[0], rel=1e-9)
    assert result.bound_s <= result.objective_s
    assert result.violations == [] and result.unserved == []
    return result


def test_tiny_instances_exercise_every_constraint():
    # The test family above is only worth something if its limits bind.
    kinds = set()
    for seed in range(10):
        inst = tiny(seed)
        r = solve_cd_mdc_ta(inst)
        kinds.update(v.constraint for v in r.violations)
    assert {"coverage", "link", "deadline", "energy"} <= kinds


@pytest.mark.parametrize("name", sorted(GOLDEN))
def test_golden_instances(name):
    instance = io.read_instance(DATA / f"{name}.json")
    for objective, optimum in GOLDEN[name].items():
        result = solve_exact(instance, objective, time_limit_s=60)
        assert result.status == "optimal"
        assert result.objective_s == pytest.approx(optimum, rel=1e-9)
        truth = brute_force(instance, objective)
        assert truth is not None and truth[0] == pytest.approx(optimum, rel=1e-9)


@pytest.mark.parametrize("objective", ["avg", "makespan"])
def test_compact_model_agrees(objective):
    for seed in (0, 3):
        instance = tiny(seed, n_max=5)
        truth = brute_force(instance, objective)
        result = solve_exact(instance, objective, time_limit_s=60, model="compact")
        if truth is None:
            assert result.status != "optimal"
            continue
        assert result.status == "optimal"
        assert result.objective_s == pytest.approx(truth[0], rel=1e-9)


def test_exact_never_worse_than_the_heuristics():
    for seed in range(3):
        instance = generate(seed, ScenarioConfig(tasks=12, uavs=3))
        exact = solve_exact(instance, "avg", time_limit_s=60)
        assert exact.status == "optimal"
        for heuristic in (solve_sc_mdc_ta(instance), solve_sc_mdc_ta(instance, strict=True),
                          solve_cd_mdc_ta(instance)):
            if heuristic.feasible:
                assert exact.objective_s <= heuristic.objective_s + 1e-9


def test_time_limited_run_never_claims_optimal():
    instance = generate(0, ScenarioConfig(tasks=50, takeoff="center"))
    result = solve_exact(instance, "avg", time_limit_s=2.0)
    assert result.status in ("feasible", "no_solution")
    if result.status == "feasible":
        assert result.bound_s is not None and result.bound_s <= result.objective_s
        assert 0 < result.gap < 1


def test_uncovered_task_is_infeasible_with_reason():
    inst = make_instance([(0, 0)], [(10, 0, 0), (5000, 0, 0)], coverage_radius_m=100.0)
    reason = infeasibility_reason(inst)
    assert reason is not None and "T2" in reason[0] and "covered by no UAV" in reason[0]
    result = solve_exact(inst, "avg", time_limit_s=10)
    assert result.status == "infeasible"
    assert "covered by no UAV" in result.message


def test_unreachable_deadline_and_small_battery_are_named():
    inst = make_instance([(0, 0)], [Task("T1", 100, 0, 0, deadline_s=5.0)])
    assert "deadline" in solve_exact(inst, "avg", 10).message
    weak = make_instance([Uav("U1", 0, 0, speed_mps=10.0, battery_j=100.0)], [(100, 0, 0)])
    result = solve_exact(weak, "avg", 10)
    assert result.status == "infeasible" and "battery" in result.message


def test_allow_drop_serves_what_can_be_served():
    inst = make_instance([(0, 0), (100, 0)], [(10, 0, 0), (5000, 0, 0), (90, 10, 1.0)],
                         coverage_radius_m=200.0)
    result = solve_exact(inst, "avg", time_limit_s=20, allow_drop=True)
    assert result.unserved == ["T2"]
    assert result.status == "optimal"
    # Serving T1 from U1 and T3 from U2 costs (2 + 2 + 2 * 10.05 / 10 + 1) / 2.
    assert result.objective_s == pytest.approx((2.0 + 2 * math.hypot(10, 10) / 10 + 1.0) / 2)


def test_single_uav_tsp_matches_tsplib_optimum():
    from mdcopt.formats import read_instance_file

    inst = read_instance_file(Path(__file__).parents[2] / "benchmarks/data/tsplib/eil51.tsp")
    result = solve_exact(inst, "avg", time_limit_s=60)
    assert result.status == "optimal"
    assert result.objective_s == pytest.approx(428.871756, abs=1e-6)
    assert result.extra["exact"]["model"] == "tsp"


def test_highs_receives_the_warm_start(tmp_path):
    from pyomo.contrib.appsi.solvers import Highs

    from mdcopt.models.compact import build_compact_model, set_plan
    from mdcopt.models.routing import ortools_routes

    instance = tiny(1, n_max=5)
    routes = ortools_routes(instance, "avg", 1.0)
    assert routes is not None
    model = build_compact_model(instance, "avg")
    set_plan(model, routes)
    opt = Highs()
    opt.config.warmstart = True
    opt.config.load_solution = False
    opt.config.logfile = str(tmp_path / "highs.log")
    opt.solve(model)
    log = (tmp_path / "highs.log").read_text()
    # HiGHS 1.16.0 says "MIP start solution is feasible"; 1.16.1 "Assessing feasibility
    # of MIP solution using ... tolerances of 1e-06: feasible".
    assert re.search(r"MIP start solution is feasible|Assessing feasibility of MIP "
                     r"solution[^\n]*: feasible", log), log


def test_compact_model_components_are_named_after_the_paper():
    model = __import__("mdcopt.models.compact", fromlist=["x"]).build_compact_model(tiny(0))
    for name in ("coverage_15a", "link_15b", "energy_15c", "deadline_15d",
                 "every_task_once_15ef"):
        component = getattr(model, name)
        assert component.doc
