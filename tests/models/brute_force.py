"""Exhaustive search for tiny instances: the ground truth of the exact solver's tests.

Every route (each subset of tasks in every order) of every UAV is scored by the
evaluator; the best partition of the tasks over the UAVs is found by a DP over subsets.
"""

from __future__ import annotations

import itertools
import math

from mdcopt.evaluator import score_route
from mdcopt.instance import Instance


def best_routes(instance: Instance) -> list[dict[int, tuple[float, tuple[int, ...]]]]:
    """For each UAV: task set (bitmask) -> (completion time, order) of its best feasible route."""
    out = []
    for i in range(instance.m):
        best: dict[int, tuple[float, tuple[int, ...]]] = {0: (0.0, ())}
        for size in range(1, instance.n + 1):
            for subset in itertools.combinations(range(instance.n), size):
                mask = sum(1 << j for j in subset)
                for order in itertools.permutations(subset):
                    score = score_route(instance, i, list(order))
                    if score.violations:
                        continue
                    if mask not in best or score.completion_s < best[mask][0]:
                        best[mask] = (score.completion_s, order)
        out.append(best)
    return out


def brute_force(instance: Instance, objective: str) -> tuple[float, list[list[int]]] | None:
    """The optimum and a plan that attains it, or None if no plan serves every task."""
    routes = best_routes(instance)
    full = (1 << instance.n) - 1
    # value[S] after UAVs 0..i: best objective part for serving exactly S.
    value: dict[int, tuple[float, list[tuple[int, ...]]]] = {0: (0.0, [])}
    for i in range(instance.m):
        nxt: dict[int, tuple[float, list[tuple[int, ...]]]] = {}
        for done, (v, plan) in value.items():
            for mask, (cost, order) in routes[i].items():
                if mask & done:
                    continue
                key = done | mask
                total = v + cost if objective == "avg" else max(v, cost)
                if key not in nxt or total < nxt[key][0]:
                    nxt[key] = (total, [*plan, order])
        value = nxt
    if full not in value:
        return None
    v, plan = value[full]
    return (v / instance.m if objective == "avg" else v), [list(r) for r in plan]


def is_feasible_value(value: float | None) -> bool:
    """Helper for readable asserts."""
    return value is not None and math.isfinite(value)
