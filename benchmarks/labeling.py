"""The labeling's speed on the timed route enumerations of one solve.

Usage: python benchmarks/labeling.py [--cells NAME] [--seed S] [--deadline-slack LO-HI]
           [--time-limit S] [--repeats K]

Solves the scenario (default: 2 UAVs from the centre, seed 1, ``--deadline-slack
0.1-0.4``, 600 s) and keeps the inputs of each of its timed route enumerations
(:meth:`mdcopt.models.routes.cap_walks.CapWalks.enumerate`: the class with its barred
legs, the duals, the grid's completion bounds); then runs the labeling of each again,
alone, ``--repeats`` times, and prints its routes, labels, best time, labels per second
and a digest of the routes with their reduced costs (equal digests: the same routes).
Run it at two commits to compare the labeling's speed on the same enumerations.
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import time
from typing import Any

from exact import cells_of, label_of

from mdcopt.generator import generate
from mdcopt.models.exact import solve_exact
from mdcopt.models.routes.cap_walks import CapWalks
from mdcopt.models.routes.labeling import Labeling


def captured_enumerations(args: argparse.Namespace) -> list[dict[str, Any]]:
    """The inputs of the solve's timed route enumerations, in order."""
    kept: list[dict[str, Any]] = []
    enumerate_ = CapWalks.enumerate

    def keep(self: CapWalks, cls: int, query: Any, ahead: Any, through: Any, budget: Any,
             max_labels: int) -> Any:
        kept.append({"walks": self, "cls": cls, "query": query, "ahead": ahead,
                     "through": through, "max_labels": max_labels})
        return enumerate_(self, cls, query, ahead, through, budget, max_labels)

    cell = cells_of(args.cells)[0]
    config = dataclasses.replace(cell.config(50), deadline_slack=args.deadline_slack)
    CapWalks.enumerate = keep  # type: ignore[method-assign]
    try:
        result = solve_exact(generate(args.seed, config), "avg", time_limit_s=args.time_limit)
    finally:
        CapWalks.enumerate = enumerate_  # type: ignore[method-assign]
    print(f"# {label_of(cell)} s{args.seed} --deadline-slack {args.deadline_slack}: "
          f"{result.status}, {len(kept)} enumerations", flush=True)
    return kept


def relabel(case: dict[str, Any]) -> tuple[Labeling, list[Any], float]:
    """One run of the enumeration's labeling (:meth:`CapWalks.labeling`), no budget."""
    start = time.perf_counter()
    labels = case["walks"].labeling(case["cls"], case["query"], case["ahead"],
                                    case["through"], None, case["max_labels"])
    found = labels.run()
    return labels, found, time.perf_counter() - start


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", default="0-5 center random m2")
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--deadline-slack", default="0.1-0.4")
    parser.add_argument("--time-limit", type=float, default=600.0)
    parser.add_argument("--repeats", type=int, default=2)
    args = parser.parse_args()
    for i, case in enumerate(captured_enumerations(args), start=1):
        best_s = float("inf")
        for _ in range(max(1, args.repeats)):
            labels, found, seconds = relabel(case)
            best_s = min(best_s, seconds)
        count = len(labels.node)
        digest = hashlib.sha1(repr([(round(rc, 9), route.tasks)
                                    for rc, route in found]).encode()).hexdigest()[:12]
        print(f"enumeration {i}: {len(found)} routes, {count} labels, {best_s:.2f} s, "
              f"{count / best_s:,.0f} labels/s, routes {digest}", flush=True)


if __name__ == "__main__":
    main()
