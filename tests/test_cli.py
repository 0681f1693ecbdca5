"""The command line, tested by calling main()."""

import json
from pathlib import Path

import pytest

from mdcopt.cli import main

DATA = Path(__file__).parent / "data"
EXAMPLE = Path(__file__).parent.parent / "examples" / "demo.json"

RESULT_KEYS = {"instance", "method", "objective", "status", "objective_s", "avg_completion_s",
               "makespan_s", "total_energy_j", "bound_s", "gap", "routes", "completion_s",
               "energy_j", "flight_m", "unserved", "violations", "runtime_s", "schedule"}


def test_help_lists_commands(capsys):
    assert main(["--help"]) == 0
    out = capsys.readouterr().out
    for command in ("evaluate", "solve", "generate", "demo"):
        assert command in out
    for command in ("evaluate", "solve", "generate", "demo", "info"):
        assert main([command, "--help"]) == 0


def test_evaluate_json_is_one_document(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"routes": {"U1": ["T1", "T3"], "U2": ["T2"]}}))
    assert main(["evaluate", str(DATA / "tiny.json"), str(plan), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert set(doc) >= RESULT_KEYS
    assert doc["status"] == "feasible"
    assert doc["routes"] == {"U1": ["T1", "T3"], "U2": ["T2"]}
    # U1: 50 + 44.72 + 80 m; U2: 50 + 50 m... check one by hand: U2 (100,0)->T2 (70,40)
    # = 50 m, back 50 m: 10 s flight + 1 s hover = 11 s.
    assert doc["completion_s"]["U2"] == pytest.approx(11.0)


def test_evaluate_table(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"routes": {"U1": ["T1"]}}))
    assert main(["evaluate", str(DATA / "tiny.json"), str(plan)]) == 0
    out = capsys.readouterr().out
    assert "status incomplete" in out
    assert "unserved (2): T2, T3" in out


def test_result_file_is_a_plan(tmp_path, capsys):
    out = tmp_path / "result.json"
    assert main(["solve", str(EXAMPLE), "--method", "cd-mdc-ta", "-o", str(out)]) == 0
    capsys.readouterr()
    assert main(["evaluate", str(EXAMPLE), str(out), "--json"]) == 0
    again = json.loads(capsys.readouterr().out)
    first = json.loads(out.read_text())
    assert again["objective_s"] == pytest.approx(first["objective_s"])


def test_generate_same_seed_same_bytes(tmp_path, capsys):
    a, b = tmp_path / "a.json", tmp_path / "b.json"
    args = ["--tasks", "9", "--uavs", "2", "--takeoff", "edge", "--hover", "10-30"]
    assert main(["generate", "--seed", "4", "-o", str(a), *args]) == 0
    assert main(["generate", "--seed", "4", "-o", str(b), *args]) == 0
    assert a.read_bytes() == b.read_bytes()
    assert main(["info", str(a)]) == 0
    assert "2, 9" in capsys.readouterr().out


@pytest.mark.parametrize(("args", "field"), [
    (["--coverage-radius-m", "50"], "--coverage-radius-m"),
    (["--noise-w", "-1"], "--noise-w"),
    (["--hover", "5-1"], "--hover"),
    (["--uavs", "0"], "--uavs"),
])
def test_generate_bad_options(tmp_path, capsys, args, field):
    assert main(["generate", "--seed", "1", "-o", str(tmp_path / "x.json"), *args]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and field in err[0]


def test_unknown_method_is_a_usage_error(capsys):
    assert main(["solve", str(EXAMPLE), "--method", "magic"]) == 2


def test_demo_writes_route_map(tmp_path, capsys):
    assert main(["demo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    for method in ("sc-mdc-ta", "cd-mdc-ta", "pyvrp"):
        assert method in out
        assert json.loads((tmp_path / f"{method}.json").read_text())["method"] == method
    assert (tmp_path / "routes.png").read_bytes()[:4] == b"\x89PNG"
    assert (tmp_path / "exact_trace.png").read_bytes()[:4] == b"\x89PNG"
    assert json.loads((tmp_path / "exact.json").read_text())["trace"]


def test_solve_exact_json(capsys):
    assert main(["solve", str(DATA / "golden_1.json"), "--exact", "--json",
                 "--time-limit", "30"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["method"] == "exact" and doc["status"] == "optimal"
    assert doc["bound_s"] == pytest.approx(doc["objective_s"], rel=1e-9)
    assert doc["gap"] == pytest.approx(0.0, abs=1e-9)
    golden = json.loads((DATA / "golden_optima.json").read_text())["golden_1"]["avg"]
    assert doc["objective_s"] == pytest.approx(golden, rel=1e-9)


def test_solve_exact_makespan_and_compact(capsys):
    assert main(["solve", str(DATA / "tiny.json"), "--exact", "--objective", "makespan",
                 "--model", "compact", "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["status"] == "optimal" and doc["objective"] == "makespan"


@pytest.mark.parametrize("objective", ["avg", "makespan"])
def test_solve_exact_with_the_arc_model(capsys, objective):
    assert main(["solve", str(DATA / "golden_2.json"), "--exact", "--model", "arcs",
                 "--objective", objective, "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    golden = json.loads((DATA / "golden_optima.json").read_text())["golden_2"][objective]
    assert doc["status"] == "optimal" and doc["exact"]["model"] == "arcs"
    assert doc["objective_s"] == pytest.approx(golden, rel=1e-9)
    assert main(["solve", str(DATA / "golden_2.json"), "--exact", "--model", "arcs",
                 "--allow-drop"]) == 2
    err = capsys.readouterr().err
    assert "--allow-drop" in err and len(err.strip().splitlines()) == 1


def test_solve_option_errors(capsys):
    assert main(["solve", str(EXAMPLE), "--method", "cd-mdc-ta", "--time-limit", "3"]) == 2
    assert "--time-limit" in capsys.readouterr().err
    assert main(["solve", str(EXAMPLE), "--exact", "--time-limit", "-1"]) == 2
    assert main(["solve", str(EXAMPLE), "--method", "cd-mdc-ta", "--strict"]) == 2


def test_unknown_pyomo_solver_is_refused_in_one_line(capsys):
    code = main(["solve", str(DATA / "tiny.json"), "--exact", "--solver", "no-such-solver",
                 "--json"])
    assert code == 2
    out, err = capsys.readouterr()
    assert out == "" and "Traceback" not in err
    assert err.count("\n") == 1 and "--solver" in err and "no-such-solver" in err


def test_evaluate_text_has_routes_and_the_task_table(tmp_path, capsys):
    plan = tmp_path / "plan.json"
    plan.write_text(json.dumps({"routes": {"U1": ["T1", "T3"], "U2": ["T2"]}}))
    assert main(["evaluate", str(DATA / "tiny.json"), str(plan), "--tasks"]) == 0
    out = capsys.readouterr().out
    assert "U1  depot > T1 > T3 > depot" in out
    assert "task  UAV  arrival_s  finish_s  deadline_s  slack_s" in out


def test_verbose_prints_progress_lines_on_stderr(capsys):
    assert main(["solve", str(DATA / "golden_1.json"), "--exact", "-v", "--json"]) == 0
    captured = capsys.readouterr()
    lines = [x for x in captured.err.splitlines() if x.startswith("exact ")]
    assert len(lines) >= 3 and "incumbent" in lines[-1] and "bound" in lines[-1]
    assert lines[-1].split()[3] == "end"
    json.loads(captured.out)  # stdout stays one JSON document
    assert main(["solve", str(DATA / "golden_1.json"), "--exact", "--json"]) == 0
    assert capsys.readouterr().err == ""


def test_verbose_is_for_the_exact_solver_only(capsys):
    assert main(["solve", str(EXAMPLE), "--method", "cd-mdc-ta", "-v"]) == 2
    assert "--verbose" in capsys.readouterr().err


def test_solve_pyvrp_json_and_its_refusals(capsys):
    golden = str(DATA / "golden_1.json")
    assert main(["solve", golden, "--method", "pyvrp", "--json", "--time-limit", "0.5"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["method"] == "pyvrp" and doc["status"] == "feasible"
    assert main(["solve", golden, "--method", "pyvrp", "--objective", "makespan", "--json",
                 "--time-limit", "0.5"]) == 0
    doc = json.loads(capsys.readouterr().out)
    assert doc["objective"] == "makespan" and doc["status"] == "feasible"
    assert main(["solve", golden, "--method", "pyvrp", "--allow-drop"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--allow-drop" in err[0] and "Traceback" not in err[0]
