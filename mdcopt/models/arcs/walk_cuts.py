"""The timed walk LP over the arc model's cuts: a bound for the re-solves that stall.

The arc model's LP relaxes the routes to legs; the timed route LP
(:mod:`mdcopt.models.routes.time_bound`) prices whole walks but knows no battery. Where
a plan's routes run close to the battery (the centre cell, ``paper/exact.md``,
section 4), each alone stays well below the optimum, and the integer re-solves of the
loop climb from the arc LP's bound for minutes. Here the walk LP gets the cuts the arc
model holds as rows over the walks' legs (:class:`mdcopt.models.routes.walk_lp.LegRows`):
a walk's coefficient in a cut is the sum of its legs', so a plan's routes, whose legs
are the plan's, keep every cut the plan keeps. With the rows' duals taken off the legs
in the grid's DP, Lasdon's bound (:func:`mdcopt.models.routes.walk_lp.dual_bound`) is
a lower bound on every plan of mean at most the best one's, and at the best bound's
duals a leg through which every walk leaves no room for a plan below the best one is
in none (:func:`mdcopt.models.routes.time_bound.barred_by`).

Only the cut families that every plan keeps become rows (:data:`ROW_FAMILIES`); the
branch's route count and the legs fixed by reduced costs stay out (the walks may fly
those legs: a relaxation).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import pyomo.environ as pyo
from numpy.typing import NDArray
from pyomo.repn import generate_standard_repn

from mdcopt.errors import SolverError
from mdcopt.instance import Instance
from mdcopt.models.arcs.model import ArcModelData
from mdcopt.models.budget import TimeUp
from mdcopt.models.context import SolveContext
from mdcopt.models.routes.time_bound import (
    GRID_STEPS,
    TimedRounds,
    barred_by,
    bounded_legs,
    grid_walks,
)
from mdcopt.models.routes.walk_lp import LegRows, WalkLP

ROW_FAMILIES = ("two_cycles", "energy_15c_fleet", "subtour_cuts", "deadline_15d_cuts",
                "energy_15c_cuts", "battery_15c_count_cuts")
"""The arc model's rows that every plan keeps whatever the branch and the best plan
(``paper/exact.md``, section 4, gives each one's validity)."""

SMOOTHING = 0.7
"""Wentges' smoothing of the column generation (:class:`TimedRounds`). Measured
(centre, seed 6, the arc root's 1,338 cuts as rows): 215 rounds, 84 s without it;
105 rounds, 51 s at 0.7; 98 at 0.85; the same bound, 123.323."""


def leg_rows(model: pyo.ConcreteModel, classes: int) -> LegRows:
    """The rows of :data:`ROW_FAMILIES` in ``model`` over its legs ``x[c, a, b]`` of
    its ``classes`` classes; a row over anything but legs is left out (a relaxation)."""
    lower: list[float] = []
    upper: list[float] = []
    entries: list[list[tuple[int, int, int, float]]] = [[] for _ in range(classes)]
    for name in ROW_FAMILIES:
        component = model.component(name)
        for con in () if component is None else component.values():
            row = _row_of(con)
            if row is None:
                continue
            for (c, a, b), coef in row[0]:
                entries[c].append((len(lower), a, b, coef))
            lower.append(row[1])
            upper.append(row[2])
    return LegRows(np.array(lower, dtype=float), np.array(upper, dtype=float),
                   [_arrays(e) for e in entries])


def _row_of(con: pyo.Constraint
            ) -> tuple[list[tuple[tuple[int, int, int], float]], float, float] | None:
    """(leg, coefficient) pairs and bounds of an active linear row over legs alone."""
    if not con.active:
        return None
    repn = generate_standard_repn(con.body, compute_values=True)
    if not repn.is_linear() or any(v.parent_component().name != "x"
                                   for v in repn.linear_vars):
        return None
    lower = -math.inf if con.lower is None else float(pyo.value(con.lower)) - repn.constant
    upper = math.inf if con.upper is None else float(pyo.value(con.upper)) - repn.constant
    return ([(v.index(), float(a)) for v, a in zip(repn.linear_vars, repn.linear_coefs,
                                                   strict=True)], lower, upper)


def _arrays(entries: list[tuple[int, int, int, float]]
            ) -> tuple[NDArray[np.int64], NDArray[np.int64], NDArray[np.int64],
                       NDArray[np.float64]]:
    if not entries:
        empty = np.zeros(0, dtype=np.int64)
        return empty, empty, empty, np.zeros(0)
    rows, a, b, coef = zip(*entries, strict=True)
    return (np.array(rows, dtype=np.int64), np.array(a, dtype=np.int64),
            np.array(b, dtype=np.int64), np.array(coef, dtype=float))


@dataclass(frozen=True)
class WalkCutBound:
    """The bound the walk LP over the cuts proved, and per class the legs between its
    tasks (local order) that no plan below ``below_s`` (the best plan's value it was
    given) flies."""

    bound_s: float
    below_s: float
    barred: list[tuple[int, NDArray[np.bool_]]]


@dataclass(frozen=True)
class WalkCutJob:
    """What the walk LP over the cuts needs, all of it picklable, so that it can run in
    a process of its own (:mod:`mdcopt.models.arcs.walk_cut_run`): the problem, the
    arc model's classes, its rows of :data:`ROW_FAMILIES`, the best plan, the seconds
    it may take, and the bound below which its LP is of no use."""

    instance: Instance
    data: ArcModelData
    rows: LegRows
    routes: list[list[int]]
    share_s: float
    useful_above_s: float = -math.inf


def walk_cut_job(ctx: SolveContext, model: pyo.ConcreteModel, data: ArcModelData,
                 share_s: float, useful_above_s: float = -math.inf) -> WalkCutJob:
    """The job of the walk LP over the cuts ``model`` holds now, from the best plan of
    ``ctx`` (the mean, no drops, real legs: the classes of ``data`` are the UAV
    classes)."""
    assert ctx.routes is not None and ctx.objective == "avg" and not ctx.shortened
    return WalkCutJob(ctx.instance, data, leg_rows(model, len(data.datas)),
                      [list(r) for r in ctx.routes], share_s, useful_above_s)


def run_job(job: WalkCutJob, floor: Callable[[], float] | None = None
            ) -> WalkCutBound | None:
    """:func:`walk_cut_bound` of the job, in a solve context of its own whose budget is
    the job's share and whose plan is the job's (scored by the evaluator again)."""
    ctx = SolveContext.create(job.instance, "avg", job.share_s)
    if not ctx.offer(job.routes, "the arc loop's best plan"):
        raise SolverError("the walk LP over the cuts was given a plan that is not one")
    return walk_cut_bound(ctx, job.rows, job.data, job.useful_above_s, floor)


def walk_cut_bound(ctx: SolveContext, rows: LegRows, data: ArcModelData,
                   useful_above_s: float = -math.inf,
                   floor: Callable[[], float] | None = None) -> WalkCutBound | None:
    """The walk LP over the rows ``rows`` (see the module) within the budget of
    ``ctx``, on the timed route bound's coarse grid, its first walks the best plan's
    routes; None where the grid does not fit in memory, no round ended, or the LP's
    value fell to ``useful_above_s``, or to what ``floor`` says the loop has proven
    since (asked every round): then no bound of its own could pass that, and the
    rounds stop there. Needs a plan, the mean, no drops and real legs (the classes of
    ``data`` are then the UAV classes)."""
    assert ctx.routes is not None and ctx.objective == "avg" and not ctx.shortened
    classes, datas = data.classes, data.datas
    walks = grid_walks(ctx, datas, GRID_STEPS[0])
    if walks is None:
        return None
    lp = WalkLP(ctx.instance.n, [len(c) for c in classes], 2.0 * ctx.value_s, ctx.budget,
                rows)
    rounds = TimedRounds(ctx, datas, lp, 1.0 / ctx.instance.m,
                         source="walk LP with the arc model's cuts", smoothing=SMOOTHING,
                         useful_above=useful_above_s, floor=floor)
    for c, uavs in enumerate(classes):
        local = datas[c].local_of()
        for i in uavs:
            if ctx.routes[i]:
                rounds.add(c, [local[j] for j in ctx.routes[i]])
    with contextlib.suppress(TimeUp):
        rounds.run(walks, ctx.budget)
    if rounds.duals is None or rounds.value <= rounds.useful_above:
        return None  # no round ended, or its LP fell to the bound the solve has
    barred: list[tuple[int, NDArray[np.bool_]]] = []
    with contextlib.suppress(TimeUp):
        barred = [(b.c, barred_by(datas[b.c], b, ctx.value_s, rounds))
                  for b in bounded_legs(ctx, datas, rounds, walks)]
    return WalkCutBound(rounds.best, ctx.value_s, barred)
