"""TSPLIB and VRPLIB files (read by vrplib) mapped onto instances, on hand-written files."""

from __future__ import annotations

from pathlib import Path

import pytest

from mdcopt import io
from mdcopt.cli import main
from mdcopt.errors import InputError
from mdcopt.evaluator import evaluate
from mdcopt.formats import read_instance_file
from mdcopt.models.exact import solve_exact
from mdcopt.plan import Plan

FORMATS = Path(__file__).parent / "data" / "formats"


def test_tsplib_is_one_uav_at_the_first_node_with_the_tour_length_as_objective():
    inst = read_instance_file(FORMATS / "square.tsp")
    assert (inst.m, inst.n, inst.name) == (1, 3, "square")
    u = inst.uavs[0]
    assert (u.x, u.y, u.speed_mps, u.battery_j) == (0.0, 0.0, 1.0, None)
    assert all(t.transmission_s == 0 and t.deadline_s is None for t in inst.tasks)
    # The 3 x 4 rectangle: its perimeter, 14, unrounded distances.
    assert solve_exact(inst, "avg", time_limit_s=10).objective_s == pytest.approx(14.0)
    assert read_instance_file(FORMATS / "square.tsp", uavs=3).m == 3


def test_vrplib_maps_depots_vehicles_service_windows_and_distance():
    inst = read_instance_file(FORMATS / "tw.vrp")
    # VEHICLES 3 over the depots (nodes 1 and 2) in turn.
    assert [(u.x, u.y) for u in inst.uavs] == [(0.0, 0.0), (30.0, 40.0), (0.0, 0.0)]
    assert all(u.speed_mps == 1.0 and u.battery_j == 100.0 for u in inst.uavs)
    assert [t.id for t in inst.tasks] == ["T3", "T4", "T5"]
    # deadline = the window's late end (latest start) + the service time.
    assert [(t.transmission_s, t.deadline_s) for t in inst.tasks] == [
        (2.0, 52.0), (3.0, 63.0), (1.5, 201.5)]
    # DISTANCE is a route-length limit: 1 J per metre, no hover energy.
    plan = Plan.from_routes(inst, {"U1": ["T3", "T4"]})
    r = evaluate(inst, plan, allow_drop=True)
    assert r.energy_j["U1"] == pytest.approx(r.flight_m["U1"])
    too_long = evaluate(inst, Plan.from_routes(inst, {"U1": ["T5"]}), allow_drop=True)
    assert [v.constraint for v in too_long.violations] == ["energy"]  # 200 m > 100


def test_capacity_is_refused_unless_ignored(capsys):
    with pytest.raises(InputError, match="CAPACITY"):
        read_instance_file(FORMATS / "cap.vrp")
    inst = read_instance_file(FORMATS / "cap.vrp", ignore_capacity=True)
    assert (inst.m, inst.n) == (1, 2)
    assert main(["info", str(FORMATS / "cap.vrp")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "cap.vrp" in err and "--ignore-capacity" in err


def test_a_window_that_opens_after_zero_is_refused():
    with pytest.raises(InputError, match="needs waiting"):
        read_instance_file(FORMATS / "late_open.vrp")


def test_convert_writes_the_instance_json(tmp_path, capsys):
    out = tmp_path / "tw.json"
    assert main(["convert", str(FORMATS / "tw.vrp"), "-o", str(out), "--uavs", "2"]) == 0
    inst = io.read_instance(out)
    assert inst.m == 2 and inst == read_instance_file(FORMATS / "tw.vrp", uavs=2)


def test_solve_reads_the_formats_directly(capsys):
    assert main(["solve", str(FORMATS / "square.tsp"), "--exact", "--json"]) == 0
    assert '"status": "optimal"' in capsys.readouterr().out
