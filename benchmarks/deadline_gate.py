"""The deadline gate (of the timed route bound and the arc model's time flows): the
median finish share of OR-Tools' plans per cell.

Usage: python benchmarks/deadline_gate.py [--seeds 0-29] [--deadline-slack 1-2]
           [--ortools-s 1.0]

For each of the nine n = 50 cells of ``benchmarks/exact.py``, OR-Tools' best plan
(``--ortools-s`` seconds from SC-MDC-TA-strict's plan and from its own first solution)
and :func:`mdcopt.models.classes.median_finish_share` of it; prints, per
cell, how many scenarios the gate (:data:`~mdcopt.models.classes.BINDING_SHARE`)
lets through and the least and largest median share.
"""

from __future__ import annotations

import argparse
import dataclasses

from exact import ALL_CELLS, label_of, seeds_of

from mdcopt.generator import generate
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeBudget
from mdcopt.models.classes import BINDING_SHARE, class_data, median_finish_share, uav_classes
from mdcopt.models.context import SolveContext
from mdcopt.models.routing import heuristic_start, ortools_searches
from mdcopt.result import Objective


def ortools_context(instance: Instance, objective: Objective, seconds: float,
                    limit_s: float = 60.0) -> SolveContext:
    """A solve context (limit ``limit_s``) holding the best of SC-MDC-TA-strict's plan
    and OR-Tools' searches of ``seconds`` from it and from their own first solution."""
    ctx = SolveContext.create(instance, objective, limit_s)
    start = heuristic_start(instance)
    ctx.offer(start, "SC-MDC-TA-strict")
    for name, routes in ortools_searches(instance, objective, TimeBudget(seconds), start):
        ctx.offer(routes, name)
    return ctx


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", default="0-29")
    parser.add_argument("--deadline-slack", default="1-2")
    parser.add_argument("--ortools-s", type=float, default=1.0)
    args = parser.parse_args()
    print(f"{'cell':<28} {'slack':>8} {'gate':>7} {'least':>6} {'largest':>7}  "
          f"(gate: median share > {BINDING_SHARE})", flush=True)
    for cell in ALL_CELLS:
        shares = []
        for seed in seeds_of(args.seeds):
            config = dataclasses.replace(cell.config(50), deadline_slack=args.deadline_slack)
            instance = generate(seed, config)
            ctx = ortools_context(instance, "avg", args.ortools_s)
            if ctx.routes is None:
                continue
            classes = uav_classes(instance)
            datas = [class_data(instance, c) for c in classes]
            shares.append(median_finish_share(datas, classes, ctx.routes))
        passed = sum(s > BINDING_SHARE for s in shares)
        print(f"{label_of(cell):<28} {args.deadline_slack:>8} {passed:>3}/{len(shares):<3} "
              f"{min(shares):6.3f} {max(shares):7.3f}", flush=True)


if __name__ == "__main__":
    main()
