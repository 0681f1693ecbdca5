"""The evaluator against routes worked out by hand, and its properties."""

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.errors import SolverError
from mdcopt.evaluator import evaluate, score_route
from mdcopt.instance import Task, Uav
from mdcopt.plan import Plan

from .conftest import make_instance


def kinds(result):
    return sorted((v.uav, v.task, v.constraint) for v in result.violations)


def test_hand_computed_route(two_task_instance):
    # U1 (0,0) -> T1 (30,40): 50 m, 5 s, hover 2 -> finish 7; -> T2 (30,0): 40 m, arrive 11,
    # finish 12; home 30 m, 3 s -> completion 15 s. Flight 120 m = 12 s.
    # Energy 87 W * 12 s + 60 W * 3 s = 1224 J. U2 unused: t = 0.
    plan = Plan.from_routes(two_task_instance, {"U1": ["T1", "T2"]})
    r = evaluate(two_task_instance, plan)
    assert r.status == "feasible"
    assert r.completion_s == {"U1": pytest.approx(15.0), "U2": 0.0}
    assert r.flight_m["U1"] == pytest.approx(120.0)
    assert r.energy_j["U1"] == pytest.approx(1224.0)
    assert r.avg_completion_s == pytest.approx(7.5)
    assert r.makespan_s == pytest.approx(15.0)
    assert r.objective_s == pytest.approx(7.5)
    assert r.total_energy_j == pytest.approx(1224.0)
    score = score_route(two_task_instance, 0, [0, 1])
    assert score.arrival_s == pytest.approx((5.0, 11.0))
    assert score.finish_s == pytest.approx((7.0, 12.0))


def test_makespan_objective(two_task_instance):
    plan = Plan.from_routes(two_task_instance, {"U1": ["T1", "T2"]})
    r = evaluate(two_task_instance, plan, objective="makespan")
    assert r.objective_s == pytest.approx(15.0)
    assert r.objective == "makespan"


def test_deadline_violation():
    tasks = [Task("T1", 30, 40, 2.0, deadline_s=7.0), Task("T2", 30, 0, 1.0, deadline_s=11.5)]
    inst = make_instance([(0, 0)], tasks)
    r = evaluate(inst, Plan.from_routes(inst, {"U1": ["T1", "T2"]}))
    # T1 finishes at exactly 7.0 (allowed), T2 at 12.0 > 11.5.
    assert kinds(r) == [("U1", "T2", "deadline")]
    assert r.status == "violated"


def test_coverage_violation():
    inst = make_instance([(0, 0)], [(30, 40, 2.0), (30, 0, 1.0)], coverage_radius_m=45.0)
    r = evaluate(inst, Plan.from_routes(inst, {"U1": ["T1", "T2"]}))
    assert kinds(r) == [("U1", "T1", "coverage")]  # T1 is 50 m from the depot


def test_own_coverage_radius_wins_over_global():
    uav = Uav("U1", 0, 0, speed_mps=10.0, coverage_radius_m=60.0)
    inst = make_instance([uav], [(30, 40, 2.0)], coverage_radius_m=45.0)
    assert evaluate(inst, Plan.from_routes(inst, {"U1": ["T1"]})).status == "feasible"


def test_link_violation_only_on_legs_into_tasks():
    inst = make_instance([(0, 0)], [(30, 40, 2.0), (30, 0, 1.0)], comm_radius_m=45.0)
    # T1 first: the leg into T1 is 50 m > 45 m.
    r = evaluate(inst, Plan.from_routes(inst, {"U1": ["T1", "T2"]}))
    assert kinds(r) == [("U1", "T1", "link")]
    # T2 first: legs into tasks are 30 and 40 m; the 50 m return leg is exempt.
    r = evaluate(inst, Plan.from_routes(inst, {"U1": ["T2", "T1"]}))
    assert r.violations == []


def test_energy_violation():
    uav = Uav("U1", 0, 0, speed_mps=10.0, battery_j=1200.0)
    inst = make_instance([uav], [(30, 40, 2.0), (30, 0, 1.0)])
    r = evaluate(inst, Plan.from_routes(inst, {"U1": ["T1", "T2"]}))
    assert kinds(r) == [("U1", None, "energy")]  # 1224 J > 1200 J
    ok = make_instance([Uav("U1", 0, 0, speed_mps=10.0, battery_j=1224.0)],
                       [(30, 40, 2.0), (30, 0, 1.0)])
    assert evaluate(ok, Plan.from_routes(ok, {"U1": ["T1", "T2"]})).violations == []


def test_rotary_wing_energy_by_hand():
    from mdcopt.instance import RotaryWingEnergy

    inst = make_instance([Uav("U1", 0, 0, speed_mps=25.0)], [(300, 400, 10.0)],
                         energy=RotaryWingEnergy())
    r = evaluate(inst, Plan.from_routes(inst, {"U1": ["T1"]}))
    # 1000 m at 25 m/s = 40 s at P(25) plus 10 s at P(0) = 168.49 W.
    p25 = RotaryWingEnergy().fly_power_at_w(25.0)
    assert r.energy_j["U1"] == pytest.approx(40 * p25 + 10 * 168.49)


def test_duplicate_and_unserved(two_task_instance):
    plan = Plan.from_routes(two_task_instance, {"U1": ["T1"], "U2": ["T1"]})
    r = evaluate(two_task_instance, plan)
    assert kinds(r) == [("U2", "T1", "duplicate")]
    assert r.unserved == ["T2"]


def test_unserved_is_incomplete_unless_drop_allowed(two_task_instance):
    plan = Plan.from_routes(two_task_instance, {"U1": ["T1"]})
    assert evaluate(two_task_instance, plan).status == "incomplete"
    assert evaluate(two_task_instance, plan, allow_drop=True).status == "feasible"


def test_optimal_only_with_matching_bound(two_task_instance):
    plan = Plan.from_routes(two_task_instance, {"U1": ["T1", "T2"]})
    assert evaluate(two_task_instance, plan, bound_s=7.5, proven_optimal=True).status == "optimal"
    loose = evaluate(two_task_instance, plan, bound_s=7.0, proven_optimal=True)
    assert loose.status == "feasible"
    assert loose.gap == pytest.approx(0.5 / 7.5)
    with pytest.raises(SolverError):
        evaluate(two_task_instance, plan, bound_s=8.0)


coords = st.floats(-2000, 2000, allow_nan=False)
task_st = st.tuples(coords, coords, st.floats(0, 30, allow_nan=False))


@settings(max_examples=60, deadline=None)
@given(st.lists(task_st, min_size=1, max_size=8), task_st, st.integers(0, 8))
def test_adding_a_task_never_lowers_completion(tasks, extra, where):
    inst = make_instance([(0.0, 0.0)], [*tasks, extra])
    route = list(range(len(tasks)))
    longer = [*route[:where], len(tasks), *route[where:]]
    assert (score_route(inst, 0, longer).completion_s
            >= score_route(inst, 0, route).completion_s - 1e-9)


@settings(max_examples=60, deadline=None)
@given(st.lists(task_st, min_size=0, max_size=8))
def test_reversing_a_route_keeps_its_flight_distance(tasks):
    inst = make_instance([(10.0, -5.0)], tasks)
    route = list(range(len(tasks)))
    a = score_route(inst, 0, route).flight_m
    b = score_route(inst, 0, route[::-1]).flight_m
    assert a == pytest.approx(b, rel=1e-12, abs=1e-9)


@settings(max_examples=60, deadline=None)
@given(st.lists(task_st, min_size=0, max_size=9), st.integers(1, 4), st.randoms())
def test_avg_never_exceeds_makespan(tasks, m, rnd):
    inst = make_instance([(100.0 * i, 0.0) for i in range(m)], tasks)
    routes = [[] for _ in range(m)]
    for j in range(len(tasks)):
        routes[rnd.randrange(m)].append(j)
    r = evaluate(inst, Plan.from_indices(inst, routes))
    assert r.avg_completion_s <= r.makespan_s + 1e-9


def amounts(result):
    return {(v.constraint, v.task): (v.amount, v.unit) for v in result.violations}


def test_violation_amounts_are_the_sizes_by_which_each_limit_is_broken():
    # U1 at (0, 0), 10 m/s, coverage 45 m, link 45 m, battery 1000 J.
    # T1 (30, 40): 50 m from the depot (5 m beyond coverage), leg 50 m (5 m beyond the
    # link radius), finish 5 + 2 = 7 s against a deadline of 6 s (1 s late).
    # T2 (30, 0): leg 40 m, arrival 11, finish 12 s, deadline 20 s: on time.
    # Energy 87 W x 12 s + 60 W x 3 s = 1224 J: 224 J over the battery.
    tasks = [Task("T1", 30, 40, 2.0, deadline_s=6.0), Task("T2", 30, 0, 1.0, deadline_s=20.0)]
    inst = make_instance([Uav("U1", 0, 0, speed_mps=10.0, battery_j=1000.0)], tasks,
                         coverage_radius_m=45.0, comm_radius_m=45.0)
    r = evaluate(inst, Plan.from_routes(inst, {"U1": ["T1", "T2"]}))
    got = amounts(r)
    assert got[("coverage", "T1")] == (pytest.approx(5.0), "m")
    assert got[("link", "T1")] == (pytest.approx(5.0), "m")
    assert got[("deadline", "T1")] == (pytest.approx(1.0), "s")
    assert got[("energy", None)] == (pytest.approx(224.0), "J")
    assert ("deadline", "T2") not in got
    doc = r.to_dict()["violations"]
    assert {"uav", "task", "constraint", "amount", "unit"} == set(doc[0])


def test_duplicate_has_no_amount_and_an_impossible_link_no_finite_one():
    inst = make_instance([(0, 0)], [(30, 40, 2.0)], sinr_threshold_db=300.0)
    r = evaluate(inst, Plan.from_routes(inst, {"U1": ["T1", "T1"]}))
    by_kind = {v.constraint: v for v in r.violations}
    assert by_kind["duplicate"].amount is None and by_kind["duplicate"].unit is None
    link = by_kind["link"].to_dict()
    assert link["amount"] is None and link["unit"] == "m"


def test_schedule_gives_each_task_its_uav_arrival_and_finish(two_task_instance):
    # As in test_hand_computed_route: T1 arrival 5, finish 7; T2 arrival 11, finish 12.
    plan = Plan.from_routes(two_task_instance, {"U1": ["T1", "T2"]})
    doc = evaluate(two_task_instance, plan).to_dict()["schedule"]
    assert doc == {"T1": {"uav": "U1", "arrival_s": pytest.approx(5.0),
                          "finish_s": pytest.approx(7.0)},
                   "T2": {"uav": "U1", "arrival_s": pytest.approx(11.0),
                          "finish_s": pytest.approx(12.0)}}
    partial = evaluate(two_task_instance, Plan.from_routes(two_task_instance, {"U2": ["T2"]}),
                       allow_drop=True)
    assert list(partial.schedule) == ["T2"] and partial.schedule["T2"].uav == "U2"
