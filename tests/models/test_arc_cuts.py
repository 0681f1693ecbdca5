"""The arc model with lazy cuts: exact on tiny instances, valid cuts, named components."""

from __future__ import annotations

import functools
import itertools
import math

import numpy as np
import pyomo.environ as pyo
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from pyomo.contrib.appsi.base import TerminationCondition

from mdcopt.generator import ScenarioConfig, generate
from mdcopt.instance import Instance, Task, Uav
from mdcopt.models.arcs import driver as driver_module
from mdcopt.models.arcs.battery_count_cuts import BatteryCountSeparator
from mdcopt.models.arcs.cap_probes import probe_caps
from mdcopt.models.arcs.cuts import (
    EnergySeparator,
    _late_tail,
    energy_cut,
    first_late,
    route_cuts,
    violated_class_sets,
    violated_sets,
)
from mdcopt.models.arcs.driver import route_branches, solve_arcs
from mdcopt.models.arcs.makespan_cuts import RouteTimeSeparator, route_time_cut
from mdcopt.models.arcs.model import (
    add_energy_flows,
    add_time_flows,
    arc_values,
    build_arc_model,
    leg_s,
    read_solution,
    set_plan,
)
from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import route_cost_s, route_energy_j
from mdcopt.models.context import SolveContext
from mdcopt.models.highs import (
    BoundStop,
    ImprovingSolutions,
    exact_highs,
    primal_values,
    solve_appsi,
)
from mdcopt.models.routes import cap_enumeration
from mdcopt.tolerances import proves

from ..conftest import make_instance
from .brute_force import brute_force
from .test_exact import check_against_brute_force, tiny


def shared_depot(seed: int) -> Instance:
    """Two or three identical UAVs at one depot (one class of several UAVs), with
    deadlines and a battery that force several routes."""
    rng = np.random.default_rng(1000 + seed)
    m = int(rng.integers(2, 4))
    x, y = map(float, rng.uniform(300, 700, 2))
    battery = float(rng.uniform(0.5, 0.9) * 87 * 2400 / 15)
    uavs = [Uav(f"U{i + 1}", x, y, altitude_m=20.0, speed_mps=15.0, battery_j=battery)
            for i in range(m)]
    tasks = [Task(f"T{j + 1}", *map(float, rng.uniform(0, 1000, 2)),
                  transmission_s=float(rng.uniform(0, 10)),
                  deadline_s=float(rng.uniform(40, 120)) if rng.random() < 0.6 else None)
             for j in range(int(rng.integers(4, 7)))]
    return make_instance(uavs, tasks, coverage_radius_m=2000.0, comm_radius_m=2000.0,
                         name=f"shared-{seed}")



@pytest.fixture(autouse=True)
def _arc_model_alone(monkeypatch):
    # These tests are about the arc model: the cap enumeration, which proves these
    # small makespan instances before it runs, has its own (test_cap_enumeration).
    monkeypatch.setattr(cap_enumeration, "route_cap_enumeration", lambda ctx: False)

def _check(instance: Instance, objective: str) -> None:
    check_against_brute_force(instance, objective, model="arcs")


@pytest.mark.parametrize("objective", ["avg", "makespan"])
@pytest.mark.parametrize("seed", range(10))
def test_arc_model_matches_exhaustive_search(seed, objective):
    _check(tiny(seed, n_max=7 if seed < 2 else 6), objective)


@pytest.mark.parametrize("objective", ["avg", "makespan"])
@pytest.mark.parametrize("seed", range(8))
def test_arc_model_with_a_class_of_several_uavs(seed, objective):
    # Several routes leave one depot: the cuts must not assume a single route per depot.
    _check(shared_depot(seed), objective)


def test_shared_depot_instances_bind_deadlines_and_battery():
    from mdcopt.heuristics.cd_mdc_ta import solve_cd_mdc_ta

    kinds = set()
    several = 0
    for seed in range(8):
        instance = shared_depot(seed)
        kinds.update(v.constraint for v in solve_cd_mdc_ta(instance).violations)
        truth = brute_force(instance, "avg")
        several += truth is not None and sum(1 for r in truth[1] if r) > 1
    assert {"deadline", "energy"} <= kinds
    assert several >= 3


def test_subtour_is_found_by_the_separation():
    instance = tiny(0, n_max=7)
    model, data = build_arc_model(instance, "avg")
    for var in model.x.values():
        var.set_value(0)
    # Class 0's depot -> its first task and back, and a loop through two other tasks.
    c, k = 0, data.datas[0].size
    assert k >= 3
    loop = [b for b in range(2, k + 1)
            if (c, 2, b) in model.A and (c, b, 2) in model.A and b != 2][:1]
    assert loop
    model.x[c, 0, 1].set_value(1)
    model.x[c, 1, 0].set_value(1)
    model.x[c, 2, loop[0]].set_value(1)
    model.x[c, loop[0], 2].set_value(1)
    routes, loops = read_solution(model, data)
    assert routes[c] == [[1]] and sorted(loops[c][0]) == sorted([2, loop[0]])
    tasks = {int(data.datas[c].tasks[b - 1]) for b in (2, loop[0])}
    assert any(tasks <= found for found in violated_sets(model, instance.n, arc_values(model)))
    assert any(cc == c and {2, loop[0]} <= nodes for cc, nodes, _ in violated_class_sets(
        model, data, arc_values(model)))


def test_warm_start_plan_reads_back():
    instance = generate(1, ScenarioConfig(tasks=8, uavs=3))
    from mdcopt.models.routing import ortools_routes

    routes = ortools_routes(instance, "avg", 1.0)
    assert routes is not None
    model, data = build_arc_model(instance, "avg")
    set_plan(model, data, routes)
    read, loops = read_solution(model, data)
    assert not any(loops)
    flat = sorted(tuple(int(data.datas[c].tasks[b - 1]) for b in r)
                  for c, rs in enumerate(read) for r in rs)
    assert flat == sorted(tuple(r) for r in routes if r)


def test_no_tasks_is_optimal_at_zero():
    from mdcopt.models.exact import solve_exact

    result = solve_exact(Instance("empty", (Uav("U1", 0.0, 0.0),), ()), "avg", 5, model="arcs")
    assert result.status == "optimal" and result.objective_s == 0.0


def test_time_limit_gives_no_optimal_claim():
    instance = generate(0, ScenarioConfig(tasks=50, takeoff="center"))
    ctx = SolveContext.create(instance, "avg", 1.0)
    outcome = solve_arcs(ctx)
    assert not outcome.closed and outcome.infeasible is None
    assert ctx.budget.elapsed_s() < 1.0 + 0.1 + 2.0


def test_arc_model_components_are_named_after_the_paper():
    model, _ = build_arc_model(tiny(0), "avg")
    for name in ("every_task_once_15ef", "deadline_15d_cuts", "energy_15c_cuts",
                 "battery_15c_count_cuts",
                 "energy_15c_fleet", "subtour_cuts", "flow", "fleet_size"):
        assert getattr(model, name).doc


def _fly(model, data, c, routes):
    """Set the variables to the routes (node lists of class c), legs the model has."""
    for var in model.x.values():
        var.set_value(0)
    for route in routes:
        nodes = [0, *route, 0]
        for a, b in itertools.pairwise(nodes):
            model.x[c, a, b].set_value(1)


def _random_shared_model(seed):
    """A random generator from ``seed`` and the arc model of a shared-depot instance
    it picks."""
    rng = np.random.default_rng(seed)
    model, data = build_arc_model(shared_depot(int(rng.integers(0, 8))), "avg")
    return rng, model, data


def _route_j(cd, route):
    """Energy of a route of class nodes 1..k, J."""
    return route_energy_j(cd, [b - 1 for b in route])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_energy_cut_holds_for_routes_within_the_battery(seed):
    # The cut is claimed valid for every task set S, also for routes that enter S
    # several times: random routes within the battery, random S.
    rng, model, data = _random_shared_model(seed)
    cd = data.datas[0]
    routes, route = [], []
    for b in (rng.permutation(cd.size) + 1).tolist():
        if route and _route_j(cd, [*route, b]) > cd.battery_j:
            routes.append(route)
            route = []
        route.append(b)
    routes.append(route)
    assert all(_route_j(cd, r) <= cd.battery_j for r in routes)
    _fly(model, data, 0, routes)
    nodes = {b for b in range(1, cd.size + 1) if rng.random() < 0.5} or {1}
    energy_cut(model, data, 0, nodes)
    cut = model.energy_15c_cuts[len(model.energy_15c_cuts)]
    assert pyo.value(cut.body) <= 1e-6 * cd.battery_j


def test_energy_cut_cuts_off_a_route_over_the_battery():
    instance = shared_depot(0)
    model, data = build_arc_model(instance, "avg")
    cd = data.datas[0]
    route = list(range(1, cd.size + 1))
    assert _route_j(cd, route) > cd.battery_j
    _fly(model, data, 0, [route])
    assert route_cuts(model, data, 0, route) >= 1
    cut = model.energy_15c_cuts[len(model.energy_15c_cuts)]
    assert pyo.value(cut.body) > 0


def _fly_halves(model, c, routes):
    """Fly each route of class c at 1/2: an LP solution."""
    for var in model.x.values():
        var.set_value(0)
    for route in routes:
        for a, b in itertools.pairwise([0, *route, 0]):
            model.x[c, a, b].set_value(model.x[c, a, b].value + 0.5)


def test_energy_separator_cuts_off_half_a_route_over_the_battery():
    # The LP may fly half of a route over the battery and half of a short one (the
    # fleet row, energy_15c_fleet, sees only their sum). The separator finds a set whose
    # energy cut that solution breaks; no cut for a solution of routes within the
    # battery.
    instance = shared_depot(0)
    model, data = build_arc_model(instance, "avg")
    cd = data.datas[0]
    long_route, short_route = list(range(1, cd.size + 1)), [1]
    assert _route_j(cd, long_route) > cd.battery_j
    _fly_halves(model, 0, [long_route, short_route])
    assert EnergySeparator(model, data).separate(arc_values(model)) >= 1
    cut = model.energy_15c_cuts[1]
    assert pyo.value(cut.body) > 0
    model.energy_15c_cuts.clear()
    _fly(model, data, 0, [[b] for b in range(1, cd.size + 1)])
    assert EnergySeparator(model, data).separate(arc_values(model)) == 0


def cuts_added_on_shared_depots(monkeypatch, separator) -> int:
    """The cuts the separator class's ``separate`` adds over the arc solves of the
    eight shared-depot instances."""
    added = []
    separate = separator.separate

    def counted(self, values):
        added.append(separate(self, values))
        return added[-1]

    monkeypatch.setattr(separator, "separate", counted)
    for seed in range(8):
        solve_arcs(SolveContext.create(shared_depot(seed), "avg", 30.0))
    return sum(added)


def test_the_arc_solve_separates_energy_cuts_on_its_lps(monkeypatch):
    # The brute-force comparisons run with the energy cuts separated on the LPs: they
    # are really added on these instances.
    assert cuts_added_on_shared_depots(monkeypatch, EnergySeparator) > 0


def _relax(model: pyo.ConcreteModel, relaxed: bool) -> None:
    """The legs in [0, 1] (``relaxed``) or binary, as the loop's ``set_relaxed``."""
    for var in model.x.values():
        var.domain = pyo.UnitInterval if relaxed else pyo.Binary


def test_a_bound_stop_ends_the_mip_at_its_threshold():
    # A MIP whose bound passes the threshold stops there, with that bound (below its
    # optimum); without a threshold it runs to the optimum.
    model, _ = build_arc_model(generate(2, ScenarioConfig(tasks=8, uavs=2)), "avg")
    opt = exact_highs()
    _relax(model, True)
    root = opt.solve(model).best_objective_bound
    _relax(model, False)
    stop = BoundStop(opt)
    assert stop.active
    optimum = opt.solve(model).best_objective_bound
    assert optimum > root + 1e-6
    stop.at_least = root
    res = opt.solve(model)
    assert res.termination_condition != TerminationCondition.optimal
    assert root <= res.best_objective_bound < optimum


def test_solves_after_a_bound_stop_are_not_interrupted():
    # HiGHS keeps its interrupt flag between runs: the LP and the MIP after a MIP that
    # the bound stop ended must run to their optimum, not stop at their first poll.
    model, _ = build_arc_model(generate(2, ScenarioConfig(tasks=8, uavs=2)), "avg")
    opt, budget = exact_highs(), TimeBudget(60.0)
    _relax(model, True)
    root = solve_appsi(opt, model, budget, mip=False).best_objective_bound
    _relax(model, False)
    stop = BoundStop(opt)
    stop.at_least = root
    res = solve_appsi(opt, model, budget, mip=True)
    assert res.termination_condition != TerminationCondition.optimal
    stop.at_least = math.inf
    for relaxed in (True, False):
        _relax(model, relaxed)
        res = solve_appsi(opt, model, budget, mip=not relaxed)
        assert res.termination_condition == TerminationCondition.optimal


def test_improving_solutions_are_recorded():
    # HiGHS reports the incumbents it finds; the loop separates them too.
    model, _ = build_arc_model(generate(2, ScenarioConfig(tasks=8, uavs=2)), "avg")
    opt = exact_highs()
    _relax(model, True)
    opt.solve(model)
    _relax(model, False)
    variables = list(model.x.values())
    found = ImprovingSolutions(opt, variables)
    assert found.active
    res = opt.solve(model)
    res.solution_loader.load_vars()
    solutions = found.take()
    assert solutions and found.take() == []
    last = solutions[-1]
    assert last.shape == (len(variables),)
    assert np.allclose(last, [v.value for v in variables], atol=1e-6)


def test_branches_split_avg_by_route_count_and_keep_makespan_whole():
    assert [(b.fewest, b.most) for b in route_branches(3, "avg")] == [(1, 1), (2, 2), (3, 3)]
    assert [(b.fewest, b.most) for b in route_branches(3, "makespan")] == [(1, 3)]


class _Stopped:
    """What appsi returns for a MIP the time limit stopped, with a proven bound."""

    def __init__(self, bound_s):
        from pyomo.contrib.appsi.base import TerminationCondition

        self.termination_condition = TerminationCondition.maxTimeLimit
        self.best_objective_bound = bound_s


class _Interrupted(_Stopped):
    """What appsi returns for a MIP its interrupt callback stopped."""

    def __init__(self, bound_s):
        super().__init__(bound_s)
        self.termination_condition = TerminationCondition.interrupted


@pytest.mark.parametrize("short", [0.0, 0.5])
def test_a_mip_stopped_at_the_best_plan_closes_its_branch(monkeypatch, short):
    # The integer solve runs with the stop just below the best plan's value; a solve it
    # ends there has proved the plan optimal within its branch, which closes without a
    # failure. One interrupted below it (Ctrl-C) counts as a failure.
    from mdcopt.models.arcs import driver

    instance = shared_depot(1)
    truth = brute_force(instance, "avg")
    assert truth is not None
    ctx = SolveContext.create(instance, "avg", 30.0)
    assert ctx.offer(truth[1], "brute force")
    loop = driver.ArcLoop(ctx)
    loop.root()
    assert loop.root_bound < ctx.value_s - 1e-6
    seen = []

    def stopped(opt, model, budget, mip):
        seen.append(loop.stop.at_least)
        return _Interrupted(loop.stop.at_least - short)

    monkeypatch.setattr(driver, "solve_appsi", stopped)
    branch = loop.branches[0]
    loop._integer(branch)
    assert seen[0] == pytest.approx(ctx.value_s, rel=1e-8) and seen[0] <= ctx.value_s
    assert loop.stop.at_least == math.inf  # never left set for the LPs
    assert (branch.failures == 0) == (short == 0.0)
    assert loop._reached(branch) == (short == 0.0) == (loop.stopped == 1)


def test_a_mip_the_time_limit_stops_keeps_its_bound(monkeypatch):
    # The last integer solve of an unproven run has proved a bound too: it must reach
    # the result, not be lost when the budget's check ends the loop.
    from mdcopt.models.arcs import driver
    from mdcopt.models.budget import TimeUp

    instance = shared_depot(1)  # feasible (its root LP is finite)
    ctx = SolveContext.create(instance, "avg", 30.0)
    loop = driver.ArcLoop(ctx)
    loop.root()
    assert math.isfinite(loop.root_bound)
    branch = loop.branches[0]
    above = loop.root_bound + 1.0

    def stopped(opt, model, budget, mip):
        budget.interrupt()  # the time is up as this solve returns
        return _Stopped(above)

    monkeypatch.setattr(driver, "solve_appsi", stopped)
    for other in loop.branches[1:]:
        other.bound_s = above + 5.0
    with pytest.raises(TimeUp):
        loop._integer(branch)
    assert ctx.bound_s == pytest.approx(above)


def test_a_mip_the_time_limit_stops_keeps_the_plans_it_found(monkeypatch):
    # HiGHS may report an improving solution that breaks no cut before the limit stops
    # the solve: that plan must reach the result, not be dropped with the solve.
    from mdcopt.models.arcs import driver
    from mdcopt.models.budget import TimeUp

    instance = shared_depot(1)
    optimum, plan = brute_force(instance, "avg")
    ctx = SolveContext.create(instance, "avg", 30.0)
    loop = driver.ArcLoop(ctx)
    loop.root()
    assert ctx.routes is None
    set_plan(loop.model, loop.data, plan)
    found = np.array([loop.model.x[arc].value for arc in loop.arcs], dtype=float)

    def stopped(opt, model, budget, mip):
        loop.found.solutions.append(found)  # as HiGHS's callback would
        budget.interrupt()
        return _Stopped(loop.root_bound)

    monkeypatch.setattr(driver, "solve_appsi", stopped)
    with pytest.raises(TimeUp):
        loop._integer(loop.branches[0])
    assert ctx.routes is not None and ctx.value_s == pytest.approx(optimum, rel=1e-9)


def test_an_lp_the_time_limit_stops_keeps_its_last_round(monkeypatch):
    # Time runs out between two separation rounds of the root LP: the first round's
    # bound is proven and must reach the result.
    from mdcopt.models.arcs import driver
    from mdcopt.models.budget import TimeUp

    ctx = SolveContext.create(shared_depot(1), "avg", 30.0)
    loop = driver.ArcLoop(ctx)
    real, calls = driver.solve_appsi, []

    def one_round(opt, model, budget, mip):
        calls.append(mip)
        if len(calls) > 1:
            raise TimeUp("time limit")
        return real(opt, model, budget, mip)

    monkeypatch.setattr(driver, "solve_appsi", one_round)
    monkeypatch.setattr(loop, "_separate_lp", lambda values: 1)  # as if a cut was added
    with pytest.raises(TimeUp):
        loop.root()
    assert math.isfinite(loop.root_bound) and ctx.bound_s == pytest.approx(loop.root_bound)
    assert all(b.bound_s == loop.root_bound for b in loop.branches)


def _carry(carried, leg, c, routes):
    """Give a flow ``carried`` the values the routes determine: on each leg flown, the
    sum of ``leg`` so far (for time flows the completion at its head)."""
    for var in carried.values():
        var.set_value(0)
    for route in routes:
        total = 0.0
        for a, b in itertools.pairwise([0, *route, 0]):
            total += pyo.value(leg[c, a, b])
            carried[c, a, b].set_value(total)


def _carry_times(blk, model, c, routes):
    """Give the time flows the values the routes determine (completion at each head)."""
    _carry(blk.finish_s, model.leg_s, c, routes)


def _random_routes(rng, size):
    """Random routes over the class nodes 1..size (a random order, cut at random)."""
    order = (rng.permutation(size) + 1).tolist()
    cuts = sorted(rng.choice(np.arange(1, size), size=int(rng.integers(0, size)),
                             replace=False).tolist()) if size > 1 else []
    return [order[i:j] for i, j in itertools.pairwise([0, *cuts, size]) if order[i:j]]


def _flows_hold(blk) -> bool:
    for con in blk.component_data_objects(pyo.Constraint, active=True):
        body = pyo.value(con.body)
        if con.has_lb() and body < pyo.value(con.lower) - 1e-6:
            return False
        if con.has_ub() and body > pyo.value(con.upper) + 1e-6:
            return False
    return True


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6), alone=st.booleans())
def test_time_flows_hold_exactly_for_routes_within_the_deadlines(seed, alone):
    # The flows (of every class, or of class 0 alone) must keep every route that meets
    # its deadlines and no route that misses one: random routes (late or not), the
    # times they determine.
    rng, model, data = _random_shared_model(seed)
    blk = add_time_flows(model, data, classes=[0] if alone else None)
    cd = data.datas[0]
    routes = _random_routes(rng, cd.size)
    _fly(model, data, 0, routes)
    _carry_times(blk, model, 0, routes)
    on_time = all(_on_time(cd, r) for r in routes)
    assert _flows_hold(blk) == on_time
    assert (first_late(cd, routes[0]) is None) == _on_time(cd, routes[0])


def _on_time(cd, route):
    t = 0.0
    for a, b in itertools.pairwise([0, *route]):
        t += leg_s(cd, a, b)
        if t > cd.finish_cap_s[b - 1]:
            return False
    return True


def _on_time_routes(rng, cd):
    """A random plan of class nodes whose routes all meet their deadlines."""
    routes, route = [], []
    for b in (rng.permutation(cd.size) + 1).tolist():
        if route and not _on_time(cd, [*route, b]):
            routes.append(route)
            route = []
        route.append(b)
    return [*routes, route]


def _holds(cuts) -> bool:
    return all(pyo.value(con.body) <= pyo.value(con.upper) + 1e-9 for con in cuts.values())


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_deadline_cuts_hold_for_routes_within_the_deadlines(seed):
    # The tournament cuts of late routes (their prefixes and late tails) must keep
    # every plan of routes that meet their deadlines: cuts of random routes, a random
    # plan on time.
    rng, model, data = _random_shared_model(seed)
    cd = data.datas[0]
    for _ in range(5):
        route_cuts(model, data, 0, (rng.permutation(cd.size) + 1).tolist())
    _fly(model, data, 0, _on_time_routes(rng, cd))
    assert _holds(model.deadline_15d_cuts)


def _late_route_with_a_late_tail():
    """A shared-depot model and a route of it whose late prefix has a late tail."""
    for seed in range(8):
        model, data = build_arc_model(shared_depot(seed), "avg")
        cd = data.datas[0]
        for route in itertools.permutations(range(1, cd.size + 1)):
            late = next((q for q in range(len(route)) if not _on_time(cd, route[:q + 1])), None)
            if late is not None and _late_tail(cd, list(route[:late + 1])) is not None:
                return model, data, list(route[:late + 1])
    raise AssertionError("no late tail in the shared-depot instances")


def test_the_late_tail_cut_holds_whatever_comes_before():
    # The prefix's cut forbids the late prefix out of the depot; the tail's also
    # forbids its late tail flown first or after any other task.
    model, data, prefix = _late_route_with_a_late_tail()
    cd = data.datas[0]
    tail = _late_tail(cd, prefix)
    assert route_cuts(model, data, 0, prefix) >= 2
    prefix_cut, tail_cut = (model.deadline_15d_cuts[i] for i in (1, 2))
    others = [b for b in range(1, cd.size + 1) if b not in prefix]
    for route in [tail] + [[b, *tail] for b in others]:
        assert not _on_time(cd, route)
        _fly(model, data, 0, [route])
        assert pyo.value(prefix_cut.body) <= pyo.value(prefix_cut.upper)
        assert pyo.value(tail_cut.body) > pyo.value(tail_cut.upper)


def test_time_flows_allow_no_loop():
    # A loop that misses the depot cannot carry a time: around it the times would grow.
    instance = shared_depot(1)
    model, data = build_arc_model(instance, "avg")
    add_time_flows(model, data)
    opt = exact_highs()
    _relax(model, True)
    loop = [1, 2, 3]
    for a, b in itertools.pairwise([*loop, loop[0]]):
        model.x[0, a, b].fix(1)
    res = opt.solve(model)
    assert res.termination_condition.name == "infeasible"


@pytest.mark.parametrize("objective", ["avg", "makespan"])
@pytest.mark.parametrize("seed", range(8))
def test_arc_model_with_time_flows_matches_exhaustive_search(seed, objective, monkeypatch):
    # Flows tried on every plan and kept whatever they lift: the optimum must not move.
    monkeypatch.setattr(driver_module, "TIME_FLOW_BINDING_SHARE", -1.0)
    monkeypatch.setattr(driver_module, "TIME_FLOW_GAP_SHARE", 0.0)
    _check(shared_depot(seed), objective)
    _check(tiny(seed, n_max=6), objective)


@pytest.mark.parametrize("objective", ["avg", "makespan"])
def test_arc_model_with_late_classes_flowed_matches_exhaustive_search(objective, monkeypatch):
    # A class's flows added at its first late integer optimum: the optimum must not move,
    # and the flows must have been added somewhere, or the test shows nothing.
    monkeypatch.setattr(driver_module, "LATE_SOLUTIONS", 1)
    flowed = 0
    for instance in [*map(shared_depot, range(8)), *(tiny(s, n_max=6) for s in range(6))]:
        result = check_against_brute_force(instance, objective, model="arcs")
        flowed += bool(result.extra.get("exact", {}).get("arc_flowed_classes"))
    assert flowed >= 1


def test_a_class_gets_time_flows_after_late_optima_and_not_before():
    instance = shared_depot(1)
    ctx = SolveContext.create(instance, "avg", 30.0)
    loop = driver_module.ArcLoop(ctx)
    cd = loop.data.datas[0]
    late = next(r for r in itertools.permutations(range(1, cd.size + 1))
                if first_late(cd, list(r)) is not None)
    on_time = [[b] for b in range(1, cd.size + 1)]
    assert all(first_late(cd, r) is None for r in on_time)
    loop._flow_late_classes([on_time])
    assert loop.late == [0] and loop.flowed == []
    for seen in range(1, driver_module.LATE_SOLUTIONS + 1):
        assert loop.model.component("deadline_15d_flows_0") is None
        loop._flow_late_classes([[list(late)]])
        assert loop.late == [seen]
    assert loop.flowed == [0] and loop.model.component("deadline_15d_flows_0") is not None
    loop._flow_late_classes([[list(late)]])  # once only
    assert loop.late == [driver_module.LATE_SOLUTIONS]


def _carry_energies(blk, model, c, routes):
    """Give the energy flows the values the routes determine (energy used through each
    head's hover)."""
    _carry(blk.spent_j, model.leg_j, c, routes)


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_energy_flows_hold_exactly_for_routes_within_the_battery(seed):
    # The flows must keep every route within the battery and no route over it: random
    # routes (over the battery or not), the energies they determine (the balance and
    # the first leg leave no other values).
    rng, model, data = _random_shared_model(seed)
    blk = add_energy_flows(model, data, classes=[0])
    cd = data.datas[0]
    routes = _random_routes(rng, cd.size)
    _fly(model, data, 0, routes)
    _carry_energies(blk, model, 0, routes)
    within = all(_route_j(cd, r) <= cd.battery_cap_j for r in routes)
    assert _flows_hold(blk) == within


def test_energy_flows_cut_off_a_route_over_the_battery():
    # The family above must hold routes over the battery, or its test shows nothing.
    model, data = build_arc_model(shared_depot(0), "avg")
    cd = data.datas[0]
    whole = list(range(1, cd.size + 1))
    assert _route_j(cd, whole) > cd.battery_cap_j
    blk = add_energy_flows(model, data, classes=[0])
    for routes, within in [([whole], False), ([[b] for b in whole], True)]:
        _fly(model, data, 0, routes)
        _carry_energies(blk, model, 0, routes)
        assert _flows_hold(blk) == within


def test_arc_model_with_energy_flows_matches_exhaustive_search(monkeypatch):
    # The battery as flows from the first integer optimum over it: the optimum (or the
    # proof that there is none) must not move. The LPs' energy and battery cuts are left
    # out, so that integer optima overfly the battery on these small instances; the
    # flows must have been added on some, or the test shows nothing.
    monkeypatch.setattr(driver_module, "OVERSPENT_SOLUTIONS", 1)
    monkeypatch.setattr(driver_module, "ENERGY_FLOWS_LEFT_S", 0.0)
    monkeypatch.setattr(driver_module.EnergySeparator, "separate", lambda self, values: 0)
    monkeypatch.setattr(BatteryCountSeparator, "separate", lambda self, values: 0)
    flowed = 0
    for instance in [*map(shared_depot, range(8)), *(tiny(s, n_max=6) for s in range(8))]:
        result = check_against_brute_force(instance, "avg", model="arcs")
        flowed += bool(result.extra.get("exact", {}).get("arc_energy_flowed_classes"))
    assert flowed >= 2


@pytest.mark.parametrize("limit_s", [30.0, 600.0])
def test_a_class_gets_energy_flows_after_overspent_optima_in_long_solves(limit_s):
    instance = shared_depot(0)
    ctx = SolveContext.create(instance, "avg", limit_s)
    loop = driver_module.ArcLoop(ctx)
    cd = loop.data.datas[0]
    over = [list(range(1, cd.size + 1))]
    within = [[b] for b in range(1, cd.size + 1)]
    loop._flow_overspent_classes([within])
    assert loop.overspent == [0]
    for _ in range(driver_module.OVERSPENT_SOLUTIONS):
        assert loop.model.component("energy_15c_flows_0") is None
        loop._flow_overspent_classes([over])
    long = limit_s >= driver_module.ENERGY_FLOWS_LEFT_S
    assert (loop.model.component("energy_15c_flows_0") is not None) == long
    assert loop.energy_flowed == ([0] if long else [])
    loop._flow_overspent_classes([over])  # once only
    assert loop.overspent == [driver_module.OVERSPENT_SOLUTIONS if long else 0]


@pytest.mark.parametrize("gate", [True, False])
def test_time_flows_are_tried_only_where_the_plan_finishes_near_its_deadlines(gate,
                                                                            monkeypatch):
    # Kept whenever tried (gap share 0), so the model holds them exactly where the trial
    # ran. The optimum of shared depot 1 finishes its tasks at a median 0.63 of their
    # deadlines, that of shared depot 2 at 0.22: the gate (0.45) lets only the first
    # through; without it (a share of -1) both are tried. The trial runs only while the
    # root leaves a gap, which the rounded battery cuts close on shared depot 2: they are
    # left out here.
    monkeypatch.setattr(driver_module, "TIME_FLOW_GAP_SHARE", 0.0)
    monkeypatch.setattr(BatteryCountSeparator, "separate", lambda self, values: 0)
    if not gate:
        monkeypatch.setattr(driver_module, "TIME_FLOW_BINDING_SHARE", -1.0)
    for seed, tried in ((1, True), (2, not gate)):
        instance = shared_depot(seed)
        ctx = SolveContext.create(instance, "avg", 30.0)
        assert ctx.offer(brute_force(instance, "avg")[1], "the optimum")
        solve_arcs(ctx)
        assert ctx.stats["arc_time_flows"] is tried


def _route_s(cd, route):
    """Completion time of a route of class nodes 1..k (home included), s."""
    return route_cost_s(cd, [b - 1 for b in route])


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 10**6))
def test_route_time_cut_holds_for_routes_within_the_cap(seed):
    # Claimed valid for every task set S and every route that finishes within the cap,
    # also one entering S several times: a random route of one UAV, the cap at its
    # own completion time (the tightest), random S.
    rng = np.random.default_rng(seed)
    instance = shared_depot(int(rng.integers(0, 8)))
    model, data = build_arc_model(instance, "makespan")
    cd = data.datas[0]
    route = [b for b in (rng.permutation(cd.size) + 1).tolist() if rng.random() < 0.8] or [1]
    _fly(model, data, 0, [route])
    cap_s = _route_s(cd, route)
    nodes = {b for b in range(1, cd.size + 1) if rng.random() < 0.5} or {route[0]}
    route_time_cut(model, data, 0, nodes, cap_s)
    cut = model.route_time_cuts[len(model.route_time_cuts)]
    assert pyo.value(cut.body) <= 1e-9 * cap_s


def test_route_time_cuts_cut_off_half_an_overlong_route():
    # The makespan LP may fly a UAV half of a long route and half of a short one, its
    # mean within z; with the cap below the long route, the separator finds a set
    # whose cut that solution breaks.
    instance = shared_depot(2)
    model, data = build_arc_model(instance, "makespan")
    cd = data.datas[0]
    long_route, short_route = list(range(1, cd.size + 1)), [1]
    for var in model.x.values():
        var.set_value(0)
    for route in (long_route, short_route):
        for a, b in itertools.pairwise([0, *route, 0]):
            model.x[0, a, b].set_value(model.x[0, a, b].value + 0.5)
    cap_s = (_route_s(cd, long_route) + _route_s(cd, short_route)) / 2
    assert RouteTimeSeparator(model, data).separate(arc_values(model), cap_s) >= 1
    cut = model.route_time_cuts[1]
    assert pyo.value(cut.body) > 0


def test_makespan_solves_separate_route_time_cuts():
    # The brute-force comparisons above (makespan) run with the route-time cuts: they
    # are really separated on these instances (where OR-Tools' plan gives the cap).
    from mdcopt.models.exact import solve_exact

    added = 0
    for seed in range(8):
        result = solve_exact(shared_depot(seed), "makespan", 30.0, model="arcs")
        assert result.status in ("optimal", "infeasible")
        added += result.extra["exact"].get("arc_route_time_cuts", 0)
    assert added > 0


@functools.cache
def _makespan_truth(seed: int) -> tuple[float, list[list[int]]] | None:
    return brute_force(shared_depot(seed), "makespan")


@settings(max_examples=40, deadline=None)
@given(seed=st.integers(0, 7), ratio=st.floats(0.7, 1.3))
def test_cap_probe_bounds_every_plan(seed, ratio):
    # Claimed: with the route-time cuts at any cap T, min(probe LP, T) bounds every
    # plan. Above the optimum the optimal plan satisfies the cuts; below it, T does.
    truth = _makespan_truth(seed)
    if truth is None:
        return
    optimum, plan = truth
    ctx = SolveContext.create(shared_depot(seed), "makespan", 30.0)
    assert ctx.offer(plan, "brute force")
    loop = driver_module.ArcLoop(ctx)
    cap_s = ratio * optimum
    rows = len(loop.model.subtour_cuts)
    with loop.probing():
        value = loop.probe_lp(cap_s, ctx.budget)
        assert value is not None
        assert min(value, cap_s) <= optimum * (1 + 1e-9)
        assert len(loop.model.route_time_probe_cuts) == 0
    # Every row the probe added is gone: the root LP after it bounds the optimum again
    # (a cut at a cap below the optimum would not), and the model is as it was.
    assert len(loop.model.subtour_cuts) == rows
    after = loop.lp_with_cuts(1, ctx.instance.m)
    assert after is not None and after <= optimum * (1 + 1e-9)


def test_cap_probes_run_and_stay_below_the_optimum():
    # From a plan above the optimum (the exhaustive search's for the mean completion
    # time), the probes bisect over a range that holds the optimum: they raise the root
    # bound, never past it.
    above = raised = 0
    for seed in range(8):
        truth = _makespan_truth(seed)
        if truth is None:
            continue
        instance = shared_depot(seed)
        ctx = SolveContext.create(instance, "makespan", 30.0)
        avg = brute_force(instance, "avg")
        if avg is None or not ctx.offer(avg[1], "the optimum of avg"):
            continue
        loop = driver_module.ArcLoop(ctx)
        root = loop.lp_with_cuts(1, instance.m)
        assert root is not None
        loop.raise_root(root, "root")
        above += ctx.value_s > truth[0] * (1 + 1e-6)
        assert probe_caps(loop) > 0 or ctx.gap_closed
        raised += loop.root_bound > root + 1e-9
        assert loop.root_bound <= truth[0] * (1 + 1e-9)
    assert above >= 2 and raised >= 2


def test_the_leg_index_follows_the_legs_of_the_model():
    # Separation reads LP solutions as vectors in the order of model.A: the index's
    # arrays must name each leg's class and nodes, locally and over all classes.
    instance = tiny(3, n_max=7)
    model, data = build_arc_model(instance, "avg")
    index = model.leg_index
    assert list(model.x) == list(model.A)
    for i, (c, a, b) in enumerate(model.A):
        assert (index.cls[i], index.tail[i], index.head[i]) == (c, a, b)
        for node, task_node in ((a, index.tail_task[i]), (b, index.head_task[i])):
            assert task_node == (0 if node == 0 else int(data.datas[c].tasks[node - 1]) + 1)


def test_lp_values_read_from_highs_match_the_loaded_solution():
    # primal_values reads highspy's solution at once; it must agree with Pyomo's loader.
    instance = tiny(2, n_max=7)
    model, _ = build_arc_model(instance, "avg")
    _relax(model, True)
    opt = exact_highs()
    res = opt.solve(model)
    legs = list(model.x.values())
    fast = primal_values(opt, res, legs)
    res.solution_loader.load_vars()
    assert fast == pytest.approx(arc_values(model), abs=1e-12)
    assert fast.sum() > 0


def test_a_set_entered_by_less_than_one_is_found_without_islands():
    # The islands pass finds only sets the solution links to nothing; a set it enters
    # by 0.3 from the depot is linked, and the max-flows must still find it.
    instance = tiny(0, n_max=7)
    model, data = build_arc_model(instance, "avg")
    c, k, legs = 0, data.datas[0].size, set(model.A)
    a, b = next((a, b) for a in range(1, k + 1) for b in range(1, k + 1) if a != b
                and {(c, 0, a), (c, a, b), (c, b, a), (c, b, 0)} <= legs)
    t = next(t for t in range(1, k + 1) if t not in (a, b) and {(c, 0, t), (c, t, 0)} <= legs)
    for var in model.x.values():
        var.set_value(0)
    for leg, value in (((0, t), 1), ((t, 0), 1), ((0, a), 0.3), ((a, b), 1), ((b, a), 0.7),
                       ((b, 0), 0.3)):
        model.x[(c, *leg)].set_value(value)
    # Every other task on a route of its own, so that no task is an island.
    served = {int(data.datas[c].tasks[v - 1]) for v in (a, b, t)}
    for j in set(range(instance.n)) - served:
        cc, v = next((cc, v + 1) for cc, cd in enumerate(data.datas)
                     for v in np.flatnonzero(cd.tasks == j).tolist()
                     if {(cc, 0, v + 1), (cc, v + 1, 0)} <= legs)
        model.x[cc, 0, v].set_value(1)
        model.x[cc, v, 0].set_value(1)
    values = arc_values(model)
    tasks = {int(data.datas[c].tasks[v - 1]) for v in (a, b)}
    assert any(tasks <= found for found in violated_sets(model, instance.n, values))
    assert any(cc == c and {a, b} <= nodes
               for cc, nodes, _ in violated_class_sets(model, data, values))


def _fix_at_the_root(instance: Instance, incumbent: list[list[int]]):
    ctx = SolveContext.create(instance, "avg", 60.0)
    if not ctx.offer(incumbent, "test"):
        return None
    loop = driver_module.ArcLoop(ctx)
    loop.root()
    return loop


def test_legs_fixed_by_reduced_costs_keep_every_plan_better_than_the_incumbent():
    # The root LP, then each branch's, fixes the legs whose reduced cost exceeds its gap
    # to the incumbent. With the optimum as the incumbent (the gap is smallest, so most
    # legs are fixed), none of its own legs may be fixed; with SC-MDC-TA-strict's plan
    # (often worse), the loop must still find and prove the optimum, its bound counting
    # below the plan's value, and fix more legs once the optimum is offered.
    from mdcopt.models.routing import heuristic_start

    fixed = refixed = 0
    for seed in range(12):
        instance = shared_depot(seed) if seed % 2 else tiny(seed, n_max=7)
        truth = brute_force(instance, "avg")
        if truth is None:
            continue
        loop = _fix_at_the_root(instance, truth[1])
        assert loop is not None
        assert loop.below_s == (loop.ctx.value_s if loop.fixed else math.inf)
        set_plan(loop.model, loop.data, truth[1])
        flown = np.array([var.value == 1 for var in loop.legs])
        assert not (loop.shut & flown).any(), seed
        routes = sum(1 for route in truth[1] if route)
        while loop.step():  # and none in the branches its number of routes belongs to
            assert not (loop.shut & flown).any(), seed
            assert not any((b.fixed & flown).any() for b in loop.branches
                           if b.fixed is not None and b.fewest <= routes <= b.most), seed
        fixed += loop.fixed + loop.branch_fixed
        assert proves(min(loop.bound_s(), loop.below_s), loop.ctx.value_s)
        loop = _fix_at_the_root(instance, heuristic_start(instance))
        if loop is None:
            continue
        before = loop.fixed
        loop.ctx.offer(truth[1], "the optimum")  # a better plan: the next step fixes more
        while loop.step():
            assert loop.fixing is None or loop.fixing.upper_s == loop.ctx.value_s
        refixed += loop.fixed > before
        assert loop.ctx.value_s == pytest.approx(truth[0], rel=1e-9)
        assert proves(min(loop.bound_s(), loop.below_s), loop.ctx.value_s)
    assert fixed > 0 and refixed > 0
