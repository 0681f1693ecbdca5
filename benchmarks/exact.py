"""Benchmark of the exact solver: status, objective, bound, gap and wall time.

Usage: python benchmarks/exact.py [--only tsplib|paper] [--limit-20 S] [--limit-50 S]
           [--sizes 20,50] [--objective avg|makespan] [--seed S]
       python benchmarks/exact.py --cells all|paper|NAME,... --seeds 0-29 --time-limit 60
           [--objective avg|makespan] [--tasks N] [--uavs M] [--deadline-slack LO-HI]
           [--battery-margin X]

* TSPLIB eil51, berlin52, st70, eil76, kroA100 (``data/tsplib/*.tsp``, read through
  ``mdcopt.formats``: one UAV at node 1, speed 1 m/s, no transmission, so the
  objective is the tour length); the known optima under unrounded Euclidean distances
  are printed beside. Target: each proven optimal in under 10 s.
* The paper's scenarios with n = 20 and n = 50, m = 4: every cell of the Section IV
  families with m = 4 (hover none / 0-5 / 10-30 s from the corners; take-off centre /
  corners / edge; distribution random / uniform / clustered).
* ``--cells``: per cell over seeds, the proven count, median and maximum time and the
  worst gap (the nine distinct cells: the seven above and 2 and 3 UAVs from the centre;
  ``--tasks``, ``--uavs``, ``--deadline-slack``, ``--battery-margin`` change them all),
  after a line ``# options: ...`` with those options, for ``check_optima.py``.
"""

from __future__ import annotations

import argparse
import dataclasses
import statistics
import time
from pathlib import Path

from check_optima import add_scenario_options, options_line

from mdcopt.experiments.families import CELLS, Cell
from mdcopt.formats import read_instance_file
from mdcopt.generator import generate
from mdcopt.models.exact import solve_exact
from mdcopt.result import Result

TSPLIB = Path(__file__).parent / "data" / "tsplib"
KNOWN = {"eil51": 428.871756, "berlin52": 7544.365902, "st70": 677.109609,
         "eil76": 544.369053, "kroA100": 21285.443182}
# The families' cells with m = 4, each scenario once (the take-off family's corners cell
# is the hover family's 0-5 cell, and so on).
PAPER_CELLS = list({(c.hover, c.takeoff, c.distribution): c
                    for c in CELLS if c.uavs == 4}.values())
# ... and the UAV-number family's 2 and 3 UAVs from the centre: the nine distinct cells.
ALL_CELLS = PAPER_CELLS + [c for c in CELLS if c.uavs in (2, 3)]


def row(label: str, result: Result, wall_s: float, known: float | None = None) -> str:
    def f(v: float | None) -> str:
        return "-" if v is None else f"{v:.6f}"
    gap = "-" if result.gap is None else f"{100 * result.gap:.4f}%"
    objective = result.objective_s if result.feasible else None  # no plan: nothing to show
    extra = "" if known is None else f"  known {known:.6f}"
    return (f"{label:<34} {result.status:<11} obj {f(objective):>14} "
            f"bound {f(result.bound_s):>14} gap {gap:>9} wall {wall_s:7.2f}s{extra}")


def label_of(cell: Cell) -> str:
    return f"{cell.hover} {cell.takeoff} {cell.distribution} m{cell.uavs}"


def cells_of(text: str) -> list[Cell]:
    """The cells ``--cells`` names: ``all`` (the nine), ``paper`` (those with m = 4) or
    labels separated by commas."""
    if text in ("all", "paper"):
        return ALL_CELLS if text == "all" else PAPER_CELLS
    return [c for c in ALL_CELLS if label_of(c) in text.split(",")]


def seeds_of(text: str) -> list[int]:
    """Seeds of ``"0-29"``, ``"5"`` or a comma list of both, ``"0,4,10-12"``, in that order."""
    seeds: list[int] = []
    for part in text.split(","):
        lo, _, hi = part.partition("-")
        seeds.extend(range(int(lo), int(hi or lo) + 1))
    return seeds


def cell_config(cell: Cell, args: argparse.Namespace):
    config = cell.config(args.tasks)
    changes = {k: v for k, v in (("uavs", args.uavs), ("deadline_slack", args.deadline_slack),
                                 ("battery_margin", args.battery_margin)) if v is not None}
    return dataclasses.replace(config, **changes)


def run_cells(args: argparse.Namespace) -> None:
    chosen = cells_of(args.cells)
    seeds = seeds_of(args.seeds)
    # Read by check_optima.py, which compares runs of the same scenarios only.
    print(options_line(objective=args.objective, tasks=args.tasks, uavs=args.uavs,
                       deadline_slack=args.deadline_slack, battery_margin=args.battery_margin,
                       time_limit_s=args.time_limit))
    print(f"{'cell':<32} {'proven':>8} {'median s':>9} {'max s':>8} {'worst gap':>10}",
          flush=True)
    for cell in chosen:
        times, gaps, proven = [], [], 0
        for seed in seeds:
            inst = generate(seed, cell_config(cell, args))
            start = time.perf_counter()
            result = solve_exact(inst, args.objective, time_limit_s=args.time_limit)
            times.append(time.perf_counter() - start)
            proven += result.status == "optimal"
            gaps.append(result.gap if result.gap is not None else 1.0)
            if args.verbose:
                print("  " + row(f"{label_of(cell)} s{seed}", result, times[-1]), flush=True)
                print(f"    message: {result.message}", flush=True)
        print(f"{label_of(cell):<32} {proven:>4}/{len(seeds):<3} {statistics.median(times):9.1f} "
              f"{max(times):8.1f} {100 * max(gaps):9.3f}%", flush=True)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--only", choices=("tsplib", "paper"))
    parser.add_argument("--limit-20", type=float, default=60.0)
    parser.add_argument("--limit-50", type=float, default=600.0)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--sizes", default="20,50")
    parser.add_argument("--cells", help="all, paper, or cell labels as printed")
    parser.add_argument("--seeds", default="0-29")
    parser.add_argument("--time-limit", type=float, default=60.0)
    add_scenario_options(parser)
    parser.add_argument("--verbose", action="store_true",
                        help="a line per scenario, and its message")
    args = parser.parse_args()
    if args.cells:
        run_cells(args)
        return
    if args.only in (None, "tsplib"):
        for name, known in KNOWN.items():
            inst = read_instance_file(TSPLIB / f"{name}.tsp")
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
