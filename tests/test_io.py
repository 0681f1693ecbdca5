"""Parsing, round trips, and every deliberately broken file in tests/data/broken."""

from pathlib import Path

import pytest

from mdcopt import io
from mdcopt.cli import main
from mdcopt.errors import InputError
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.instance import RotaryWingEnergy

DATA = Path(__file__).parent / "data"
BROKEN = DATA / "broken"

# file -> the field the one-line error must name
EXPECTED_FIELD = {
    "missing_transmission.json": "tasks[0].transmission_s",
    "missing_tasks.json": "'tasks'",
    "mistyped_speed.json": "uavs[0].speed_mps",
    "misspelled_field.json": "uavs[1].sped_mps",
    "negative_speed.json": "uavs[1].speed_mps",
    "zero_speed.json": "uavs[0].speed_mps",
    "negative_battery.json": "uavs[0].battery_j",
    "negative_transmission.json": "tasks[1].transmission_s",
    "duplicate_uav_id.json": "uavs[1].id",
    "duplicate_task_id.json": "tasks[2].id",
    "no_uavs.json": "'uavs'",
    "unknown_energy_model.json": "energy.model",
    "bool_as_number.json": "tasks[0].x",
    "tasks_not_list.json": "'tasks'",
    "negative_coverage.json": "'coverage_radius_m'",
    "bad_gain_form.json": "channel.gain_form",
    "nan_coordinate.json": "tasks[0].x",
    "infinite_deadline.json": "tasks[0].deadline_s",
    "malformed.json": "not valid JSON",
    "duplicate_key.json": "'uavs[1].x'",
    "huge_coordinate.json": "tasks[0].x",
    "tiny_speed.json": "uavs[0].speed_mps",
    "huge_transmission.json": "tasks[1].transmission_s",
    "tiny_tip_speed.json": "energy.tip_speed_mps",
    "huge_power.json": "energy.fly_power_w",
    "huge_integer_battery.json": "uavs[0].battery_j",
    "digits_deadline.json": "tasks[0].deadline_s",
    "deep_nesting.json": "nested too deeply",
    "not_utf8.json": "not UTF-8",
    "plan_duplicate_uav.json": "'routes.U1'",
    "not_an_object.json": "must be an object",
    "plan_unknown_task.json": "routes.U1[1]",
    "plan_unknown_uav.json": "routes.U7",
    "plan_not_list.json": "routes.U1",
    "plan_no_routes.json": "'routes'",
}


def test_every_broken_file_has_an_expectation():
    assert sorted(p.name for p in BROKEN.glob("*.json")) == sorted(EXPECTED_FIELD)


@pytest.mark.parametrize("name", sorted(EXPECTED_FIELD))
def test_broken_file_exits_2_with_one_line(name, capsys):
    path = BROKEN / name
    if name.startswith("plan_"):
        code = main(["evaluate", str(DATA / "tiny.json"), str(path)])
    else:
        code = main(["info", str(path)])
    out, err = capsys.readouterr()
    assert code == 2
    assert out == ""
    lines = err.strip().splitlines()
    assert len(lines) == 1, err
    assert str(path) in lines[0]
    assert EXPECTED_FIELD[name] in lines[0]
    assert "Traceback" not in err


def test_misspelled_field_suggests_the_right_name():
    with pytest.raises(InputError, match="did you mean 'speed_mps'"):
        io.read_instance(BROKEN / "misspelled_field.json")


def test_missing_file_is_bad_input(tmp_path, capsys):
    assert main(["info", str(tmp_path / "nope.json")]) == 2
    assert "nope.json" in capsys.readouterr().err


def test_defaults_where_absent():
    inst = io.parse_instance('{"uavs": [{"id": "U1", "x": 0, "y": 0}], '
                             '"tasks": [{"id": "T1", "x": 1, "y": 2, "transmission_s": 0}]}')
    u, t = inst.uavs[0], inst.tasks[0]
    assert (u.altitude_m, u.speed_mps, u.battery_j) == (20.0, 25.0, None)
    assert (t.tx_power_w, t.deadline_s) == (0.1, None)
    assert (inst.energy.fly_power_at_w(25.0), inst.hover_power_w) == (87.0, 60.0)
    assert inst.coverage_radius_m is None and inst.comm_radius_m is None


def test_instance_round_trip_is_exact():
    inst = generate(3, ScenarioConfig(tasks=15, energy=RotaryWingEnergy()))
    text = io.dumps(io.instance_to_dict(inst))
    again = io.parse_instance(text)
    assert again == inst
    assert io.dumps(io.instance_to_dict(again)) == text


def test_result_document_is_a_plan(two_task_instance):
    from mdcopt.evaluator import evaluate
    from mdcopt.plan import Plan

    plan = Plan.from_routes(two_task_instance, {"U1": ["T2", "T1"]})
    doc = evaluate(two_task_instance, plan).to_dict()
    again = io.plan_from_dict(doc, two_task_instance)
    assert again == plan
