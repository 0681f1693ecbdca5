"""A measurement, not a backend: the arc model in SCIP's branch-and-cut.

Needs PySCIPOpt, which is not a dependency of mdcopt (``pip install pyscipopt``).

Usage: python benchmarks/scip_prototype.py --cells NAME --seeds 0,4 --time-limit 60
           [exact.py's scenario options, the mean only] [--timed]

HiGHS has no lazy-constraint callback (its issue 3078), so the arc model re-solves
(``mdcopt/models/arcs/driver.py``). Here, for the mean: OR-Tools' plan of 6 s
(``deadline_gate.ortools_context``), with ``--timed`` the timed route bound and its
barred legs, then the arc model's root (:meth:`ArcLoop.root`: the LP with its cuts,
the reduced-cost fixing) in HiGHS; then that Pyomo model, row by row, in SCIP, with a
constraint handler that runs mdcopt's own separators: on every node's LP the
connectivity cuts, then the energy and rounded battery cuts
(``ArcLoop._separate_lp``), and on every integer solution the cuts it breaks
(``solution_cuts``), a solution that breaks a limit never accepted. The rows the
separators add to the Pyomo model go to SCIP as rows. Dual reductions are off (SCIP
does not see the rows to come). Prints ``exact.py --cells --verbose``'s lines (so
``check_optima.py`` compares them with its runs): the best plan as the evaluator
scores it, and SCIP's bound taken up to the value below which the fixings hold
(proven only where it meets the plan's value); then the root and SCIP's status
(``paper/exact.md``, section 4, "SCIP's branch-and-cut, measured against the
re-solves").
"""

from __future__ import annotations

import argparse
import time
from typing import Any

import numpy as np
import pyomo.environ as pyo
from check_optima import OPTIONS, add_scenario_options, options_line
from deadline_gate import ortools_context
from exact import cell_config, cells_of, label_of, row, seeds_of
from pyomo.repn.standard_repn import generate_standard_repn
from pyscipopt import SCIP_RESULT, Conshdlr, Model, quicksum

from mdcopt.generator import generate
from mdcopt.models.arcs.cuts import Solution, recorded_solution, solution_cuts
from mdcopt.models.arcs.driver import ArcLoop
from mdcopt.models.arcs.model import plan_of, set_plan
from mdcopt.models.classes import route_usable
from mdcopt.models.context import Outcome, SolveContext
from mdcopt.models.routes.time_bound import route_time_bound
from mdcopt.result import Result


class PyomoRows:
    """The Pyomo model's variables in SCIP, and its rows not yet in SCIP."""

    def __init__(self, model: pyo.ConcreteModel, scip: Model):
        self.model, self.scip = model, scip
        self.var_of: dict[int, Any] = {}
        for v in model.component_data_objects(pyo.Var, active=True):
            kind = "B" if v.is_binary() else ("I" if v.is_integer() else "C")
            self.var_of[id(v)] = scip.addVar(name=v.name, vtype=kind, lb=v.lb, ub=v.ub)
        self.done: set[int] = set()

    def linear(self, expr: Any) -> tuple[Any, float]:
        repn = generate_standard_repn(expr)
        terms = quicksum(coef * self.var_of[id(v)]
                         for coef, v in zip(repn.linear_coefs, repn.linear_vars, strict=True))
        return terms, float(repn.constant)

    def add_new(self) -> int:
        """Add the rows SCIP does not have yet; returns how many."""
        added = 0
        for con in self.model.component_data_objects(pyo.Constraint, active=True):
            if id(con) in self.done:
                continue
            self.done.add(id(con))
            terms, constant = self.linear(con.body)
            lower = None if con.lower is None else pyo.value(con.lower) - constant
            upper = None if con.upper is None else pyo.value(con.upper) - constant
            if lower is not None and lower == upper:
                self.scip.addCons(terms == lower)
            else:
                if lower is not None:
                    self.scip.addCons(terms >= lower)
                if upper is not None:
                    self.scip.addCons(terms <= upper)
            added += 1
        return added


class ArcCuts(Conshdlr):  # type: ignore[misc]
    """mdcopt's separators as a SCIP constraint handler (see the module)."""

    def __init__(self, loop: ArcLoop, rows: PyomoRows):
        self.loop, self.rows = loop, rows
        self.legs = [rows.var_of[id(v)] for v in loop.legs]
        self.seen: set[tuple[int, ...]] = set()

    def _values(self, sol: Any = None) -> np.ndarray:
        return np.array([self.model.getSolVal(sol, x) for x in self.legs])

    def solution(self, sol: Any = None) -> Solution | None:
        """An integer solution's routes and loops (None: not a set of routes)."""
        return recorded_solution(self.loop.model, self.loop.data, self.loop.arcs,
                                 self._values(sol))

    def usable(self, got: Solution | None) -> bool:
        """Whether a solution is a plan: routes only, each within its limits."""
        if got is None:
            return False
        routes, loops = got
        return not any(loops) and all(
            route_usable(self.loop.data.datas[c], [b - 1 for b in r])
            for c, class_routes in enumerate(routes) for r in class_routes)

    def conscheck(self, constraints: Any, solution: Any, *args: Any, **kw: Any) -> dict:
        ok = self.usable(self.solution(solution))
        return {"result": SCIP_RESULT.FEASIBLE if ok else SCIP_RESULT.INFEASIBLE}

    def _enforce(self) -> dict:
        got = self.solution()
        if got is None:
            return {"result": SCIP_RESULT.INFEASIBLE}
        solution_cuts(self.loop.model, self.loop.data, *got, self.seen)
        if self.rows.add_new():
            return {"result": SCIP_RESULT.CONSADDED}
        ok = self.usable(got)
        return {"result": SCIP_RESULT.FEASIBLE if ok else SCIP_RESULT.INFEASIBLE}

    def consenfolp(self, *args: Any, **kw: Any) -> dict:
        return self._enforce()

    def consenfops(self, *args: Any, **kw: Any) -> dict:
        return self._enforce()

    def conssepalp(self, *args: Any, **kw: Any) -> dict:
        self.loop._separate_lp(self._values())
        found = self.rows.add_new()
        return {"result": SCIP_RESULT.CONSADDED if found else SCIP_RESULT.DIDNOTFIND}

    def conslock(self, *args: Any, **kw: Any) -> None:
        pass  # no constraints of its own: dual reductions are off instead


def scip_of(loop: ArcLoop, limit_s: float) -> tuple[Model, ArcCuts]:
    """The loop's model (every route count, binary legs) in SCIP, with the best plan."""
    model, ctx = loop.model, loop.ctx
    model.routes_min.set_value(1)
    model.routes_max.set_value(ctx.instance.m)
    loop.set_relaxed(False)
    scip = Model()
    scip.hideOutput()
    rows = PyomoRows(model, scip)
    rows.add_new()
    objective = next(model.component_data_objects(pyo.Objective, active=True))
    terms, constant = rows.linear(objective.expr)
    scip.setObjective(terms + constant)
    cuts = ArcCuts(loop, rows)
    scip.includeConshdlr(cuts, "mdcopt_arcs", "mdcopt's arc cuts", sepapriority=1,
                         enfopriority=-1, chckpriority=-1, sepafreq=1, needscons=False)
    scip.setParam("misc/allowstrongdualreds", False)
    scip.setParam("misc/allowweakdualreds", False)
    scip.setParam("limits/time", max(1.0, limit_s))
    if ctx.routes is not None:
        set_plan(model, loop.data, ctx.routes)
        sol = scip.createSol()
        for v in loop.legs:
            scip.setSolVal(sol, rows.var_of[id(v)], v.value or 0.0)
        scip.addSol(sol, free=True)
    return scip, cuts


def best_plan(scip: Model, loop: ArcLoop, cuts: ArcCuts) -> list[list[int]] | None:
    """SCIP's best solution as a plan, if it is one."""
    if not scip.getNSols():
        return None
    got = cuts.solution(scip.getBestSol())
    if got is None or not cuts.usable(got):
        return None
    return plan_of(loop.ctx.instance, loop.data, got[0])


def run(ctx: SolveContext, timed: bool) -> tuple[Result, str]:
    """One scenario (see the module): its result, scored by the evaluator and proven only
    where the bound meets the best plan's value, and what SCIP did."""
    if timed:
        route_time_bound(ctx)
    loop = ArcLoop(ctx)
    loop.root()
    root = f"root {loop.root_bound:.6f} at {ctx.budget.elapsed_s():.1f} s"
    scip, cuts = scip_of(loop, ctx.budget.left_s())
    scip.optimize()
    ctx.offer(best_plan(scip, loop, cuts), "SCIP")
    # The fixings keep every plan below loop.below_s: SCIP's bound holds up to it.
    ctx.raise_bound(min(scip.getDualbound(), loop.below_s), "SCIP")
    return (ctx.result(Outcome(), "scip prototype"),
            f"{root}; SCIP {scip.getStatus()}, {scip.getNNodes()} nodes")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", default="0-5 center random m4")
    parser.add_argument("--seeds", default="4")
    parser.add_argument("--time-limit", type=float, default=60.0)
    parser.add_argument("--timed", action="store_true", help="the timed route bound first")
    add_scenario_options(parser)
    args = parser.parse_args()
    if args.objective != "avg":
        parser.error("the prototype measures the mean only")
    # exact.py's lines, so that check_optima.py compares them with its runs.
    print(options_line(**{name: getattr(args, name) for name in OPTIONS},
                       time_limit_s=args.time_limit), flush=True)
    for cell in cells_of(args.cells):
        for seed in seeds_of(args.seeds):
            started = time.perf_counter()
            ctx = ortools_context(generate(seed, cell_config(cell, args)), "avg", 6.0,
                                  limit_s=args.time_limit)
            result, note = run(ctx, args.timed)
            print("  " + row(f"{label_of(cell)} s{seed}", result,
                             time.perf_counter() - started) + f"  ({note})", flush=True)


if __name__ == "__main__":
    main()
