"""The least reduced cost of a class's routes within a route-time cap, over a relaxation.

A route within the cap T (every task by its deadline, home by T) is, on a time grid
of step delta with every leg's time rounded *down* to whole steps, a walk that reaches
each task by that task's latest step and home by floor(T / delta): rounding down never
lengthens a leg. An elementary route is also an ng-route
(:class:`mdcopt.models.routes.ng.NgRelaxation`). So the least reduced cost over the
grid's ng-walks within the cap is at most that of every route within the cap, which is
what the certificate of :mod:`mdcopt.models.routes.cap_cover` needs. Energy is left
out, a further relaxation.

With a weight w on the route's time (the mean's reduced cost ``w c_r - sum pi - mu``,
:mod:`mdcopt.models.routes.time_bound`), each leg is also charged w times its real
time (the flight home too): the grid only decides which walks are within the limits,
and a route's walk costs exactly what the route does. (Charging the rounded-down grid
time would also bound, but loses up to a step per leg.)

The DP runs forward over the grid. The state (step, task, ng memory) holds the least
reduced cost of a walk that reaches the task at that step. A state no better than the
same (task, memory) at an earlier step is not extended: the earlier one can make every
move it can, at the same cost (a leg's cost does not depend on when it is flown).
"""

from __future__ import annotations

import dataclasses
import functools
from typing import Any

import numpy as np
from numpy.typing import NDArray

from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import ClassData
from mdcopt.models.routes.labeling import Labeling, PricingQuery, Route
from mdcopt.models.routes.ng import NgRelaxation

CHECK_EVERY_STEPS = 256
"""Grid steps between two looks at the budget."""

THRESHOLD_SLACK = 1e-9
"""Relative slack on the cap and the deadlines: a route the evaluator puts exactly at a
limit stays in, whatever the float noise between the evaluator's sums and these."""

def least_leg_s(data: ClassData) -> float:
    """The shortest time any first leg or leg between tasks takes (transmission at its
    head included), s: the grid's step may not be longer (a walk must move forward)."""
    legs = [data.out_s[data.out_ok] + data.tran_s[data.out_ok],
            (data.leg_s + data.tran_s[None, :])[data.leg_ok]]
    return float(min((x.min() for x in legs if x.size), default=np.inf))


class CapWalks:
    """The grid's ng-walks of one class within a cap (see the module).

    Parameters
    ----------
    data
        The class.
    ng
        Its ng relaxation (its memory moves ``ng.to`` and leg costs are used).
    cap_s
        The route-time cap T, s.
    step_s
        The grid's step, s; at most :func:`least_leg_s`.
    """

    def __init__(self, data: ClassData, ng: NgRelaxation, cap_s: float, step_s: float):
        if not 0.0 < step_s <= least_leg_s(data):
            raise ValueError(f"grid step {step_s} s must be in (0, the shortest leg]")
        self.data, self.ng, self.step_s = data, ng, step_s
        self.memories = ng.memories
        self.first = _steps_down(data.out_s + data.tran_s, step_s)
        self.legs = _steps_down(data.leg_s + data.tran_s[None, :], step_s)
        last_step = _steps_within(cap_s, step_s)
        latest = _steps_within(np.minimum(data.finish_cap_s, cap_s), step_s)
        self.latest = np.minimum(latest, last_step - _steps_down(data.back_s, step_s))
        self.last_step = int(last_step)
        self._flat = np.empty((self.last_step + 1) * data.size * self.memories)
        self.steps = self._flat.reshape(self.last_step + 1, data.size, self.memories)
        self._start = self._arc = np.zeros(0)  # the last run's first-leg and leg costs

    @property
    def starts(self) -> NDArray[np.bool_]:
        """The tasks a walk can start at: reached from the depot by their latest step."""
        return self.data.out_ok & (self.first <= self.latest)

    def least(self, duals: NDArray[np.float64], mu: float,
              budget: TimeBudget | None = None, weight: float = 0.0,
              prices: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Run the DP at the duals (the class's tasks, local order) and the class row's
        dual ``mu``; returns, per (last task, memory), the least reduced cost
        ``weight * time home - sum of duals visited - mu`` of a walk home within the
        cap, at the walk's real time (inf: none); less the legs' ``prices`` where
        given (:meth:`mdcopt.models.routes.ng.NgRelaxation.leg_costs`)."""
        d, k, g = self.data, self.data.size, self.memories
        start, self._arc, home = self.ng.leg_costs(duals, weight, prices)
        self._start = np.where(self.starts, start, np.inf)
        flat = self._flat
        flat.fill(np.inf)
        for b in np.flatnonzero(np.isfinite(self._start)).tolist():
            flat[(self.first[b] * k + b) * g + self.ng.alone] = self._start[b]
        best = np.full((k, g), np.inf)
        heads = np.arange(k)[None, :]
        for t in range(self.last_step + 1):
            if budget is not None and t % CHECK_EVERY_STEPS == 0:
                budget.check()
            here = self.steps[t]
            tails, mems = np.nonzero(here < best)
            if tails.size == 0:
                continue
            np.minimum(best, here, out=best)
            arrive = t + self.legs[tails]
            memory = self.ng.to[tails[:, None], heads, mems[:, None]]
            ok = d.leg_ok[tails] & (memory >= 0) & (arrive <= self.latest[None, :])
            value = here[tails, mems][:, None] + self._arc[tails]
            cells = (arrive * k + heads) * g + memory
            np.minimum.at(flat, cells[ok], value[ok])
        return best + home[:, None] - mu

    def leg_least(self, duals: NDArray[np.float64], mu: float, weight: float,
                  ahead: NDArray[np.float64], budget: TimeBudget | None = None,
                  prices: NDArray[np.float64] | None = None) -> NDArray[np.float64]:
        """Per leg a -> b (local tasks), the least reduced cost (as :meth:`least`) of
        a walk home within the cap that flies it (inf: none): the DP forward, joined
        with ``ahead`` (:meth:`ahead` at the same duals and prices) after the leg."""
        self.least(duals, mu, budget, weight, prices)
        d, k, g = self.data, self.data.size, self.memories
        flat = ahead.reshape(-1)
        moves, targets = self._moves
        out = np.full((k, k), np.inf)
        for t in range(self.last_step + 1):
            if budget is not None and t % CHECK_EVERY_STEPS == 0:
                budget.check()
            here = self.steps[t]
            arrive = t + self.legs
            ok = moves & (arrive <= self.latest[None, :])[:, :, None] \
                & np.isfinite(here)[:, None, :]
            if not ok.any():
                continue
            cells = np.where(ok, arrive[:, :, None] * (k * g) + targets, 0)
            value = here[:, None, :] + self._arc[:, :, None] + flat[cells]
            np.minimum(out, np.where(ok, value, np.inf).min(axis=2), out=out)
        return np.where(d.leg_ok, out, np.inf)

    @functools.cached_property
    def _moves(self) -> tuple[NDArray[np.bool_], NDArray[np.int64]]:
        """(a, b, memory): whether the move a -> b is allowed from that memory, and the
        flat index (within one step's block) of the state it reaches."""
        k, g = self.data.size, self.memories
        moves = self.data.leg_ok[:, :, None] & (self.ng.to >= 0)
        targets = np.arange(k)[None, :, None] * g + np.maximum(self.ng.to, 0)
        return moves, targets

    def ahead(self, duals: NDArray[np.float64], mu: float, weight: float,
              budget: TimeBudget | None = None, prices: NDArray[np.float64] | None = None
              ) -> NDArray[np.float64]:
        """(step, task, memory): the least reduced cost still to come from the state,
        ``weight`` times the time still to fly and ``-mu`` included, the legs'
        ``prices`` taken off where given (inf: the state cannot get home in time). A
        route at the task at time t, with that ng memory, has at least
        ``ahead[floor(t / step_s)]`` still to come: its legs on from there, rounded
        down, reach the grid's states no later than its own times."""
        k, g = self.data.size, self.memories
        _, arc, home = self.ng.leg_costs(duals, weight, prices)
        home = home - mu
        ahead = np.full_like(self.steps, np.inf)
        flat = ahead.reshape(-1)
        moves, targets = self._moves
        for t in range(self.last_step, -1, -1):
            if budget is not None and t % CHECK_EVERY_STEPS == 0:
                budget.check()
            arrive = t + self.legs
            ok = moves & (arrive <= self.latest[None, :])[:, :, None]
            cells = np.where(ok, arrive[:, :, None] * (k * g) + targets, 0)
            onward = np.where(ok, arc[:, :, None] + flat[cells], np.inf).min(axis=1)
            ahead[t] = np.where((t <= self.latest)[:, None],
                                np.minimum(home[:, None], onward), np.inf)
        return ahead

    def enumerate(self, cls: int, query: PricingQuery, ahead: NDArray[np.float64],
                  through: NDArray[np.float64], budget: TimeBudget, max_labels: int
                  ) -> list[Route]:
        """Every task set's cheapest elementary route within ``query.threshold``: the
        routes of :meth:`labeling`'s run. Raises :class:`LabelLimit` past ``max_labels``
        labels."""
        labels = self.labeling(cls, query, ahead, through, budget, max_labels)
        return [route for _, route in labels.run()]

    def labeling(self, cls: int, query: PricingQuery, ahead: NDArray[np.float64],
                 through: NDArray[np.float64], budget: TimeBudget | None, max_labels: int
                 ) -> Labeling:
        """The enumeration's labeling, not yet run (:class:`Labeling` with
        ``same_set_only``): over the legs whose least reduced cost through them
        (``through``, :meth:`leg_least`) is within the threshold, each label pruned by
        ``ahead`` (:meth:`ahead`); all at the query's duals and weight."""
        kept = dataclasses.replace(self.data,
                                   leg_ok=self.data.leg_ok & ~(through > query.threshold))
        return Labeling(kept, cls, query, same_set_only=True, max_labels=max_labels,
                        budget=budget, ng=self.ng, time_bounds=(ahead, self.step_s))

    def walks(self, reduced: NDArray[np.float64], limit: int, below: float
              ) -> list[list[int]]:
        """The walks (local task indices) of the last run with reduced cost under
        ``below``, most negative first, at most ``limit``."""
        order = np.flatnonzero(reduced.ravel() < below)
        order = order[np.argsort(reduced.ravel()[order], kind="stable")]
        out: list[list[int]] = []
        for cell in order.tolist():
            b, mem = divmod(cell, self.memories)
            column = self.steps[:, b, mem]
            t = int(np.argmin(column))
            walk = self._trace(t, b, mem, float(column[t]))
            if walk is not None and walk not in out:
                out.append(walk)
            if len(out) >= limit:
                break
        return out

    def _trace(self, t: int, b: int, mem: int, value: float) -> list[int] | None:
        """A walk that reaches state (t, b, mem) at ``value``, by going back through
        states whose value plus the move's equals it."""
        walk = [b]
        while not (t == self.first[b] and mem == self.ng.alone and _same(self._start[b], value)):
            step = self._step_back(t, b, mem, value)
            if step is None:
                return None
            t, b, mem, value = step
            walk.append(b)
        return walk[::-1]

    def _step_back(self, t: int, b: int, mem: int, value: float
                   ) -> tuple[int, int, int, float] | None:
        for a in np.flatnonzero(self.data.leg_ok[:, b]).tolist():
            before = t - int(self.legs[a, b])
            mems = np.flatnonzero(self.ng.to[a, b] == mem)
            if before < 0 or mems.size == 0:
                continue
            values = self.steps[before, a, mems]
            hit = np.flatnonzero(_same(values + self._arc[a, b], value))
            if hit.size:
                m = int(mems[hit[0]])
                return before, a, m, float(self.steps[before, a, m])
        return None


def _same(a: Any, b: float) -> Any:
    """Whether ``a`` (a number or an array) equals ``b`` up to the sums' float noise."""
    return np.abs(a - b) <= 1e-9 * max(1.0, abs(b))


def _steps_down(seconds: NDArray[np.float64], step_s: float) -> NDArray[np.int64]:
    """Whole grid steps in ``seconds``, rounded down (at least 1 where the time is at
    least one step, whatever the division's float noise)."""
    steps = np.floor(np.asarray(seconds) / step_s).astype(np.int64)
    return np.where(np.asarray(seconds) >= step_s, np.maximum(steps, 1), steps)


def _steps_within(limit_s: float | NDArray[np.float64], step_s: float) -> NDArray[np.int64]:
    """The last grid step a walk may reach within ``limit_s`` (with the slack; a large
    number where there is no limit)."""
    limit = np.minimum(np.asarray(limit_s, dtype=float), 1e15)
    return np.floor(limit * (1.0 + THRESHOLD_SLACK) / step_s).astype(np.int64)
