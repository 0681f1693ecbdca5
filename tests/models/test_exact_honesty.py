"""What the exact solver says at its edges: infeasible only when proven (and then on
every model), the whole time limit and not more, the best bound it proved, every
option honoured or refused, Ctrl-C, the trace."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path
from typing import ClassVar

import highspy
import pyomo.environ as pyo
import pytest
from pyomo.contrib.appsi.solvers import Highs

from mdcopt import io
from mdcopt.errors import MdcoptError, OptionError
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.models import context as context_module
from mdcopt.models.budget import TimeBudget
from mdcopt.models.exact import MODELS, solve_exact

DATA = Path(__file__).parent.parent / "data"
INFEASIBLE = sorted((DATA / "infeasible").glob("*.json"))


@pytest.mark.parametrize("model", MODELS)
@pytest.mark.parametrize("path", INFEASIBLE, ids=lambda p: p.stem)
def test_proven_infeasible_instances_are_infeasible_under_every_model(path, model):
    # Every task can be served alone, so the cheap checks see nothing: the search must
    # prove it (two UAVs, three tasks whose deadlines allow one each; a battery that
    # covers each round trip but not both).
    instance = io.read_instance(path)
    result = solve_exact(instance, "avg", time_limit_s=30, model=model)
    assert result.status == "infeasible", result.message
    assert result.message.startswith("infeasible: ")


@pytest.mark.parametrize("path", INFEASIBLE, ids=lambda p: p.stem)
def test_infeasible_instances_with_drops_serve_what_they_can(path):
    result = solve_exact(io.read_instance(path), "avg", time_limit_s=30, allow_drop=True)
    assert result.status == "optimal"
    assert len(result.unserved) == 1


def test_makespan_solve_stays_within_its_limit():
    # A 20-task class of two UAVs: the subset table, column generation and the master
    # over its enumerated routes used to run 5-20 s past a 5 s limit.
    instance = generate(1, ScenarioConfig(tasks=20, uavs=2, takeoff="center"))
    start = time.perf_counter()
    result = solve_exact(instance, "makespan", time_limit_s=3.0)
    wall = time.perf_counter() - start
    assert wall <= 3.0 * 1.1 + 2.0
    assert result.status in ("optimal", "feasible")
    if result.status == "feasible":
        assert result.runtime_s >= 0.9 * 3.0
        assert result.bound_s is not None and result.bound_s > 0


@pytest.fixture(scope="module")
def edge50() -> dict:
    instance = generate(500, ScenarioConfig(tasks=50, takeoff="edge"))
    start = time.perf_counter()
    result = solve_exact(instance, "avg", time_limit_s=20.0)
    return {"result": result, "wall": time.perf_counter() - start}


def test_unproven_solve_uses_its_limit_and_proves_a_real_bound(edge50):
    result, wall = edge50["result"], edge50["wall"]
    if result.status == "optimal":
        pytest.skip("proven within the limit on this machine")
    assert result.status == "feasible"
    assert result.runtime_s >= 0.9 * 20.0 and wall <= 20.0 * 1.1 + 2.0
    # The trivial bound ("someone flies to the farthest task") was 29.4 here.
    assert result.bound_s >= 0.9 * result.objective_s
    assert "stopped: time limit" in result.message


def test_trace_is_ordered_and_its_bounds_never_decrease(edge50):
    result = edge50["result"]
    trace = result.to_dict()["trace"]
    times = [t for t, _, _ in trace]
    bounds = [b for _, _, b in trace if b is not None]
    incumbents = [i for _, i, _ in trace if i is not None]
    assert times == sorted(times) and len(trace) >= 3
    assert bounds == sorted(bounds)
    assert incumbents == sorted(incumbents, reverse=True)
    assert trace[-1][1] == pytest.approx(result.objective_s)
    assert trace[-1][2] == pytest.approx(result.bound_s)


def test_trace_of_a_proven_solve_ends_at_the_optimum():
    result = solve_exact(io.read_instance(DATA / "golden_1.json"), "avg", time_limit_s=30)
    assert result.status == "optimal"
    _, incumbent, bound = result.extra["trace"][-1]
    assert incumbent == bound == pytest.approx(result.objective_s)


@pytest.mark.parametrize("options", [{"model": "typo"}, {"objective": "mean"},
                                     {"time_limit_s": 0}, {"time_limit_s": float("nan")},
                                     {"solver": "no-such-solver"},
                                     {"model": "arcs", "allow_drop": True}])
def test_bad_options_are_refused_before_any_work(options):
    instance = io.read_instance(DATA / "tiny.json")
    with pytest.raises(OptionError) as err:
        solve_exact(instance, **options)
    assert isinstance(err.value, ValueError) and isinstance(err.value, MdcoptError)
    assert err.value.field in options


class CountingHighs(type(pyo.SolverFactory("appsi_highs"))):  # type: ignore[misc]
    """HiGHS under another name: a stand-in for gurobi, cplex or scip."""

    calls: ClassVar[list[float]] = []

    def solve(self, model, *args, **kwargs):
        CountingHighs.calls.append(self.config.time_limit)
        return super().solve(model, *args, **kwargs)


@pytest.fixture
def other_solver():
    pyo.SolverFactory.register("mdcopt_test_solver", doc="HiGHS, counted")(CountingHighs)
    CountingHighs.calls = []
    yield "mdcopt_test_solver"
    pyo.SolverFactory.unregister("mdcopt_test_solver")


@pytest.mark.parametrize("model", ["auto", "routes", "compact"])
def test_another_solver_reaches_the_integer_models(other_solver, model):
    instance = io.read_instance(DATA / "golden_2.json")
    result = solve_exact(instance, "avg", time_limit_s=30, solver=other_solver, model=model)
    assert result.status == "optimal"
    assert CountingHighs.calls and all(0 < t <= 30 for t in CountingHighs.calls)


def test_another_solver_is_refused_by_the_highs_only_model(other_solver):
    with pytest.raises(OptionError, match="arc model runs on HiGHS only"):
        solve_exact(io.read_instance(DATA / "tiny.json"), solver=other_solver, model="arcs")


def test_no_solver_call_gets_a_time_that_is_not_positive(monkeypatch):
    # A clock that jumps 0.25 s at every reading runs out between any two calls.
    class Jumping:
        now = 0.0

        def __call__(self) -> float:
            Jumping.now += 0.25
            return Jumping.now

    real = context_module.TimeBudget
    monkeypatch.setattr(context_module, "TimeBudget",
                        lambda limit_s: real(limit_s, clock=Jumping()))
    limits: list[float] = []
    real_set = highspy.Highs.setOptionValue

    def record(self, name, value):
        if name == "time_limit":
            limits.append(value)
        return real_set(self, name, value)

    monkeypatch.setattr(highspy.Highs, "setOptionValue", record)
    real_solve = Highs.solve

    def record_appsi(self, model, *args, **kwargs):
        limits.append(self.config.time_limit)
        return real_solve(self, model, *args, **kwargs)

    monkeypatch.setattr(Highs, "solve", record_appsi)
    for name in ("golden_1", "golden_3"):
        for model in MODELS:
            result = solve_exact(io.read_instance(DATA / f"{name}.json"), "avg",
                                 time_limit_s=40.0, model=model)
            assert result.status in ("optimal", "feasible", "no_solution")
    assert limits and min(limits) > 0


def test_budget_never_hands_out_a_time_that_is_not_positive():
    ticks = iter([0.0, 0.5, 2.0, 3.0])
    budget = TimeBudget(1.0, clock=lambda: next(ticks))
    assert budget.call_limit_s() == pytest.approx(0.5)
    with pytest.raises(Exception, match="time limit"):
        budget.call_limit_s()
    assert budget.left_s() == 0.0


@pytest.mark.parametrize("model,after_s,radius", [("auto", 4.0, 0.0), ("compact", 5.0, 0.0),
                                                  ("auto", 8.0, 50.0)])
def test_ctrl_c_returns_the_best_plan_with_exit_130(tmp_path, model, after_s, radius):
    path = tmp_path / "inst.json"
    tasks = 50 if model == "auto" else 20
    path.write_text(io.dumps(io.instance_to_dict(generate(
        500, ScenarioConfig(tasks=tasks, takeoff="edge", collection_radius_m=radius)))))
    proc = subprocess.Popen([sys.executable, "-m", "mdcopt", "solve", str(path), "--exact",
                             "--model", model, "--time-limit", "120", "--json"],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            env={**os.environ, "PYTHONUNBUFFERED": "1"})
    time.sleep(after_s)
    proc.send_signal(signal.SIGINT)
    sent = time.perf_counter()
    out, err = proc.communicate(timeout=30)
    # It stops at the interrupt, not at its 120 s limit. How fast is not a unit test's
    # business (HiGHS polls its interrupt callbacks more or less often by phase: measured
    # 0.3-2.7 s on this machine); only that it does not run on.
    assert time.perf_counter() - sent < 10.0
    assert proc.returncode == 130, err
    assert "Traceback" not in err
    doc = json.loads(out)
    assert doc["message"].startswith("interrupted")
    assert doc["status"] in ("feasible", "no_solution")
    assert doc["runtime_s"] < after_s + 10.0


def test_no_solution_reports_the_bound_it_proved():
    # A search the limit stopped before any plan still proved its bound on every plan.
    from mdcopt.models.context import Outcome, SolveContext

    class Late:
        now = 0.0

        def __call__(self) -> float:
            Late.now += 10.0
            return Late.now

    instance = io.read_instance(DATA / "golden_1.json")
    ctx = SolveContext.create(instance, "avg", 5.0)
    ctx.budget = TimeBudget(5.0, clock=Late())
    ctx.raise_bound(1.5, "a stub")
    result = ctx.result(Outcome(), "arcs")
    assert result.status == "no_solution"
    assert result.bound_s == 1.5 and result.gap is None
    assert result.to_dict()["bound_s"] == 1.5
