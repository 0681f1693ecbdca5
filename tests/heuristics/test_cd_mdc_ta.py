"""CD-MDC-TA: the closest task for each idle UAV, no quality checks."""

import itertools

import pytest

from mdcopt.generator import DISTRIBUTIONS, HOVERS, TAKEOFFS, ScenarioConfig, generate
from mdcopt.heuristics.cd_mdc_ta import solve_cd_mdc_ta
from mdcopt.instance import Task, Uav

from ..conftest import make_instance


def test_closest_task_in_uav_order():
    # At t = 0, U1 chooses first: T1 (55 m) is its closest. U2 gets T2.
    inst = make_instance([(0, 0), (100, 0)], [(55, 0, 0), (-60, 0, 0)])
    r = solve_cd_mdc_ta(inst)
    assert r.routes == {"U1": ["T1"], "U2": ["T2"]}


def test_events_in_time_order():
    # U1 finishes T1 at 1 s and takes T3 (nearest to it) before U2 (done at 3 s) can.
    inst = make_instance([(0, 0), (100, 0)], [(10, 0, 0), (70, 0, 0), (15, 0, 0)])
    r = solve_cd_mdc_ta(inst)
    assert r.routes == {"U1": ["T1", "T3"], "U2": ["T2"]}


def test_breaks_constraints_and_the_evaluator_says_so():
    uav = Uav("U1", 0, 0, speed_mps=10.0, coverage_radius_m=50.0, battery_j=500.0)
    inst = make_instance([uav], [Task("T1", 30, 0, 0, deadline_s=1.0), Task("T2", 80, 0, 0)])
    r = solve_cd_mdc_ta(inst)
    assert r.routes == {"U1": ["T1", "T2"]}
    assert sorted((v.constraint, v.task or "") for v in r.violations) == [
        ("coverage", "T2"), ("deadline", "T1"), ("energy", "")]
    assert r.status == "violated"


@pytest.mark.parametrize(("takeoff", "distribution", "hover"),
                         list(itertools.product(TAKEOFFS, DISTRIBUTIONS, HOVERS)))
def test_serves_every_task_of_generated_scenarios(takeoff, distribution, hover):
    inst = generate(2, ScenarioConfig(takeoff=takeoff, distribution=distribution, hover=hover))
    r = solve_cd_mdc_ta(inst)
    assert r.unserved == []
    assert sorted(t for route in r.routes.values() for t in route) == sorted(
        t.id for t in inst.tasks)
