"""HiGHS (through Pyomo's persistent ``appsi_highs`` interface) set up for proofs.

Every integer solve whose bound mdcopt reports as proven goes through
:func:`exact_highs`, so that the tolerances below hold for all of them.
"""

from __future__ import annotations

import functools
import logging
import math
from collections.abc import Callable
from typing import Any

import numpy as np
from pyomo.common.log import LoggingIntercept
from pyomo.contrib.appsi.base import TerminationCondition

from mdcopt.models.budget import TimeBudget

HIGHS = "appsi_highs"
"""The default solver: HiGHS through Pyomo's persistent appsi interface."""

MIP_FEASIBILITY_TOL = 1e-7
"""HiGHS's ``mip_feasibility_tolerance`` (its default 1e-6). At 1e-9, which mdcopt
used before, HiGHS 1.16's MIP search pruned the optimum of two arc models whose rows
held it, and the solve reported a worse plan optimal: centre with 3 UAVs, seed 23
(code of 727a1f9 to 8f7009d: 166.492937, the optimum 165.984872) and the late-class
time flows' prototype on centre seed 23 (125.683354, the optimum 125.308973). Each
plan met every row of the model as the solve left it. At 1e-7 (or 1e-6) both prove
the optimum; the primal feasibility tolerance changed nothing (``paper/exact.md``,
section 4). A solution HiGHS accepts within it is never taken as it is: the loops
read the legs rounded, and the evaluator scores every plan."""

HIGHS_EXACT_OPTIONS = {"mip_abs_gap": 0.0, "mip_feasibility_tolerance": MIP_FEASIBILITY_TOL,
                       "primal_feasibility_tolerance": 1e-9, "mip_heuristic_run_rens": False}
"""HiGHS's defaults stop at an absolute gap of 1e-6; the final integer solves use no
gap. The MIP's feasibility tolerance is :data:`MIP_FEASIBILITY_TOL`, not tighter: at
1e-9 HiGHS 1.16's search proved wrong optima on the arc model (there). RENS is off:
in HiGHS 1.16 the presolve of its sub-MIP (``strengthenInequalities``) does not look
at the time limit, and on an n = 50 arc model with its cuts (``benchmarks/exact.py``,
hover 10-30 seed 10) one integer solve ran past 5 minutes against a 60 s limit;
without RENS the same solve stops at the limit. The plans come
from OR-Tools and the cut loops; RENS is one of HiGHS's own heuristics."""


INTERRUPT_CALLBACKS = ("cbMipInterrupt", "cbSimplexInterrupt", "cbIpmInterrupt")


def exact_highs() -> Any:
    """A persistent HiGHS solver with zero gaps, the primal tolerance 1e-9 and the MIP
    feasibility tolerance :data:`MIP_FEASIBILITY_TOL`; solutions are
    loaded by the caller (``load_solution`` is off)."""
    from pyomo.contrib.appsi.solvers import Highs

    opt = Highs()
    opt.config.mip_gap = 0.0
    opt.config.load_solution = False
    opt.highs_options = dict(HIGHS_EXACT_OPTIONS)
    return opt


def interrupt_conditions(highs: Any) -> list[Callable[[Any], bool]]:
    """The conditions under which the highspy object ``highs`` stops a run (each takes
    the callback event; any true one stops it): one poll on its MIP, simplex and IPM
    interrupt callbacks, hooked up on the first call. Append to the list to add one.

    The poll sets HiGHS's interrupt flag to what the conditions say now, false as well
    as true: HiGHS 1.16 keeps the flag from one run to the next, so a poll that only
    raised it would stop the run after an interrupted one at its first poll (measured:
    after a MIP :class:`BoundStop` ended, the arc loop's next LPs returned
    "interrupted" at once, three times, and the loop gave up the branch: 3 UAVs,
    seed 19, 60 s, not proven; ``paper/exact.md``, section 4)."""
    conditions: list[Callable[[Any], bool]] | None = getattr(highs, "_mdcopt_stops", None)
    if conditions is None:
        conditions = []
        highs._mdcopt_stops = conditions

        def poll(event: Any) -> None:
            event.data_in.user_interrupt = any(stop(event) for stop in conditions)

        for name in INTERRUPT_CALLBACKS:
            callback = getattr(highs, name, None)
            if callback is not None:
                callback.subscribe(poll)
    return conditions


def stop_on_interrupt(highs: Any, budget: TimeBudget) -> None:
    """Make a highspy object stop its MIP, simplex or IPM when ``budget`` is
    interrupted (Ctrl-C): HiGHS polls these callbacks, so it stops within a fraction
    of a second, with its best solution and bound so far."""
    interrupt_conditions(highs).append(lambda event: budget.interrupted)


def run_time_limit_s(highs: Any, seconds: float, mip: bool) -> float:
    """HiGHS's ``time_limit`` for a run that may take ``seconds``. HiGHS 1.16 measures a
    MIP against the time of its run, but an LP against the run time its object has
    accumulated over every run (measured: after a 33 s MIP, LP re-solves with 22 s left
    stopped at once, "time limit"), so an LP's limit adds that time."""
    if mip or highs is None:
        return seconds
    return seconds + float(highs.getRunTime())


def solve_appsi(opt: Any, model: Any, budget: TimeBudget, mip: bool) -> Any:
    """Solve ``model`` (``mip``: with integer variables) with the persistent appsi
    HiGHS ``opt`` within what is left of ``budget`` (never a zero or negative limit:
    :class:`TimeUp` instead); the first solve of an instance hooks up the interrupt
    callbacks."""
    highs = getattr(opt, "_solver_model", None)
    if highs is None or getattr(opt, "_mdcopt_watched", None) is not highs:
        opt.set_instance(model)
        highs = getattr(opt, "_solver_model", None)
        if highs is not None:
            stop_on_interrupt(highs, budget)
        opt._mdcopt_watched = highs
    res = _run(opt, model, highs, budget, mip)
    if (not mip and highs is not None and hasattr(highs, "clearSolver")
            and res.termination_condition == TerminationCondition.unknown):
        # Seen in HiGHS 1.16: an LP re-solved from the basis of a model that has since
        # gained many rows (the time flows) ends "unknown" where a cold start proves it
        # infeasible. Once more from scratch.
        highs.clearSolver()
        res = _run(opt, model, highs, budget, mip)
    return res


def _run(opt: Any, model: Any, highs: Any, budget: TimeBudget, mip: bool) -> Any:
    opt.config.time_limit = run_time_limit_s(highs, budget.call_limit_s(), mip)
    # Pyomo warns on stdout about HiGHS's "interrupted" status; the budget knows already.
    with LoggingIntercept(level=logging.WARNING):
        return opt.solve(model)


def _columns(opt: Any, variables: list[Any]) -> np.ndarray | None:
    """The HiGHS columns of ``variables`` in the persistent appsi solver ``opt`` (None
    where ``opt`` does not expose its map)."""
    var_map = getattr(opt, "_pyomo_var_to_solver_var_map", None)
    if var_map is None:
        return None
    return np.fromiter((var_map[id(v)] for v in variables), dtype=np.int64,
                       count=len(variables))


def primal_values(opt: Any, res: Any, variables: list[Any]) -> np.ndarray:
    """The values of ``variables`` in the solution of the last solve of the persistent
    appsi HiGHS ``opt`` (whose result is ``res``), as a vector, without loading them
    into the model: read at once from highspy's solution where ``opt`` exposes it, else
    through the result's solution loader. (Loading every variable into Pyomo took
    27 ms per LP round on an n = 50 arc model, measured on the edge cell, a third of
    the LP's own re-solve.)"""
    sol = getattr(opt, "_sol", None)
    columns = _columns(opt, variables)
    if sol is not None and columns is not None and getattr(sol, "value_valid", False):
        return np.asarray(sol.col_value, dtype=float)[columns]
    loaded = res.solution_loader.get_primals(variables)
    return np.array([loaded[v] for v in variables], dtype=float)


def lp_reduced_costs(opt: Any, variables: list[Any]) -> tuple[float, np.ndarray] | None:
    """The objective and the reduced costs of ``variables`` of the last solve of the
    persistent appsi HiGHS ``opt``, if that solve was an LP HiGHS solved to optimality
    with a valid dual solution; else None."""
    import highspy

    highs = getattr(opt, "_solver_model", None)
    sol = getattr(opt, "_sol", None)
    columns = _columns(opt, variables)
    if highs is None or sol is None or columns is None or not getattr(sol, "dual_valid", False) \
            or highs.getModelStatus() != highspy.HighsModelStatus.kOptimal \
            or any(t != highspy.HighsVarType.kContinuous for t in highs.getLp().integrality_):
        return None
    objective = float(highs.getInfo().objective_function_value)
    return objective, np.asarray(sol.col_dual, dtype=float)[columns]


class BoundStop:
    """Stops a MIP of the persistent solver ``opt`` once its dual bound reaches
    :attr:`at_least` (inf: never), through highspy's MIP interrupt callback.

    HiGHS has no cutoff for a MIP: its ``objective_bound`` option did not change a
    MIP's search in HiGHS 1.16 (measured). A model whose bound has reached the best
    plan's value holds nothing better, so its solve can end there; HiGHS then returns
    "interrupted" with that bound. Uses the solver's highspy object, which exists after
    the first solve; without it nothing stops early (:attr:`active` is False).
    """

    def __init__(self, opt: Any):
        self.at_least = math.inf
        highs = getattr(opt, "_solver_model", None)
        self.active = getattr(highs, "cbMipInterrupt", None) is not None
        if self.active:
            interrupt_conditions(highs).append(self._reached)

    def _reached(self, event: Any) -> bool:
        dual = mip_dual_bound(event)
        return dual is not None and dual >= self.at_least


def mip_dual_bound(event: Any) -> float | None:
    """The MIP dual bound of an interrupt callback's event; None for a simplex or IPM
    poll, which carries none."""
    if event.callback_type != _mip_poll():
        return None
    return float(event.data_out.mip_dual_bound)


@functools.cache
def _mip_poll() -> Any:
    import highspy

    return highspy.cb.HighsCallbackType.kCallbackMipInterrupt


class ImprovingSolutions:
    """The integer solutions HiGHS finds while it solves (its improving incumbents), as
    values of the given variables, through highspy's improving-solution callback.

    The cut loops separate these too: each one HiGHS passes on its way to the
    relaxation's optimum is a solution of the relaxation, and its broken cuts are as
    valid as the optimum's. Uses the persistent solver's highspy object, which exists
    after the first solve; if this Pyomo version does not expose it, nothing is
    recorded and the loops see only each solve's final solution. A recorded solution
    cannot make a result wrong: the cuts of any route or loop are valid.
    """

    def __init__(self, opt: Any, variables: list[Any]):
        self.solutions: list[np.ndarray] = []
        self._cols: np.ndarray | None = None
        highs = getattr(opt, "_solver_model", None)
        columns = _columns(opt, variables)
        if highs is None or columns is None or not hasattr(highs, "cbMipImprovingSolution"):
            return
        self._cols = columns
        highs.cbMipImprovingSolution.subscribe(self._record)

    @property
    def active(self) -> bool:
        """Whether the callback is subscribed."""
        return self._cols is not None

    def _record(self, event: Any) -> None:
        # A numpy array from highspy 1.11 on (before, a pointer wrapper that read zeros).
        values = np.asarray(event.data_out.mip_solution, dtype=float)
        if self._cols is not None and values.size > int(self._cols.max(initial=-1)):
            self.solutions.append(values[self._cols].copy())

    def take(self) -> list[np.ndarray]:
        """The solutions recorded since the last call."""
        out, self.solutions = self.solutions, []
        return out
