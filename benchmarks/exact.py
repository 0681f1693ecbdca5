"""Benchmark of the exact solver: status, objective, bound, gap and wall time.

Usage: python benchmarks/exact.py [--only tsplib|paper] [--limit-20 S] [--limit-50 S]
                                  [--objective avg|makespan] [--seed S]

* TSPLIB eil51, berlin52, st70, eil76, kroA100 as single-UAV instances: depot = node 1,
  speed 1 m/s, no transmission time, so the objective is the tour length; the known
  optima under unrounded Euclidean distances are printed beside. Target: each proven
  optimal in under 10 s.
* The paper's scenarios with n = 20 and n = 50, m = 4: every cell of the Section IV
  families (hover none / 0-5 / 10-30 s from the corners; take-off center / corners /
  edge; distribution random / uniform / clustered; the paper's defaults elsewhere).
  Targets: n = 20 proven optimal in under 60 s; n = 50 proven optimal or a proven gap
  under 1 % within 10 minutes.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

from mdcopt.experiments.families import CELLS
from mdcopt.generator import generate
from mdcopt.instance import Instance, Task, Uav
from mdcopt.models.exact import solve_exact

TSPLIB = Path(__file__).parent / "data" / "tsplib"
KNOWN = {"eil51": 428.871756, "berlin52": 7544.365902, "st70": 677.109609,
         "eil76": 544.369053, "kroA100": 21285.443182}
# The families' cells with m = 4, each scenario once (the take-off family's corners cell
# is the hover family's 0-5 cell, and so on).
PAPER_CELLS = list({(c.hover, c.takeoff, c.distribution): c
                    for c in CELLS if c.uavs == 4}.values())


def tsplib_instance(name: str) -> Instance:
    """A TSPLIB file as a one-UAV instance (depot = node 1, 1 m/s, no hover)."""
    coords = np.loadtxt(TSPLIB / f"{name}.coords")
    depot = Uav("U1", float(coords[0, 1]), float(coords[0, 2]), speed_mps=1.0)
    tasks = tuple(Task(f"T{int(k)}", float(x), float(y), 0.0) for k, x, y in coords[1:])
    return Instance(name, (depot,), tasks)


def row(label: str, result, wall_s: float, known: float | None = None) -> str:
    def f(v):
        return "-" if v is None else f"{v:.6f}"
    gap = "-" if result.gap is None else f"{100 * result.gap:.4f}%"
    extra = "" if known is None else f"  known {known:.6f}"
    return (f"{label:<34} {result.status:<11} obj {f(result.objective_s):>14} "
            f"bound {f(result.bound_s):>14} gap {gap:>9} wall {wall_s:7.2f}s{extra}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("tsplib", "paper"))
    parser.add_argument("--limit-20", type=float, default=60.0)
    parser.add_argument("--limit-50", type=float, default=600.0)
    parser.add_argument("--objective", choices=("avg", "makespan"), default="avg")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sizes", default="20,50")
    args = parser.parse_args()
    if args.only in (None, "tsplib"):
        for name, known in KNOWN.items():
            inst = tsplib_instance(name)
            start = time.perf_counter()
            result = solve_exact(inst, args.objective, time_limit_s=60.0)
            print(row(f"tsplib {name}", result, time.perf_counter() - start, known), flush=True)
    if args.only in (None, "paper"):
        for n in (int(v) for v in args.sizes.split(",")):
            limit = args.limit_20 if n <= 20 else args.limit_50
            for cell in PAPER_CELLS:
                inst = generate(args.seed, cell.config(n))
                start = time.perf_counter()
                result = solve_exact(inst, args.objective, time_limit_s=limit)
                label = f"n{n} {cell.hover} {cell.takeoff} {cell.distribution}"
                print(row(label, result, time.perf_counter() - start), flush=True)


if __name__ == "__main__":
    main()
