"""The timed route LP alone: its proven bound, and how much of it is on walks that
are not routes.

Usage: python benchmarks/timed_bound.py --cells NAME,... --seeds 0
           [--deadline-slack 0.1-0.4] [--plan-s 6] [--ng 6]

For each scenario: OR-Tools' plan of ``--plan-s`` seconds (from SC-MDC-TA-strict's
plan and from its own first solution) in a context of a 600 s solve, then the timed
route LP's column generation (:func:`mdcopt.models.routes.time_bound.timed_rounds`,
both grids, within its share of the time left), with ng neighbourhoods of ``--ng``
tasks. Prints the plan, the proven bound, the LP's value when it stopped, its columns,
its time, and the LP weight in all and on walks that revisit a task
(``paper/exact.md``, section 4, the timed route bound).
"""

from __future__ import annotations

import argparse
import dataclasses
import time

import numpy as np
from deadline_gate import ortools_context
from exact import cells_of, label_of, seeds_of

from mdcopt.generator import generate
from mdcopt.models.classes import class_data, uav_classes
from mdcopt.models.routes import time_bound


def support_row(rounds: time_bound.TimedRounds, n: int) -> str:
    """The LP weight on the walks, and on those that revisit a task."""
    values = np.asarray(rounds.lp.h.getSolution().col_value)[n:]
    weight = repeated = 0.0
    for (_, walk), value in zip(rounds.given, values.tolist(), strict=True):
        weight += value
        repeated += value * (len(walk) > len(set(walk)))
    return f"weight {weight:.3f}, on walks that repeat a task {repeated:.3f}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", default="0-5 corners clustered m4")
    parser.add_argument("--seeds", default="0")
    parser.add_argument("--deadline-slack", default="0.1-0.4")
    parser.add_argument("--plan-s", type=float, default=6.0)
    parser.add_argument("--ng", type=int, default=time_bound.NG_SIZE)
    args = parser.parse_args()
    time_bound.NG_SIZE = args.ng
    for cell in cells_of(args.cells):
        for seed in seeds_of(args.seeds):
            config = dataclasses.replace(cell.config(50), deadline_slack=args.deadline_slack)
            instance = generate(seed, config)
            ctx = ortools_context(instance, "avg", args.plan_s, limit_s=600.0)
            classes = uav_classes(instance)
            datas = [class_data(instance, c) for c in classes]
            started = time.perf_counter()
            rounds = time_bound.timed_rounds(ctx, classes, datas)
            took_s = time.perf_counter() - started
            value = rounds.lp.h.getInfo().objective_function_value
            print(f"{label_of(cell)} s{seed} ng {args.ng}: plan {ctx.value_s:.4f}, bound "
                  f"{rounds.best:.4f}, LP {value:.4f}, {len(rounds.given)} columns, "
                  f"{took_s:.1f} s; {support_row(rounds, instance.n)}", flush=True)


if __name__ == "__main__":
    main()
