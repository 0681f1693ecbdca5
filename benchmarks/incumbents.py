"""Benchmark of the exact solver's incumbent plans: which split of its plan share finds
the best plan.

Usage: python benchmarks/incumbents.py --cells all|NAME,... --seeds 0-2 [--share-s 10]
           [--objective avg|makespan] [--deadline-slack LO-HI] [--tasks N]

For each scenario, each split's plan (the evaluator's mean or makespan, s) within
``--share-s`` seconds, and its % above the best of the splits:

* ``ortools``: OR-Tools alone, half of the time from SC-MDC-TA-strict's plan, half from
  its own first solution (``mdcopt.models.routing.ortools_searches``);
* ``half``: for ``avg``, PyVRP from SC-MDC-TA-strict's plan for half of the time, then
  OR-Tools as above for the other half; for ``makespan``, OR-Tools as above for half
  of the time, then PyVRP's descending caps from the better plan
  (``mdcopt.models.pyvrp_search.pyvrp_makespan_routes``);
* ``pyvrp``: PyVRP alone (for ``makespan`` its descending caps), from
  SC-MDC-TA-strict's plan.

``solve_exact`` runs OR-Tools for ``incumbent_budget_s`` (6 s at n = 50 with a 60 s
limit, 10 s from 100 s on), then PyVRP for ``pyvrp_budget_s`` (none at 60 s, 10 s from
200 s on): the better of ``ortools`` and ``pyvrp`` at 10 s is its plan at 600 s,
but for the count of solutions at which the solver's searches also stop (``counted``;
the splits here are timed). For ``makespan`` it runs the ``half`` split of
``incumbent_budget_s(n, limit, "makespan")`` (60 s at n = 50 from 600 s on).
SC-MDC-TA-strict's own time (about 1.5 s at n = 50) is outside the share, as in the
solver.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from collections.abc import Callable

from exact import cells_of, label_of, seeds_of

from mdcopt.evaluator import evaluate
from mdcopt.generator import generate
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeBudget
from mdcopt.models.pyvrp_search import pyvrp_makespan_routes, pyvrp_routes
from mdcopt.models.routing import heuristic_start, ortools_searches
from mdcopt.plan import Plan
from mdcopt.result import Objective

Plans = list[list[list[int]] | None]
Split = Callable[[Instance, TimeBudget, "list[list[int]] | None"], Plans]


def _ortools(objective: Objective) -> Split:
    def split(instance: Instance, budget: TimeBudget, start: list[list[int]] | None) -> Plans:
        return [routes for _, routes in ortools_searches(instance, objective, budget, start)]
    return split


def _half_avg(instance: Instance, budget: TimeBudget, start: list[list[int]] | None) -> Plans:
    first = pyvrp_routes(instance, budget.share(budget.left_s() / 2), start)
    return [first, *_ortools("avg")(instance, budget, start)]


def _half_makespan(instance: Instance, budget: TimeBudget, start: list[list[int]] | None
                   ) -> Plans:
    plans = _ortools("makespan")(instance, budget.share(budget.left_s() / 2), start)
    best = min([start, *plans], key=lambda routes: best_value(instance, [routes], "makespan"))
    return [*plans, pyvrp_makespan_routes(instance, budget, best)]


def _pyvrp(instance: Instance, budget: TimeBudget, start: list[list[int]] | None) -> Plans:
    return [pyvrp_routes(instance, budget, start)]


def _pyvrp_makespan(instance: Instance, budget: TimeBudget, start: list[list[int]] | None
                    ) -> Plans:
    return [pyvrp_makespan_routes(instance, budget, start)]


SPLITS: dict[Objective, dict[str, Split]] = {
    "avg": {"ortools": _ortools("avg"), "half": _half_avg, "pyvrp": _pyvrp},
    "makespan": {"ortools": _ortools("makespan"), "half": _half_makespan,
                 "pyvrp": _pyvrp_makespan}}


def best_value(instance: Instance, plans: Plans, objective: Objective = "avg") -> float:
    """The best feasible plan's objective by the evaluator (inf: none serves every task)."""
    values = [math.inf]
    for routes in plans:
        if routes is None:
            continue
        scored = evaluate(instance, Plan.from_indices(instance, routes), objective=objective)
        if scored.feasible and not scored.unserved and scored.objective_s is not None:
            values.append(scored.objective_s)
    return min(values)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", default="all")
    parser.add_argument("--seeds", default="0-2")
    parser.add_argument("--share-s", type=float, default=10.0)
    parser.add_argument("--objective", choices=("avg", "makespan"), default="avg")
    parser.add_argument("--deadline-slack", default=None)
    parser.add_argument("--tasks", type=int, default=50)
    args = parser.parse_args()
    cells = cells_of(args.cells)
    splits = SPLITS[args.objective]
    print(f"{'scenario':<34}" + "".join(f"{name:>22}" for name in splits))
    above: dict[str, list[float]] = {name: [] for name in splits}
    for cell in cells:
        config = cell.config(args.tasks)
        if args.deadline_slack is not None:
            config = dataclasses.replace(config, deadline_slack=args.deadline_slack)
        for seed in seeds_of(args.seeds):
            instance = generate(seed, config)
            start = heuristic_start(instance)
            values = {name: best_value(instance, split(instance, TimeBudget(args.share_s), start),
                                       args.objective)
                      for name, split in splits.items()}
            best = min(values.values())
            cells_text = ""
            for name, value in values.items():
                pct = 100 * (value - best) / best if math.isfinite(value) else math.inf
                above[name].append(pct)
                cells_text += f"{value:>13.6f} {pct:6.3f}%"
            print(f"{label_of(cell) + f' s{seed}':<34}{cells_text}", flush=True)
    print(f"{'mean % above the best':<34}" + "".join(
        f"{sum(v) / len(v):>21.3f}%" for v in above.values()))


if __name__ == "__main__":
    main()
