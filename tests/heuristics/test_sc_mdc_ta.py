"""SC-MDC-TA's rules, each on an instance worked out by hand (speed 10 m/s, 8.7 J/m)."""

import itertools
import math

import pytest

from mdcopt.generator import DISTRIBUTIONS, HOVERS, TAKEOFFS, ScenarioConfig, generate
from mdcopt.heuristics.sc_mdc_ta import solve_sc_mdc_ta
from mdcopt.instance import Channel, Task, Uav

from ..conftest import make_instance


def routes(result):
    return {u: r for u, r in result.routes.items() if r}


def constraints(result):
    return sorted((v.task or "", v.constraint) for v in result.violations)


def test_nearest_of_several_with_ties_to_the_lower_index():
    # From the depot T2 and T3 are both 20 m away; T2 has the lower index.
    inst = make_instance([(0, 0)], [(30, 0, 0), (0, 20, 0), (-20, 0, 0)])
    assert routes(solve_sc_mdc_ta(inst)) == {"U1": ["T2", "T3", "T1"]}


def test_coverage_filter_and_literal_fallback():
    # Coverage 50 m. Depot -> T1 (40 m; T3 ties at 40 m, higher index). At T1, T2 is
    # 30 m away but 70 m from the depot (not covered): SC-MDC-TA flies 80 m to T3.
    # Then only T2 is left, which no quality check allows: the literal Algorithm 2
    # matches the UAV with its nearest task anyway (a coverage violation); strict
    # mode leaves it unserved.
    inst = make_instance([Uav("U1", 0, 0, speed_mps=10.0, coverage_radius_m=50.0)],
                         [(40, 0, 0), (70, 0, 0), (-40, 0, 0)])
    literal = solve_sc_mdc_ta(inst)
    assert routes(literal) == {"U1": ["T1", "T3", "T2"]}
    assert constraints(literal) == [("T2", "coverage")]
    strict = solve_sc_mdc_ta(inst, strict=True)
    assert routes(strict) == {"U1": ["T1", "T3"]}
    assert strict.unserved == ["T2"] and strict.violations == []
    assert strict.status == "incomplete"


def test_comm_radius_is_measured_from_where_the_uav_is():
    # comm radius 50 m. T2 is 85 m from the depot but 45 m from T1: allowed after T1.
    # T3 is 60 m from T2 and 100 m from T1: never within the radius.
    inst = make_instance([(0, 0)], [(40, 0, 0), (85, 0, 0), (145, 0, 0)], comm_radius_m=50.0)
    strict = solve_sc_mdc_ta(inst, strict=True)
    assert routes(strict) == {"U1": ["T1", "T2"]}
    assert strict.unserved == ["T3"]
    literal = solve_sc_mdc_ta(inst)
    assert routes(literal) == {"U1": ["T1", "T2", "T3"]}
    assert constraints(literal) == [("T3", "link")]


def test_sinr_threshold_skips_a_weak_task():
    # lambda = 4 pi, G = 1e-4 -> g0 = 1e-4; noise 1e-12 W; 0 dB; altitude 0.
    # SINR radius sqrt(P * 1e8): 100 m for the weak T1 (1e-4 W), 3162 m for T2 (0.1 W).
    # T1 is nearer (120 m) but out of its radius; after T2, T1 is 80 m away: allowed.
    channel = Channel(4 * math.pi, 1e-4, 1e-12, 0.0)
    uav = Uav("U1", 0, 0, altitude_m=0.0, speed_mps=10.0)
    tasks = [Task("T1", 120, 0, 0, tx_power_w=1e-4), Task("T2", 200, 0, 0)]
    inst = make_instance([uav], tasks, sinr_threshold_db=0.0, channel=channel)
    sc = solve_sc_mdc_ta(inst, strict=True)
    assert routes(sc) == {"U1": ["T2", "T1"]}
    assert sc.status == "feasible"


def test_energy_keeps_the_return_reserve():
    # Battery 1000 J, 8.7 J/m. T1 at 50 m: 435 J there, 435 J back. From T1, T2 is 60 m
    # (522 J: 957 J in all, within the battery) but then 110 m from home (957 J more):
    # E_ij = 522 > E_th = (1000 - 435) - 957 < 0, so T2 is refused.
    inst = make_instance([Uav("U1", 0, 0, speed_mps=10.0, battery_j=1000.0)],
                         [(50, 0, 0), (110, 0, 0)])
    strict = solve_sc_mdc_ta(inst, strict=True)
    assert routes(strict) == {"U1": ["T1"]}
    assert strict.unserved == ["T2"]
    assert strict.energy_j["U1"] == pytest.approx(870.0)
    literal = solve_sc_mdc_ta(inst)  # the fallback flies there anyway
    assert constraints(literal) == [("", "energy")]


def test_waiting_time_cancellation():
    # T1 (30 m) has deadline 2 s: waiting 3 s > 2 s, cancelled; the UAV takes T2 first.
    # From T2 at t = 5 s, T1 is 80 m away (8 s): still too late. T1 passed the quality
    # estimation, so there is no fallback: the UAV returns home and T1 stays unserved
    # in the literal mode too.
    tasks = [Task("T1", 30, 0, 0, deadline_s=2.0), Task("T2", -50, 0, 0)]
    inst = make_instance([(0, 0)], tasks)
    for strict in (False, True):
        r = solve_sc_mdc_ta(inst, strict=strict)
        assert routes(r) == {"U1": ["T2"]}
        assert r.unserved == ["T1"] and r.violations == []


def test_waiting_threshold_subtracts_transmission():
    # Waiting 3 s plus 1.5 s transmission exceeds the 4 s deadline; with 0.5 s it fits.
    late = make_instance([(0, 0)], [Task("T1", 30, 0, 1.5, deadline_s=4.0)])
    assert solve_sc_mdc_ta(late, strict=True).unserved == ["T1"]
    fits = make_instance([(0, 0)], [Task("T1", 30, 0, 0.5, deadline_s=4.0)])
    assert solve_sc_mdc_ta(fits, strict=True).unserved == []


def test_reverse_auction_between_two_uavs():
    # T1 at (55, 0): U1 waits 5.5 s, U2 (at 100 m) 4.5 s -> U2 wins it, although T1 is
    # U1's nearest task. U1 takes T2 (-60, 0). The closest-distance rule would give
    # T1 to U1.
    inst = make_instance([(0, 0), (100, 0)], [(55, 0, 0), (-60, 0, 0)])
    assert routes(solve_sc_mdc_ta(inst)) == {"U1": ["T2"], "U2": ["T1"]}


def test_auction_goes_by_waiting_time_not_distance():
    # U2 is farther from T1 (60 m vs 40 m) but twice as fast: 3 s against 4 s.
    uavs = [Uav("U1", 0, 0, speed_mps=10.0), Uav("U2", 100, 0, speed_mps=20.0)]
    inst = make_instance(uavs, [(40, 0, 0)])
    assert routes(solve_sc_mdc_ta(inst)) == {"U2": ["T1"]}


def test_auction_loser_tries_again_with_the_remaining_tasks():
    # U2 (1 m further on) is nearer to both tasks and wins both bids; it executes the
    # nearer T1. U1, left with nothing, bids again and gets T2 in the same event.
    inst = make_instance([(0, 0), (1, 0)], [(100, 0, 0), (300, 0, 0)])
    assert routes(solve_sc_mdc_ta(inst)) == {"U1": ["T2"], "U2": ["T1"]}


def test_colocated_uavs_share_out_tasks_by_index():
    inst = make_instance([(0, 0), (0, 0), (0, 0)], [(10, 0, 0), (20, 0, 0), (30, 0, 0)])
    assert routes(solve_sc_mdc_ta(inst)) == {"U1": ["T1"], "U2": ["T2"], "U3": ["T3"]}


def test_same_input_same_output():
    inst = generate(5, ScenarioConfig(tasks=60, uavs=5, takeoff="center"))
    a, b = solve_sc_mdc_ta(inst), solve_sc_mdc_ta(inst)
    assert a.routes == b.routes and a.objective_s == b.objective_s


FAMILIES = list(itertools.product(TAKEOFFS, DISTRIBUTIONS, HOVERS, (2, 3, 4)))


@pytest.mark.parametrize(("takeoff", "distribution", "hover", "m"), FAMILIES)
def test_generated_scenarios(takeoff, distribution, hover, m):
    inst = generate(1, ScenarioConfig(takeoff=takeoff, distribution=distribution, hover=hover,
                                      uavs=m))
    literal = solve_sc_mdc_ta(inst)
    assert literal.unserved == []  # the literal algorithm serves every task
    strict = solve_sc_mdc_ta(inst, strict=True)
    assert strict.violations == []  # strict mode never breaks a constraint
    assert strict.status in ("feasible", "incomplete")
