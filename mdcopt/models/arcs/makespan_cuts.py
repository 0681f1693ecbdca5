"""Route-time cuts for the makespan objective, and their separation on LP solutions.

In the makespan relaxation a UAV's legs are bounded only through ``z`` (their sum), so
an LP solution may fly a UAV "half" of an overlong route and half of a short one. Any
plan at least as good as the best one known (makespan ``cap``) flies every UAV's route
within ``cap``: time then acts like a battery of capacity ``cap``, and the lifted
energy cut (:func:`mdcopt.models.arcs.cuts.energy_cut`) holds with times in place of
energies (``paper/exact.md``, section 4, has the argument). The LP bound with these
cuts, ``L``, bounds every plan: those within ``cap`` by ``L``, the others by ``cap``.

The sets are found by a greedy heuristic (the cut holds for every set): from each task
a UAV enters, the set grows one task at a time along the legs the LP flies most between
the set and the rest, and the set where the cut was most violated on the way is kept.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pyomo.environ as pyo
from numpy.typing import NDArray

from mdcopt.models.arcs.cuts import resource_cut
from mdcopt.models.arcs.model import DEPOT, ArcModelData

MIN_VIOLATION_RTOL = 1e-4
"""A set's cut is added if the LP breaks it by more than this share of the cap (smaller
violations lift the bound by less than the rounds they cost)."""

CUTS_PER_UAV = 20
"""At most this many cuts per UAV and separation round."""

SEED_FLOW = 0.05
"""Tasks the LP enters by less than this are not grown from."""


def reach_s(data: ArcModelData, c: int, node: int) -> float:
    """Least completion time at ``node`` (the straight flight there and its
    transmission): 0 at the depot, s."""
    cd = data.datas[c]
    return 0.0 if node == DEPOT else float(cd.out_s[node - 1] + cd.tran_s[node - 1])


def home_s(data: ArcModelData, c: int, node: int) -> float:
    """Least time still to fly after ``node`` (straight home): 0 at the depot, s."""
    return 0.0 if node == DEPOT else float(data.datas[c].back_s[node - 1])


def route_time_cut(model: pyo.ConcreteModel, data: ArcModelData, c: int, nodes: set[int],
                   cap_s: float, cuts: pyo.ConstraintList | None = None) -> None:
    """Add the route-time cut of UAV class c (one UAV) for task node set S::

        sum over legs touching S of t * x + sum over legs S -> task w of home(w) * x
            <= sum over legs u -> S of (cap - reach(u)) * x

    valid for every plan whose UAVs each finish within ``cap_s``; to ``cuts``, by
    default ``model.route_time_cuts``."""
    resource_cut(model, c, nodes, model.leg_s, lambda u: reach_s(data, c, u),
                 lambda w: home_s(data, c, w), cap_s,
                 model.route_time_cuts if cuts is None else cuts)


@dataclass(frozen=True)
class _ClassLegs:
    """One class's legs as dense matrices over its nodes (0: the depot)."""

    arcs: list[tuple[int, int, int]]
    rows: NDArray[np.intp]
    cols: NDArray[np.intp]
    time_s: NDArray[np.float64]
    reach_s: NDArray[np.float64]
    home_s: NDArray[np.float64]


class RouteTimeSeparator:
    """Finds the task sets whose route-time cut an LP solution of ``model`` breaks,
    and adds their cuts (see the module)."""

    def __init__(self, model: pyo.ConcreteModel, data: ArcModelData):
        self.model, self.data = model, data
        self._legs = [self._class_legs(c) for c in range(len(data.datas))]

    def _class_legs(self, c: int) -> _ClassLegs:
        arcs = list(self.model.arcs_of[c])
        size = self.data.datas[c].size
        rows = np.array([a for _, a, _ in arcs], dtype=np.intp)
        cols = np.array([b for _, _, b in arcs], dtype=np.intp)
        time = np.zeros((size + 1, size + 1))
        time[rows, cols] = [float(self.model.leg_s[arc]) for arc in arcs]
        reach = np.array([reach_s(self.data, c, v) for v in range(size + 1)])
        home = np.array([home_s(self.data, c, v) for v in range(size + 1)])
        return _ClassLegs(arcs, rows, cols, time, reach, home)

    def separate(self, cap_s: float, cuts: pyo.ConstraintList | None = None) -> int:
        """Add the cuts (capacity ``cap_s``, to ``cuts``, by default
        ``model.route_time_cuts``) of the sets the loaded LP solution breaks most;
        returns how many were added."""
        added = 0
        for c, legs in enumerate(self._legs):
            flown = np.zeros_like(legs.time_s)
            flown[legs.rows, legs.cols] = [self.model.x[arc].value or 0.0
                                           for arc in legs.arcs]
            for nodes in _violated_sets(_CutTerms(legs, flown, cap_s), flown):
                route_time_cut(self.model, self.data, c, nodes, cap_s, cuts)
                added += 1
        return added


class _CutTerms:
    """The cut's term of every leg for one LP solution ``flown``, by where the leg
    lies: computed once per separation, read at every step of every set's growth."""

    def __init__(self, legs: _ClassLegs, flown: NDArray[np.float64], cap_s: float):
        self.inner = legs.time_s * flown  # legs within S: t * x
        self.leaving = (legs.time_s + legs.home_s[None, :]) * flown  # S -> w
        self.entering = (legs.time_s - cap_s + legs.reach_s[:, None]) * flown  # u -> S
        self.threshold = MIN_VIOLATION_RTOL * cap_s  # the least violation worth a cut

    def violation_s(self, inside: NDArray[np.bool_]) -> float:
        """Left side minus right side of the cut of the node set ``inside``."""
        outside = ~inside
        legs_out = np.where(outside[None, :], self.leaving, self.inner)
        return float(legs_out[inside].sum() + self.entering[np.ix_(outside, inside)].sum())


def _violated_sets(terms: _CutTerms, flown: NDArray[np.float64]) -> list[set[int]]:
    """The most violated distinct sets grown from each task the LP enters."""
    size = flown.shape[0] - 1
    linked = flown + flown.T
    inflow = flown.sum(axis=0)
    found: dict[tuple[int, ...], float] = {}
    for t in np.argsort(-inflow).tolist():
        if t == DEPOT or inflow[t] < SEED_FLOW:
            continue
        inside = np.zeros(size + 1, dtype=bool)
        inside[t] = True
        best, best_set = terms.threshold, None
        for _ in range(size - 1):
            pull = linked[inside].sum(axis=0)
            pull[inside] = -1.0
            pull[DEPOT] = -1.0
            v = int(np.argmax(pull))
            if pull[v] <= 0.0:
                break
            inside[v] = True
            violation = terms.violation_s(inside)
            if violation > best:
                best, best_set = violation, inside.copy()
        if best_set is not None:
            found[tuple(np.flatnonzero(best_set).tolist())] = best
    ranked = sorted(found, key=found.__getitem__, reverse=True)[:CUTS_PER_UAV]
    return [set(key) for key in ranked]
