"""Separation of the resource cuts (:func:`mdcopt.models.arcs.cuts.resource_cut`) on LP
solutions: the energy cut (15c), whose capacity is each class's battery, and the
makespan's route-time cut (:mod:`mdcopt.models.arcs.makespan_cuts`), whose capacity is
a cap on the makespan.

The sets are found by a greedy heuristic (the cuts hold for every set): from each task
a class enters, the set grows one task at a time along the legs the LP flies most
between the set and the rest, and the set where the cut was most violated on the way
is kept.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np
import pyomo.environ as pyo
from numpy.typing import NDArray

from mdcopt.models.arcs.model import DEPOT, ArcModelData

MIN_VIOLATION_RTOL = 1e-4
"""A set's cut is added if the LP breaks it by more than this share of the capacity
(smaller violations lift the bound by less than the rounds they cost)."""

CUTS_PER_CLASS = 20
"""At most this many cuts per class and separation round."""

SEED_FLOW = 0.05
"""Tasks the LP enters by less than this are not grown from."""


@dataclass(frozen=True)
class ClassLegs:
    """One class's legs as dense matrices over its nodes (0: the depot), with the
    resource each leg spends and the least spent before and after each node."""

    positions: NDArray[np.intp]  # the legs' places in ``model.A``
    rows: NDArray[np.intp]
    cols: NDArray[np.intp]
    spent: NDArray[np.float64]  # the leg's resource (its head's service included)
    reach: NDArray[np.float64]  # least spent before leaving the node (0 at the depot)
    home: NDArray[np.float64]  # least still to spend after arriving (0 at the depot)


def class_legs(model: pyo.ConcreteModel, data: ArcModelData, c: int, leg: pyo.Param,
               reach: Callable[[int], float], home: Callable[[int], float]) -> ClassLegs:
    """Class c's legs with the resource ``leg`` (a Pyomo Param over the legs) and the
    node functions ``reach`` and ``home`` of :func:`resource_cut`."""
    index = model.leg_index
    positions = np.flatnonzero(index.cls == c)
    arcs = list(model.arcs_of[c])
    size = data.datas[c].size
    rows, cols = index.tail[positions], index.head[positions]
    spent = np.zeros((size + 1, size + 1))
    spent[rows, cols] = [float(leg[arc]) for arc in arcs]
    nodes = range(size + 1)
    return ClassLegs(positions, rows, cols, spent, np.array([reach(v) for v in nodes]),
                     np.array([home(v) for v in nodes]))


def flown(legs: ClassLegs, values: NDArray[np.float64]) -> NDArray[np.float64]:
    """One class's legs of the LP solution ``values`` (every leg, in the order of
    ``model.A``) as a dense matrix."""
    matrix = np.zeros_like(legs.spent)
    matrix[legs.rows, legs.cols] = values[legs.positions]
    return matrix


class _CutTerms:
    """The cut's term of every leg for one LP solution ``values``, by where the leg
    lies: computed once per separation, read at every step of every set's growth."""

    def __init__(self, legs: ClassLegs, values: NDArray[np.float64], cap: float):
        self.inner = legs.spent * values  # legs within S
        self.leaving = (legs.spent + legs.home[None, :]) * values  # S -> w
        self.entering = (legs.spent - cap + legs.reach[:, None]) * values  # u -> S
        self.threshold = MIN_VIOLATION_RTOL * cap  # the least violation worth a cut

    def violation(self, inside: NDArray[np.bool_]) -> float:
        """Left side minus right side of the cut of the node set ``inside``."""
        outside = ~inside
        legs_out = np.where(outside[None, :], self.leaving, self.inner)
        return float(legs_out[inside].sum() + self.entering[np.ix_(outside, inside)].sum())

    def gain(self, inside: NDArray[np.bool_], v: int) -> float:
        """How much the violation grows when node ``v`` (outside) joins ``inside``: its
        legs to the set turn from entering to inner, those to the rest start leaving,
        and the same for its legs from the set and from the rest (an O(size) step of the
        growth, where :meth:`violation` is O(size^2))."""
        out_of_v = np.where(inside, self.inner[v] - self.entering[v], self.leaving[v])
        into_v = np.where(inside, self.inner[:, v] - self.leaving[:, v], self.entering[:, v])
        return float(out_of_v.sum() + into_v.sum())


def violated_resource_sets(legs: ClassLegs, values: NDArray[np.float64], cap: float
                           ) -> list[set[int]]:
    """The node sets whose resource cut (capacity ``cap``) the LP solution ``values``
    of one class breaks most: at most :data:`CUTS_PER_CLASS`, grown from each task
    the LP enters."""
    terms = _CutTerms(legs, values, cap)
    size = values.shape[0] - 1
    linked = values + values.T
    inflow = values.sum(axis=0)
    found: dict[tuple[int, ...], float] = {}
    for t in np.argsort(-inflow).tolist():
        if t == DEPOT or inflow[t] < SEED_FLOW:
            continue
        inside = np.zeros(size + 1, dtype=bool)
        inside[t] = True
        violation = terms.violation(inside)
        pull = linked[t].copy()  # LP flow between each node and the set
        best, best_set = terms.threshold, None
        for _ in range(size - 1):
            candidates = np.where(inside, -1.0, pull)
            candidates[DEPOT] = -1.0
            v = int(np.argmax(candidates))
            if candidates[v] <= 0.0:
                break
            violation += terms.gain(inside, v)
            inside[v] = True
            pull += linked[v]
            if violation > best:
                best, best_set = violation, inside.copy()
        if best_set is not None:
            found[tuple(np.flatnonzero(best_set).tolist())] = best
    ranked = sorted(found, key=found.__getitem__, reverse=True)[:CUTS_PER_CLASS]
    return [set(key) for key in ranked]


def separate_resource_cuts(values: NDArray[np.float64], legs: Mapping[int, ClassLegs],
                           cap_of: Callable[[int], float],
                           add_cut: Callable[[int, set[int]], None]) -> int:
    """For each class c in ``legs``, call ``add_cut(c, S)`` for the sets S whose cut
    (capacity ``cap_of(c)``) the LP solution ``values`` (every leg, in the order of
    ``model.A``) breaks most; returns how many."""
    added = 0
    for c, class_legs_ in legs.items():
        for nodes in violated_resource_sets(class_legs_, flown(class_legs_, values), cap_of(c)):
            add_cut(c, nodes)
            added += 1
    return added
