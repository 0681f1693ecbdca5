"""The ng-route relaxation of a class's routes: pricing and completion bounds for
classes too large for the subset table."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from mdcopt.models.classes import ClassData, route_usable
from mdcopt.models.routes.labeling import Route, route_of
from mdcopt.tolerances import COMPARE_ATOL, REDUCED_COST_TOL

NG_SIZE = 8
"""Neighbourhood size of the ng-route relaxation (each task remembers its 7 nearest)."""

def memory_count(size: int, tasks: int) -> int:
    """Memories a task can have in an ng relaxation of neighbourhoods of ``size`` over
    ``tasks`` tasks: every subset of its neighbours, itself always in."""
    return 1 << (min(size, tasks) - 1)


class NgRelaxation:
    """ng-route relaxation of a class's routes, as a DP over (task, ng-memory) states.

    Each task j has a neighbourhood N_j (itself and its nearest tasks). A route may
    revisit a task unless the task is in its *memory*, which after arriving at b is
    ``{b} | (memory & N_b)``; elementary routes are ng-routes, so a minimum over
    ng-routes is a lower bound over elementary ones. Time and energy are left out
    (a further relaxation), and routes have at most k visits. ``price`` gives the most
    negative reduced costs (routes may repeat tasks or break limits: they serve the LP
    bound only); ``completion_bounds`` gives, for every state, a lower bound on the
    reduced cost of any elementary completion, which prunes the enumeration.

    A memory at b always holds b, so only the other neighbours are stored: bit i - 1
    of a memory index stands for ``hood[b, i]`` (i >= 1), and :attr:`alone` is {b}.
    """

    alone = 0
    """The index of the memory that holds its task alone (the memory of a first visit)."""

    def __init__(self, data: ClassData, size: int = NG_SIZE):
        k = data.size
        self.data = data
        self.g = g = min(size, k)
        self.memories = memory_count(size, k)
        dist = np.where(np.eye(k, dtype=bool), -1.0, data.leg_s)  # itself first
        self.hood = np.argsort(dist, axis=1, kind="stable")[:, :g]  # (k, g)
        pos = np.full((k, k), -1, dtype=np.int64)
        for j in range(k):
            pos[j, self.hood[j]] = np.arange(g)
        held = (np.arange(self.memories) << 1) | 1  # each memory's neighbours, itself in
        bits = (held[:, None] >> np.arange(g)[None, :]) & 1  # (memories, g)
        # to[i, b, mem] = memory index at b after i -> b from memory mem at i, or -1.
        self.to = np.full((k, k, self.memories), -1, dtype=np.int64)
        for i in range(k):
            for b in np.flatnonzero(data.leg_ok[i]).tolist():
                keep = pos[b, self.hood[i]]  # where i's neighbours sit in N_b (-1: absent)
                present = keep >= 0
                new = np.ones(self.memories, dtype=np.int64)  # bit 0: b itself
                if present.any():
                    new = new | (bits[:, present] << keep[present][None, :]).sum(axis=1)
                new = new >> 1  # b itself is not stored
                if pos[i, b] >= 0:  # b is in i's memory neighbourhood: barred if remembered
                    new = np.where(bits[:, pos[i, b]] == 1, -1, new)
                self.to[i, b] = new

    def leg_costs(self, duals: NDArray[np.float64], weight: float,
                  prices: NDArray[np.float64] | None = None
                  ) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """The reduced cost of each first leg, each leg a -> b (inf: not allowed) and
        each flight home: ``weight`` times its time, less the dual of the task it
        reaches (and less ``prices[a, b]``, node 0 the depot, where given:
        :meth:`mdcopt.models.routes.walk_lp.LegRows.prices`)."""
        data = self.data
        start = np.where(data.out_ok, weight * (data.out_s + data.tran_s) - duals, np.inf)
        arc = np.where(data.leg_ok, weight * (data.leg_s + data.tran_s[None, :])
                       - duals[None, :], np.inf)
        end = weight * data.back_s
        if prices is not None:
            start, arc, end = start - prices[0, 1:], arc - prices[1:, 1:], end - prices[1:, 0]
        return start, arc, end

    def _forward(self, duals: NDArray[np.float64], weight: float) -> list[np.ndarray]:
        start, arc, _ = self.leg_costs(duals, weight)
        k, full = self.data.size, self.memories
        layer = np.full((k, full), np.inf)
        layer[np.arange(k), self.alone] = start
        layers = [layer]
        # Flat target of (i, b, mem): b * memories + memory at b, -1 where the move is barred.
        flat_to = np.where(self.to >= 0, np.arange(k)[None, :, None] * full + self.to, -1)
        for _ in range(1, k):
            val = layer[:, None, :] + arc[:, :, None]  # (i, b, mem)
            ok = (flat_to >= 0) & np.isfinite(val)
            if not ok.any():
                break
            nxt = np.full(k * full, np.inf)
            np.minimum.at(nxt, flat_to[ok], val[ok])
            layer = nxt.reshape(k, full)
            layers.append(layer)
        return layers

    def price(self, cls: int, duals: NDArray[np.float64], mu: float, weight: float,
              threshold: float = -REDUCED_COST_TOL, limit: int = 40) -> list[tuple[float, Route]]:
        """The most negative ng-routes (at most ``limit``), reconstructed by backtracking."""
        start, arc, end = self.leg_costs(duals, weight)
        layers = self._forward(duals, weight)
        cands: list[tuple[float, int, int, int]] = []
        for depth, layer in enumerate(layers):
            rc = layer + end[:, None] - mu
            values = rc.ravel()
            flat = np.flatnonzero(values <= threshold)
            if flat.size > limit:
                flat = flat[np.argpartition(values[flat], limit)[:limit]]
            rows, cols = np.divmod(flat, rc.shape[1])
            for value, row, col in zip(values[flat].tolist(), rows.tolist(), cols.tolist(),
                                       strict=True):
                cands.append((value, depth, row, col))
        cands.sort()
        out: list[tuple[float, Route]] = []
        seen: set[tuple[int, ...]] = set()
        for rc_value, depth, b, mem in cands:
            local = self._backtrack(layers, arc, start, depth, b, mem)
            if local is None or tuple(local) in seen:
                continue
            seen.add(tuple(local))
            out.append((rc_value, route_of(self.data, cls, local,
                                           route_usable(self.data, local))))
            if len(out) >= limit:
                break
        return out

    def _backtrack(self, layers: list[np.ndarray], arc: np.ndarray, start: np.ndarray,
                   depth: int, b: int, mem: int) -> list[int] | None:
        route = [b]
        value = layers[depth][b, mem]
        while depth > 0:
            prev = layers[depth - 1]
            ii, mm = np.nonzero(self.to[:, b, :] == mem)  # states that move into (b, mem)
            cand = prev[ii, mm] + arc[ii, b]
            hit = np.flatnonzero(np.abs(cand - value) <= COMPARE_ATOL + 1e-12 * abs(value))
            if hit.size == 0:
                return None
            i, m_i = int(ii[hit[0]]), int(mm[hit[0]])
            route.append(i)
            b, mem, value, depth = i, m_i, prev[i, m_i], depth - 1
        if abs(start[b] - value) > COMPARE_ATOL + 1e-12 * abs(value) or mem != self.alone:
            return None
        return route[::-1]

    def completion_bounds(self, duals: NDArray[np.float64], mu: float,
                          weight: float) -> np.ndarray:
        """(k, memories): a lower bound on the reduced cost still to come from each
        state, return home and -mu included."""
        _, arc, end = self.leg_costs(duals, weight)
        k, full = self.data.size, self.memories
        bound = np.repeat((end - mu)[:, None], full, axis=1)
        rows = np.arange(k)[None, :, None]
        barred = self.to < 0
        safe_to = np.maximum(self.to, 0)
        for _ in range(1, k):
            # via[i, b, mem]: move i -> b from memory mem, then the best from (b, to[i, b, mem]).
            via = np.where(barred, np.inf, arc[:, :, None] + bound[rows, safe_to])
            best = np.minimum(bound, via.min(axis=1))
            if np.array_equal(best, bound):
                break
            bound = best
        return bound
