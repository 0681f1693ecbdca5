"""Benchmark of the hover-point refinement (one SOCP per route, cvxpy + Clarabel).

Usage: python benchmarks/refine.py [--radius-m R]

Prints the wall time of ``mdcopt.hover.refine`` in all and per route, and the objective
before and after, for CD-MDC-TA's plans of generated scenarios with n = 50 (m = 4) and
n = 1,000 (m = 20). Target: 1,000 tasks on 20 UAVs refined in under 10 s.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from mdcopt.generator import ScenarioConfig, generate
from mdcopt.hover import refine
from mdcopt.plan import Plan
from mdcopt.registry import solve


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--radius-m", type=float, default=50.0)
    args = parser.parse_args()
    refine(*_case(8, 2, args.radius_m))  # import and warm cvxpy once
    for n, m in ((50, 4), (1000, 20)):
        inst, plan = _case(n, m, args.radius_m)
        start = time.perf_counter()
        result = refine(inst, plan)
        wall = time.perf_counter() - start
        routes = sum(1 for r in plan.routes.values() if r)
        base = _centre(inst, plan)
        print(f"n = {n:5d}, m = {m:3d}: {wall:6.2f} s in all, {wall / routes:6.3f} s per route "
              f"({routes} routes); avg completion {base:.2f} s -> {result.objective_s:.2f} s "
              f"({result.status})", flush=True)


def _case(n: int, m: int, radius: float):
    inst = dataclasses.replace(generate(0, ScenarioConfig(tasks=n, uavs=m, hover="0-5")),
                               collection_radius_m=radius)
    plan = Plan.from_routes(inst, solve(inst, "cd-mdc-ta").routes)
    return inst, plan


def _centre(inst, plan) -> float:
    from mdcopt.evaluator import evaluate

    return float(evaluate(inst, plan).objective_s or 0.0)


if __name__ == "__main__":
    main()
