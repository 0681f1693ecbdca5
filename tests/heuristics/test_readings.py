"""The readings of the paper as options of the heuristics: each changes a decision on a
hand-built instance, and is only what it says."""

from __future__ import annotations

import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from mdcopt.errors import OptionError
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.heuristics.cd_mdc_ta import solve_cd_mdc_ta
from mdcopt.heuristics.sc_mdc_ta import solve_sc_mdc_ta
from mdcopt.heuristics.simulation import Timing
from mdcopt.instance import Task
from mdcopt.registry import solve

from ..conftest import make_instance


def _two_uavs_one_late_task():
    # At t = 0, U1 takes T1 (10 m, done at 1 s) and U2 takes T2 (30 m, done at 3 s).
    # T3 at 45 m: 35 m from U1, 25 m from U2.
    return make_instance([(0, 0), (100, 0)], [(10, 0, 0), (70, 0, 0), (45, 0, 0)])


def test_events_let_the_first_idle_uav_take_the_task_alone():
    result = solve_sc_mdc_ta(_two_uavs_one_late_task())
    assert result.routes == {"U1": ["T1", "T3"], "U2": ["T2"]}


@pytest.mark.parametrize("timing", ["slots:5", "rounds"])
def test_slots_and_rounds_put_both_uavs_in_one_auction(timing):
    # Both decide together (at 5 s, at 3 s): U2 waits 2.5 s for T3, U1 3.5 s: U2 wins.
    result = solve_sc_mdc_ta(_two_uavs_one_late_task(), timing=timing)
    assert result.routes == {"U1": ["T1"], "U2": ["T2", "T3"]}


def test_a_short_slot_changes_nothing_here():
    # U1 finishes at 1 s exactly, the end of its 1 s slot: it decides alone, as with events.
    result = solve_sc_mdc_ta(_two_uavs_one_late_task(), timing="slots:1")
    assert result.routes == {"U1": ["T1", "T3"], "U2": ["T2"]}


def test_the_wait_for_a_slot_counts_for_the_deadline_but_not_in_the_plan():
    # T2 is reachable by 2 s (deadline 2.5 s) straight after T1, not after waiting to 5 s.
    inst = make_instance([(0, 0)], [(10, 0, 0), Task("T2", 20, 0, 0, deadline_s=2.5)])
    assert solve_sc_mdc_ta(inst).routes == {"U1": ["T1", "T2"]}
    waited = solve_sc_mdc_ta(inst, strict=True, timing="slots:5")
    assert waited.routes == {"U1": ["T1"]} and waited.unserved == ["T2"]
    # The plan flown is scored without waits: T1's finish is its flight, 1 s.
    assert waited.avg_completion_s == pytest.approx(2.0)  # 1 s out, 1 s home


def test_cd_task_first_gives_each_task_its_closest_idle_uav():
    inst = make_instance([(0, 0), (100, 0)], [(55, 0, 0), (-60, 0, 0)])
    assert solve_cd_mdc_ta(inst).routes == {"U1": ["T1"], "U2": ["T2"]}
    # T1 first: U2 is closer to it (45 m against 55 m); T2 goes to U1.
    assert solve_cd_mdc_ta(inst, order="task-first").routes == {"U1": ["T2"], "U2": ["T1"]}


def test_cd_task_first_with_one_idle_uav_takes_the_tasks_in_index_order():
    inst = make_instance([(0, 0)], [(100, 0, 0), (10, 0, 0)])
    assert solve_cd_mdc_ta(inst).routes == {"U1": ["T2", "T1"]}
    assert solve_cd_mdc_ta(inst, order="task-first").routes == {"U1": ["T1", "T2"]}


@pytest.mark.parametrize(("text", "expected"), [
    ("events", Timing()), ("rounds", Timing("rounds")), ("slots:5", Timing("slots", 5.0)),
    ("slots:0.5", Timing("slots", 0.5))])
def test_timing_parse(text, expected):
    assert Timing.parse(text) == expected


@pytest.mark.parametrize("text", ["slots", "slots:", "slots:0", "slots:-1", "slots:nan",
                                  "slots:inf", "slots:x", "events:5", "rounds:2", "often"])
def test_bad_timing_is_an_option_error(text):
    with pytest.raises(OptionError) as err:
        Timing.parse(text)
    assert err.value.field == "timing"


def test_options_go_through_the_registry_and_are_checked():
    inst = _two_uavs_one_late_task()
    assert solve(inst, "sc-mdc-ta-strict", timing="rounds").routes["U2"] == ["T2", "T3"]
    assert solve(inst, "cd-mdc-ta", order="task-first").method == "cd-mdc-ta"
    with pytest.raises(OptionError):
        solve(inst, "cd-mdc-ta", order="sideways")
    with pytest.raises(OptionError):
        solve(inst, "sc-mdc-ta", order="task-first")  # CD-MDC-TA's option only


@settings(max_examples=15, deadline=None)
@given(seed=st.integers(0, 10_000), slot=st.sampled_from(["slots:1", "slots:7", "rounds"]))
def test_every_timing_serves_each_task_at_most_once_and_strict_breaks_nothing(seed, slot):
    inst = generate(seed, ScenarioConfig(tasks=15, uavs=3))
    for method in ("sc-mdc-ta-strict", "sc-mdc-ta", "cd-mdc-ta"):
        result = solve(inst, method, timing=slot)
        served = [t for route in result.routes.values() for t in route]
        assert len(served) == len(set(served))
        assert sorted(served + result.unserved) == sorted(t.id for t in inst.tasks)
        if method == "sc-mdc-ta-strict":
            assert result.violations == []
