"""What an exact solve carries from model to model: the solve context.

A :class:`SolveContext` holds the problem, the options, the time budget, the best plan
found so far (shared by every model of a portfolio, each scored by the evaluator) and
the best bound proven so far, with the trace of both over time. Models report into
it; :meth:`SolveContext.result` turns it into the one :class:`mdcopt.result.Result`.
"""

from __future__ import annotations

import math
import sys
from dataclasses import dataclass, field, replace
from typing import Any, TextIO

from mdcopt.evaluator import evaluate, no_plan_result
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import (
    ClassData,
    class_data,
    route_cost_s,
    route_usable,
    uav_classes,
)
from mdcopt.plan import Plan
from mdcopt.result import Objective, Result, Status
from mdcopt.tolerances import proves


@dataclass(frozen=True)
class Outcome:
    """What one model's search ended with (its plans and bounds went into the context).

    ``closed``: the search is exhausted, so the context's best plan is optimal (or,
    with no plan, the instance is infeasible). ``infeasible``: the reason, where the
    search proved that no plan exists.
    """

    closed: bool = False
    infeasible: str | None = None


@dataclass(frozen=True)
class BarredLegs:
    """Legs that no plan with an objective below ``below_s`` flies: per UAV class (in
    the order of :func:`mdcopt.models.classes.uav_classes`), a (task, task) boolean
    array over the class's local tasks (``paper/exact.md``, section 4)."""

    below_s: float
    legs: tuple[Any, ...]


@dataclass
class Progress:
    """Events of a solve: the trace ``[t_s, incumbent_s, bound_s]`` and, when
    ``stream`` is given, one line per event there (``--verbose``)."""

    stream: TextIO | None = None
    trace: list[list[float | None]] = field(default_factory=list)

    def event(self, t_s: float, phase: str, incumbent_s: float | None,
              bound_s: float | None) -> None:
        """Record the state after ``phase``; the trace keeps only changes, and its
        bounds never decrease (every bound in it was proven, so the best one holds)."""
        last = self.trace[-1][2] if self.trace else None
        if last is not None and (bound_s is None or bound_s < last):
            bound_s = last
        point = [round(t_s, 4), incumbent_s, bound_s]
        if not self.trace or self.trace[-1][1:] != point[1:]:
            self.trace.append(point)
        if self.stream is not None:
            gap = ("-" if incumbent_s is None or bound_s is None or incumbent_s <= 0
                   else f"{100 * (incumbent_s - bound_s) / incumbent_s:.2f}%")
            inc = "-" if incumbent_s is None else f"{incumbent_s:.6g}"
            low = "-" if bound_s is None else f"{bound_s:.6g}"
            print(f"exact {t_s:8.2f} s  {phase:<24} incumbent {inc:>10}  bound {low:>10}  "
                  f"gap {gap}", file=self.stream, flush=True)


class RelaxedScorer:
    """Plans scored on legs shortened by the collection radii (the relaxation of
    :func:`mdcopt.models.classes.class_data`): what a shortened solve's models optimise.
    These values only ever serve as bounds; reported plans are the evaluator's."""

    def __init__(self, instance: Instance, objective: Objective):
        self.instance, self.objective = instance, objective
        self.data: dict[int, ClassData] = {}
        for c in uav_classes(instance):
            data = class_data(instance, c, shorten=True)
            for i in c:
                self.data[i] = data

    def score(self, routes: list[list[int]]) -> tuple[int, float] | None:
        """(unserved, objective) of a plan on shortened legs, None if it breaks a limit."""
        times, served = [], set()
        for i, route in enumerate(routes):
            if not route:
                times.append(0.0)
                continue
            data = self.data[i]
            local_of = data.local_of()
            if any(j not in local_of or j in served for j in route):
                return None
            local = [local_of[j] for j in route]
            if not route_usable(data, local):
                return None
            served.update(route)
            times.append(route_cost_s(data, local))
        value = max(times) if self.objective == "makespan" else sum(times) / len(times)
        return self.instance.n - len(served), float(value)


@dataclass
class SolveContext:
    """One exact solve's state (see the module docstring)."""

    instance: Instance
    objective: Objective
    budget: TimeBudget
    solver: str = "appsi_highs"
    allow_drop: bool = False
    progress: Progress = field(default_factory=Progress)
    value_s: float = math.inf  # the best plan's objective (the evaluator's; see shortened)
    unserved: int = 0  # its unserved tasks (drop mode)
    bound_s: float = -math.inf  # best proven lower bound on the objective
    notes: list[str] = field(default_factory=list)
    stats: dict[str, Any] = field(default_factory=dict)
    plan_source: str | None = None  # which part of the solve found the best plan
    bound_source: str | None = None  # ... and proved the best bound
    shortened: bool = False  # legs shortened by the collection radii: a relaxation
    candidates: list[list[list[int]]] = field(default_factory=list)  # plans kept, in order
    barred: BarredLegs | None = None  # legs no plan better than a given value flies
    _relaxed: RelaxedScorer | None = None

    @property
    def routes(self) -> list[list[int]] | None:
        """The best plan (task indices per UAV): the last one kept."""
        return self.candidates[-1] if self.candidates else None

    @classmethod
    def create(cls, instance: Instance, objective: Objective, time_limit_s: float, *,
               solver: str = "appsi_highs", allow_drop: bool = False,
               verbose: bool | TextIO = False, shortened: bool = False) -> SolveContext:
        """A context whose budget starts now; ``verbose`` prints events to stderr (or
        to the stream given); ``shortened`` solves the relaxation on shortened legs."""
        stream = (sys.stderr if verbose is True else verbose) if verbose else None
        return cls(instance, objective, TimeBudget(time_limit_s), solver, allow_drop,
                   Progress(stream), shortened=shortened)

    # ----- what models report -----------------------------------------------------------
    def offer(self, routes: list[list[int]] | None, source: str) -> bool:
        """Keep ``routes`` if the evaluator finds it feasible and better than the best
        plan (serving more tasks first, with drops); returns whether it was kept."""
        if routes is None:
            return False
        if self.shortened:
            if self._relaxed is None:
                self._relaxed = RelaxedScorer(self.instance, self.objective)
            relaxed = self._relaxed.score(routes)
            if relaxed is None:
                return False
            key = relaxed
        else:
            scored = evaluate(self.instance, Plan.from_indices(self.instance, routes),
                              objective=self.objective, allow_drop=self.allow_drop)
            if not scored.feasible or scored.objective_s is None:
                return False
            key = (len(scored.unserved), float(scored.objective_s))
        if self.routes is not None and key >= (self.unserved, self.value_s):
            return False
        self.unserved, self.value_s = key
        self.candidates.append(routes)
        self.plan_source = source
        self.event(f"plan ({source})")
        return True

    def raise_bound(self, bound_s: float | None, source: str) -> None:
        """Take a proven lower bound on the objective (ignored with drops, whose
        models bound another objective)."""
        if bound_s is None or self.allow_drop or not bound_s > self.bound_s:
            return
        self.bound_s = float(bound_s)
        self.bound_source = source
        self.event(f"bound ({source})")

    def event(self, phase: str) -> None:
        """Tell the progress what the solve stands at (on shortened legs the best plan's
        value is the relaxation's, not a plan's: it is not shown)."""
        incumbent = self.value_s if self.routes is not None and not self.shortened else None
        bound = self.shown_bound()
        self.progress.event(self.budget.elapsed_s(), phase, incumbent, bound)

    def note(self, text: str) -> None:
        """A line for the result's message."""
        self.notes.append(text)

    # ----- what models ask --------------------------------------------------------------
    def shown_bound(self) -> float | None:
        """The bound as reported: proven, finite, at most the best plan's objective."""
        if not math.isfinite(self.bound_s):
            return None
        return min(self.bound_s, self.value_s)

    @property
    def gap_closed(self) -> bool:
        """Whether the bound already proves the best plan optimal."""
        return (self.routes is not None and not self.allow_drop
                and proves(self.bound_s, self.value_s))

    # ----- the result -------------------------------------------------------------------
    def result(self, outcome: Outcome, model: str) -> Result:
        """Score the best plan with the evaluator and say what was proven."""
        runtime = self.budget.elapsed_s()
        stopped = ("interrupted" if self.budget.interrupted
                   else "time limit" if self.budget.expired else "")
        proven = outcome.closed or self.gap_closed
        if self.routes is None:
            proven_infeasible = outcome.infeasible is not None or (outcome.closed and not stopped)
            # no_solution only when the limit (or Ctrl-C) stopped the search; a search that
            # ended without a plan or a proof before it is a failure of the solver.
            status: Status = ("infeasible" if proven_infeasible else
                              "no_solution" if stopped else "error")
            why = (f"infeasible: {outcome.infeasible or 'no plan exists (search complete)'}"
                   if proven_infeasible else f"no plan found ({stopped})" if stopped else
                   "the search ended without a plan or a proof")
            result = no_plan_result(self.instance, objective=self.objective, method="exact",
                                    status=status, message=self._message(why),
                                    allow_drop=self.allow_drop, runtime_s=runtime)
            if status == "no_solution" and not self.allow_drop:
                # What the search proved holds for every plan, found or not.
                result = replace(result, bound_s=self.shown_bound(), gap=None)
        else:
            bound = self.value_s if proven else (None if self.allow_drop
                                                 else self.shown_bound())
            why = ("proven optimal" if proven else "interrupted" if self.budget.interrupted
                   else f"stopped: {stopped or 'search ended'}")
            result = evaluate(self.instance, Plan.from_indices(self.instance, self.routes),
                              objective=self.objective, method="exact",
                              allow_drop=self.allow_drop, bound_s=bound,
                              proven_optimal=bound is not None, runtime_s=runtime,
                              message=self._message(why))
        self.progress.event(runtime, "end", result.objective_s if self.routes else None,
                            result.bound_s)
        extra = {"exact": {"model": model, "interrupted": self.budget.interrupted,
                           "plan_from": self.plan_source, "bound_from": self.bound_source,
                           **self.stats},
                 "trace": self.progress.trace}
        return replace(result, extra=extra)

    def _message(self, head: str) -> str:
        sources = []
        if self.plan_source:
            sources.append(f"plan from {self.plan_source}")
        if self.bound_source and not self.allow_drop:
            sources.append(f"bound from {self.bound_source}")
        return "; ".join([head, *sources, *self.notes])
