"""The route-based master problem: set partitioning over routes.

For a set R of feasible routes, each flown by a *slot* s (a class of interchangeable
UAVs with m_s members, or one UAV for the makespan objective):

    avg:       min (1/m) sum_r c_r x_r
    makespan:  min z,   z >= sum_{r in R_s} c_r x_r     for every slot s of one UAV,
                        z >= c_r x_r                    for every route r of a slot of
                                                        several (interchangeable) UAVs
    s.t.       sum_{r covers j} x_r = 1                 for every task j (eq. 15e-f)
               sum_{r in R_s} x_r <= m_s                for every slot s
               x_r in {0, 1}

Coverage (15a), link (15b), energy (15c) and deadlines (15d) hold inside every route
(the labeling of :mod:`mdcopt.models.routes` builds only feasible ones), so they need no
rows here. Two implementations of the same model:

* :class:`MasterLP`, its LP relaxation in highspy, re-solved after each batch of new
  columns (column generation). Rebuilding a Pyomo model for each of hundreds of LP
  solves was measured to cost more than the LPs themselves.
* :func:`build_route_master_model`, the integer model in Pyomo, for readers and for
  other Pyomo solvers (``--solver``).

:func:`solve_master` solves the integer model: with HiGHS straight in highspy, built
from arrays (a Pyomo model over some 58,000 enumerated routes took longer to build and
load than its solve: the time limit did not hold), else through Pyomo.
"""

from __future__ import annotations

from dataclasses import dataclass

import highspy
import numpy as np
import pyomo.environ as pyo
from numpy.typing import NDArray
from pyomo.common.tee import capture_output

from mdcopt.models.budget import TimeBudget, TimeUp
from mdcopt.models.highs import HIGHS, HIGHS_EXACT_OPTIONS, run_time_limit_s, stop_on_interrupt
from mdcopt.models.mip import MipStatus, run_mip
from mdcopt.models.routes.labeling import Route
from mdcopt.result import Objective

ENUMERATED_MASTER_RULES_OFF = (1 << 15) | (1 << 16)
"""HiGHS's probing and enumeration presolve rules (rule numbers of HiGHS 1.16), off for
the masters of the timed route bound and the cap enumeration: on their large masters
this presolve does not look at the time limit. (The route model's master keeps them:
at n = 20 its proofs took up to 1.4 times as long without them.)
With them, on 99,229 routes (the timed route master; centre, seed 2,
``--deadline-slack 0.1-0.4``) the presolve (clique merging) ran 340 s past the solve's
600 s limit; on 85,071 (a cap enumeration's makespan master; 3 UAVs, seed 0) it took
102 s against a 60 s limit, and in the benchmark the solve ran at least 339 s past its
600 s (stopped by hand).
Without them the first stopped at its 120 s limit with a bound of 139.456 against the
plan's 139.697, the second in 61 s (60 s) and 155 s (149 s; a plan of 183.058)."""


@dataclass(frozen=True)
class Slot:
    """Who flies a route: ``uavs`` (interchangeable), using data of class ``cls``; at
    least ``fewest`` of them fly one (a branch on the route counts; none by default)."""

    cls: int
    uavs: tuple[int, ...]
    fewest: int = 0


class MasterLP:
    """LP relaxation of the route master in highspy, with artificial columns."""

    def __init__(self, n: int, slots: list[Slot], m: int, objective: Objective,
                 artificial_cost: float, budget: TimeBudget):
        self.n, self.slots, self.m, self.objective = n, slots, m, objective
        self.budget = budget
        self.h = quiet_highs(budget)
        self.h.setOptionValue("primal_feasibility_tolerance", 1e-9)
        self.h.setOptionValue("dual_feasibility_tolerance", 1e-9)
        inf = highspy.kHighsInf
        empty_i, empty_v = np.array([], dtype=np.int32), np.array([], dtype=float)
        for _ in range(n):
            self.h.addRow(1.0, 1.0, 0, empty_i, empty_v)
        for s in slots:
            self.h.addRow(-inf, float(len(s.uavs)), 0, empty_i, empty_v)
        if objective == "makespan":
            for _ in slots:
                self.h.addRow(-inf, 0.0, 0, empty_i, empty_v)
            rows = np.arange(n + len(slots), n + 2 * len(slots), dtype=np.int32)
            self.h.addCol(1.0, 0.0, inf, rows.size, rows, -np.ones(rows.size))
        self.columns: list[tuple[int, Route]] = []  # (slot, route)
        self._offset = 1 if objective == "makespan" else 0
        # Artificial columns (a task left unserved, at a cost above any plan's objective)
        # keep the LP feasible before it has enough routes.
        for j in range(n):
            self.h.addCol(artificial_cost, 0.0, inf, 1, np.array([j], dtype=np.int32),
                          np.array([1.0]))
        self._first_route_col = self._offset + n
        self._known: set[tuple[int, object]] = set()

    def add(self, slot: int, route: Route, tasks: NDArray[np.intp]) -> bool:
        """Add a route column for ``slot`` (``tasks``: instance indices, repeats counted);
        returns False if it is there already."""
        key = (slot, route.mask if route.usable else route.tasks)
        if key in self._known:
            return False
        self._known.add(key)
        task_rows, counts = np.unique(np.asarray(tasks, dtype=np.int64), return_counts=True)
        rows = [int(j) for j in task_rows] + [self.n + slot]
        vals = [float(c) for c in counts] + [1.0]
        if self.objective == "makespan":
            rows.append(self.n + len(self.slots) + slot)
            vals.append(route.cost_s)
            cost = 0.0
        else:
            cost = route.cost_s / self.m
        self.h.addCol(cost, 0.0, highspy.kHighsInf, len(rows), np.array(rows, dtype=np.int32),
                      np.array(vals))
        self.columns.append((slot, route))
        return True

    def solve(self) -> tuple[float, NDArray[np.float64], NDArray[np.float64],
                             NDArray[np.float64]]:
        """Solve; returns (objective, task duals, slot duals, makespan weights).

        Raises
        ------
        TimeUp
            If the budget ran out before or during the solve.
        """
        run_lp(self.h, self.budget, "master LP")
        sol = self.h.getSolution()
        y = np.asarray(sol.row_dual)
        k = len(self.slots)
        weights = (-y[self.n + k:self.n + 2 * k] if self.objective == "makespan"
                   else np.full(k, 1.0 / self.m))
        return (float(self.h.getInfo().objective_function_value), y[:self.n],
                y[self.n:self.n + k], np.maximum(weights, 0.0))

    def artificial_total(self) -> float:
        """How much of the task rows the artificial columns still cover."""
        values = np.asarray(self.h.getSolution().col_value)
        return float(values[self._offset:self._first_route_col].sum())


def run_lp(h: highspy.Highs, budget: TimeBudget, what: str) -> None:
    """Solve the LP held by ``h`` within ``budget``.

    Raises
    ------
    TimeUp
        If the budget, or HiGHS's clock a moment before it, ran out.
    RuntimeError
        For any other status than optimal (``what`` names the LP).
    """
    h.setOptionValue("time_limit", run_time_limit_s(h, budget.call_limit_s(), mip=False))
    h.run()
    budget.check()
    status = h.getModelStatus()
    if status in (highspy.HighsModelStatus.kTimeLimit, highspy.HighsModelStatus.kInterrupt):
        raise TimeUp("time limit")  # HiGHS's clock ran out a moment before ours
    if status != highspy.HighsModelStatus.kOptimal:
        raise RuntimeError(f"{what}: {h.modelStatusToString(status)}")


def quiet_highs(budget: TimeBudget) -> highspy.Highs:
    """A highspy object without output that stops when ``budget`` is interrupted."""
    with capture_output(capture_fd=True):  # highspy prints a banner when constructed
        h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    stop_on_interrupt(h, budget)
    return h


def _cover_rule(model: pyo.ConcreteModel, j: int) -> pyo.Expression:
    return sum(model.x[r] for r in model.covers[j]) + model.dropped[j] == 1


def _fleet_rule(model: pyo.ConcreteModel, s: int) -> pyo.Expression:
    if not model.flown_by[s]:
        return pyo.Constraint.Infeasible if model.fleet_fewest[s] else pyo.Constraint.Skip
    flown = sum(model.x[r] for r in model.flown_by[s])
    if model.fleet_fewest[s]:
        return (model.fleet_fewest[s], flown, model.fleet_size[s])
    return flown <= model.fleet_size[s]


def _makespan_rule(model: pyo.ConcreteModel, s: int) -> pyo.Expression:
    if not model.flown_by[s] or model.fleet_size[s] > 1:
        return pyo.Constraint.Skip
    return model.z >= sum(model.cost_s[r] * model.x[r] for r in model.flown_by[s])


def _route_makespan_rule(model: pyo.ConcreteModel, r: int) -> pyo.Expression:
    if model.fleet_size[model.slot_of[r]] == 1:
        return pyo.Constraint.Skip
    return model.z >= model.cost_s[r] * model.x[r]


def _avg_objective(model: pyo.ConcreteModel) -> pyo.Expression:
    return (sum(model.cost_s[r] * model.x[r] for r in model.R) / model.m_uavs
            + model.drop_cost * sum(model.dropped[j] for j in model.J))


def _makespan_objective(model: pyo.ConcreteModel) -> pyo.Expression:
    return model.z + model.drop_cost * sum(model.dropped[j] for j in model.J)


def build_route_master_model(n: int, m: int, slots: list[Slot],
                             columns: list[tuple[int, Route]], objective: Objective,
                             drop_cost: float | None = None) -> pyo.ConcreteModel:
    """The integer route master as a Pyomo model (see the module docstring).

    Parameters
    ----------
    n, m
        Numbers of tasks and UAVs.
    slots
        Who flies the routes.
    columns
        (slot index, route) pairs.
    objective
        ``"avg"`` or ``"makespan"``.
    drop_cost
        If given, tasks may stay unserved (``dropped[j] = 1``) at this cost each; a cost
        above any plan's objective makes the model serve as many tasks as possible first.
    """
    model = pyo.ConcreteModel(name="route_master")
    model.J = pyo.RangeSet(0, n - 1, doc="tasks")
    model.S = pyo.RangeSet(0, len(slots) - 1, doc="slots: classes of UAVs (avg) or UAVs")
    model.R = pyo.RangeSet(0, len(columns) - 1, doc="routes")
    model.m_uavs = pyo.Param(initialize=m, doc="number of UAVs m")
    model.drop_cost = pyo.Param(initialize=drop_cost or 0.0, doc="cost of an unserved task, s")
    model.cost_s = pyo.Param(model.R, initialize={r: c.cost_s for r, (_, c) in enumerate(columns)},
                             doc="completion time of route r (depot to depot), s")
    model.fleet_size = pyo.Param(model.S, initialize={s: len(sl.uavs) for s, sl in
                                                      enumerate(slots)}, doc="UAVs in slot s")
    model.fleet_fewest = pyo.Param(model.S, initialize={s: sl.fewest for s, sl in
                                                        enumerate(slots)},
                                   doc="routes slot s flies at least (a branch's)")
    covers: dict[int, list[int]] = {j: [] for j in range(n)}
    flown_by: dict[int, list[int]] = {s: [] for s in range(len(slots))}
    for r, (s, route) in enumerate(columns):
        flown_by[s].append(r)
        for j in route.tasks:
            covers[j].append(r)
    model.covers = covers
    model.flown_by = flown_by
    model.slot_of = [s for s, _ in columns]
    model.x = pyo.Var(model.R, domain=pyo.Binary, doc="route r is flown")
    model.dropped = pyo.Var(model.J, domain=pyo.Binary, doc="task j is left unserved")
    if drop_cost is None:
        model.dropped.fix(0)
    model.every_task_once_15ef = pyo.Constraint(model.J, rule=_cover_rule,
                                                doc="each task served exactly once (15e-f)")
    model.fleet = pyo.Constraint(model.S, rule=_fleet_rule,
                                 doc="at most one route per UAV of the slot (and at least "
                                     "the branch's fewest)")
    if objective == "makespan":
        model.z = pyo.Var(domain=pyo.NonNegativeReals, doc="makespan, s")
        model.makespan_def = pyo.Constraint(model.S, rule=_makespan_rule,
                                            doc="z >= completion time of each UAV, s")
        model.makespan_of_route = pyo.Constraint(
            model.R, rule=_route_makespan_rule,
            doc="z >= completion time of each route flown by a slot of several UAVs, s")
        model.objective = pyo.Objective(rule=_makespan_objective, sense=pyo.minimize,
                                        doc="makespan, s")
    else:
        model.objective = pyo.Objective(rule=_avg_objective, sense=pyo.minimize,
                                        doc="mean completion time over all m UAVs (15), s")
    return model


@dataclass(frozen=True)
class MasterSolution:
    """An integer master's end: its best columns (indices), and how it ended."""

    chosen: list[int] | None
    status: MipStatus


def solve_master(n: int, m: int, slots: list[Slot], columns: list[tuple[int, Route]],
                 objective: Objective, drop_cost: float | None, warm: list[int] | None,
                 solver: str, budget: TimeBudget, presolve_rules_off: int = 0
                 ) -> MasterSolution:
    """Solve the integer route master within ``budget``, warm-started from the
    columns ``warm``; with ``drop_cost``, a task may stay unserved at that cost.
    ``presolve_rules_off``: HiGHS's ``presolve_rule_off`` bit mask (HiGHS only)."""
    if solver == HIGHS:
        return _solve_master_highs(n, m, slots, columns, objective, drop_cost, warm, budget,
                                   presolve_rules_off)
    model = build_route_master_model(n, m, slots, columns, objective, drop_cost)
    if warm is not None:
        _warm_pyomo(model, columns, set(warm), objective)
    status = run_mip(model, solver, budget, warm is not None)
    chosen = ([r for r in model.R if (model.x[r].value or 0.0) > 0.5] if status.found
              else None)
    return MasterSolution(chosen, status)


def _warm_pyomo(model: pyo.ConcreteModel, columns: list[tuple[int, Route]], warm: set[int],
                objective: Objective) -> None:
    served: set[int] = set()
    for r, (_, route) in enumerate(columns):
        model.x[r].set_value(1 if r in warm else 0)
        if r in warm:
            served.update(route.tasks)
    for j in model.J:
        if not model.dropped[j].fixed:
            model.dropped[j].set_value(0 if j in served else 1)
    if objective == "makespan":
        model.z.set_value(max((columns[r][1].cost_s for r in warm), default=0.0))


def _solve_master_highs(n: int, m: int, slots: list[Slot], columns: list[tuple[int, Route]],
                        objective: Objective, drop_cost: float | None, warm: list[int] | None,
                        budget: TimeBudget, presolve_rules_off: int = 0) -> MasterSolution:
    """The same model as :func:`build_route_master_model`, built from arrays."""
    inf = highspy.kHighsInf
    k = len(slots)
    h = quiet_highs(budget)
    for option, setting in HIGHS_EXACT_OPTIONS.items():
        h.setOptionValue(option, setting)
    h.setOptionValue("mip_rel_gap", 0.0)
    makespan = objective == "makespan"
    # Rows: tasks (= 1), slots' fleets (<= size), and for makespan (cost - z <= 0) one
    # row per slot of one UAV (its routes' sum) and one per route of a larger slot.
    several = [len(sl.uavs) > 1 for sl in slots]
    span_row = {s: n + k + i for i, s in enumerate(s for s in range(k) if not several[s])}
    starts: list[int] = [0]
    index: list[int] = []
    value: list[float] = []
    cost: list[float] = []
    next_row = n + k + len(span_row)
    for s, route in columns:
        rows = [*route.tasks, n + s]
        vals = [1.0] * (len(route.tasks) + 1)
        if makespan:
            if several[s]:
                row, next_row = next_row, next_row + 1
            else:
                row = span_row[s]
            rows.append(row)
            vals.append(route.cost_s)
        index.extend(rows)
        value.extend(vals)
        starts.append(len(index))
        cost.append(0.0 if makespan else route.cost_s / m)
    z_rows = np.arange(n + k, next_row, dtype=np.int32) if makespan else np.array([], np.int32)
    fewest = [float(sl.fewest) if sl.fewest else -inf for sl in slots]
    lower = np.concatenate([np.ones(n), fewest, np.full(z_rows.size, -inf)])
    upper = np.concatenate([np.ones(n), [float(len(sl.uavs)) for sl in slots],
                            np.zeros(z_rows.size)])
    h.addRows(lower.size, lower, upper, 0, np.zeros(lower.size + 1, dtype=np.int32),
              np.array([], dtype=np.int32), np.array([]))
    r_count = len(columns)
    h.addCols(r_count, np.array(cost), np.zeros(r_count), np.ones(r_count), len(index),
              np.array(starts[:-1], dtype=np.int32), np.array(index, dtype=np.int32),
              np.array(value))
    if drop_cost is not None:  # one drop column per task
        h.addCols(n, np.full(n, drop_cost), np.zeros(n), np.ones(n), n,
                  np.arange(n, dtype=np.int32), np.arange(n, dtype=np.int32), np.ones(n))
    if makespan:
        h.addCols(1, np.ones(1), np.zeros(1), np.full(1, inf), z_rows.size,
                  np.zeros(1, dtype=np.int32), z_rows, -np.ones(z_rows.size))
    binaries = np.arange(r_count + (n if drop_cost is not None else 0), dtype=np.int32)
    h.changeColsIntegrality(binaries.size, binaries,
                            np.full(binaries.size, highspy.HighsVarType.kInteger))
    if warm is not None:
        _warm_highs(h, n, k, columns, warm, drop_cost is not None, makespan)
    if presolve_rules_off:
        h.setOptionValue("presolve_rule_off", presolve_rules_off)
    h.setOptionValue("time_limit", budget.call_limit_s())
    h.run()
    model_status = h.getModelStatus()
    info = h.getInfo()
    found = info.primal_solution_status == 2  # feasible
    bound = float(info.mip_dual_bound)
    chosen = None
    if found:
        x = np.asarray(h.getSolution().col_value)[:r_count]
        chosen = [int(r) for r in np.flatnonzero(x > 0.5)]
    status = MipStatus(found, model_status == highspy.HighsModelStatus.kOptimal,
                       model_status == highspy.HighsModelStatus.kInfeasible,
                       bound if np.isfinite(bound) else None)
    return MasterSolution(chosen, status)


def _warm_highs(h: highspy.Highs, n: int, k: int, columns: list[tuple[int, Route]],
                warm: list[int], drop: bool, makespan: bool) -> None:
    values = np.zeros(len(columns) + (n if drop else 0) + (1 if makespan else 0))
    served: set[int] = set()
    for r in warm:
        values[r] = 1.0
        served.update(columns[r][1].tasks)
    if drop:
        for j in range(n):
            values[len(columns) + j] = 0.0 if j in served else 1.0
    if makespan:
        values[-1] = max((columns[r][1].cost_s for r in warm), default=0.0)
    solution = highspy.HighsSolution()
    solution.col_value = values.tolist()
    solution.value_valid = True
    h.setSolution(solution)
