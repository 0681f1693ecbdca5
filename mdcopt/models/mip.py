"""Integer Pyomo models solved by any Pyomo MIP solver, within the time budget.

HiGHS (``appsi_highs``, the default) runs through :mod:`mdcopt.models.highs`; another
solver name goes to ``pyomo.environ.SolverFactory`` with the time that is left as its
time-limit option. Unknown or unavailable solvers are refused before any work
(:func:`check_solver`), with Pyomo's own warnings kept off the terminal.
"""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass
from typing import Any

import pyomo.environ as pyo
from pyomo.common.log import LoggingIntercept
from pyomo.common.tee import capture_output
from pyomo.contrib.appsi.base import TerminationCondition

from mdcopt.errors import OptionError, SolverError
from mdcopt.models.budget import TimeBudget
from mdcopt.models.highs import HIGHS, exact_highs, solve_appsi

TIME_LIMIT_OPTIONS = {"gurobi": "TimeLimit", "gurobi_direct": "TimeLimit",
                      "gurobi_persistent": "TimeLimit", "cplex": "timelimit",
                      "cplex_direct": "timelimit", "cplex_persistent": "timelimit",
                      "cbc": "sec", "glpk": "tmlim", "scip": "limits/time",
                      "xpress": "maxtime", "mosek": "dparam.optimizer_max_time"}
"""Each solver's name for its time limit (seconds)."""


def check_solver(name: str) -> None:
    """Refuse a solver name Pyomo does not know or cannot run here.

    Raises
    ------
    OptionError
        Naming the solver (field ``solver``).
    """
    if name == HIGHS:
        return
    with capture_output(capture_fd=True), LoggingIntercept(level=logging.WARNING):
        try:
            opt = pyo.SolverFactory(name)
            available = bool(opt.available(exception_flag=False))
        except Exception:  # Pyomo raises a variety of errors for broken plugins
            available = False
    if not available:
        raise OptionError(f"Pyomo solver {name!r} is unknown or not installed "
                          f"(the default is {HIGHS})", "solver")
    _give_time_limit(opt, name, 1.0)  # refuses a solver mdcopt cannot limit


@dataclass(frozen=True)
class MipStatus:
    """How an integer solve ended; the variables hold its best solution if ``found``."""

    found: bool  # a solution was loaded
    optimal: bool  # proven optimal
    infeasible: bool  # proven infeasible
    bound: float | None  # proven lower bound (minimisation), if finite


def run_mip(model: pyo.ConcreteModel, solver: str, budget: TimeBudget, warm: bool) -> MipStatus:
    """Solve ``model`` within ``budget`` with ``solver``, warm-started from the
    variables' values if ``warm``; loads the best solution found."""
    if solver == HIGHS:
        return _run_highs(model, budget, warm)
    return _run_factory(model, solver, budget, warm)


def _run_highs(model: pyo.ConcreteModel, budget: TimeBudget, warm: bool) -> MipStatus:
    opt = exact_highs()
    opt.config.warmstart = warm
    res = solve_appsi(opt, model, budget, mip=True)
    found = res.best_feasible_objective is not None
    if found:
        res.solution_loader.load_vars()
    bound = res.best_objective_bound
    return MipStatus(found, res.termination_condition == TerminationCondition.optimal,
                     res.termination_condition == TerminationCondition.infeasible,
                     float(bound) if bound is not None and math.isfinite(bound) else None)


def _give_time_limit(opt: Any, solver: str, seconds: float) -> None:
    """Set the solver's time limit: its config (Pyomo's newer interfaces) or its
    option of that name (:data:`TIME_LIMIT_OPTIONS`); a solver with neither is refused."""
    config = getattr(opt, "config", None)
    if config is not None and hasattr(config, "time_limit"):
        config.time_limit = seconds
        return
    key = TIME_LIMIT_OPTIONS.get(solver, TIME_LIMIT_OPTIONS.get(solver.split("_")[0]))
    if key is None:
        raise OptionError(f"mdcopt does not know how to give {solver!r} a time limit "
                          f"(known: {', '.join(sorted(TIME_LIMIT_OPTIONS))})", "solver")
    opt.options[key] = seconds


def _run_factory(model: pyo.ConcreteModel, solver: str, budget: TimeBudget,
                 warm: bool) -> MipStatus:
    opt = pyo.SolverFactory(solver)
    _give_time_limit(opt, solver, budget.call_limit_s())
    kwargs: dict[str, Any] = {"load_solutions": False}
    if warm and opt.warm_start_capable():
        kwargs["warmstart"] = True
    try:
        with capture_output(capture_fd=True), LoggingIntercept(level=logging.WARNING):
            res = opt.solve(model, **kwargs)
    except Exception as exc:  # a failing executable surfaces as many exception types
        raise SolverError(f"{solver} failed: {type(exc).__name__}: {exc}") from None
    found = len(res.solution) > 0
    if found:
        model.solutions.load_from(res)
    tc = res.solver.termination_condition
    lb = res.problem.lower_bound
    return MipStatus(found, tc == pyo.TerminationCondition.optimal,
                     tc == pyo.TerminationCondition.infeasible,
                     float(lb) if lb is not None and math.isfinite(lb) else None)
