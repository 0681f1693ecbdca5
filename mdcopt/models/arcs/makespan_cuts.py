"""Route-time cuts for the makespan objective, and their separation on LP solutions.

In the makespan relaxation a UAV's legs are bounded only through ``z`` (their sum), so
an LP solution may fly a UAV "half" of an overlong route and half of a short one. Any
plan at least as good as the best one known (makespan ``cap``) flies every UAV's route
within ``cap``: time then acts like a battery of capacity ``cap``, and the lifted
energy cut (:func:`mdcopt.models.arcs.cuts.energy_cut`) holds with times in place of
energies (``paper/exact.md``, section 4, has the argument). The LP bound with these
cuts, ``L``, bounds every plan: those within ``cap`` by ``L``, the others by ``cap``.
The sets are found as the energy cut's are (:mod:`mdcopt.models.arcs.resource_separation`).
"""

from __future__ import annotations

from functools import partial

import numpy as np
import pyomo.environ as pyo
from numpy.typing import NDArray

from mdcopt.models.arcs.cuts import resource_cut
from mdcopt.models.arcs.model import DEPOT, ArcModelData
from mdcopt.models.arcs.resource_separation import class_legs, separate_resource_cuts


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


class RouteTimeSeparator:
    """Finds the task sets whose route-time cut an LP solution of ``model`` breaks,
    and adds their cuts (see the module)."""

    def __init__(self, model: pyo.ConcreteModel, data: ArcModelData):
        self.model, self.data = model, data
        self._legs = {c: class_legs(model, data, c, model.leg_s, partial(reach_s, data, c),
                                    partial(home_s, data, c)) for c in range(len(data.datas))}

    def separate(self, values: NDArray[np.float64], cap_s: float,
                 cuts: pyo.ConstraintList | None = None) -> int:
        """Add the cuts (capacity ``cap_s``, to ``cuts``, by default
        ``model.route_time_cuts``) of the sets the LP solution ``values`` (the legs in
        the order of ``model.A``) breaks most; returns how many were added."""
        return separate_resource_cuts(
            values, self._legs, lambda c: cap_s,
            lambda c, nodes: route_time_cut(self.model, self.data, c, nodes, cap_s, cuts))
