"""What the arc loop's time-flow trial would do, gate or not: its lift and its time.

Usage: python benchmarks/time_flow_trial.py --cells all|NAME,... --seeds 0-9
           [--objective avg|makespan] [--deadline-slack LO-HI] [--plan-s 6]

For each scenario: OR-Tools' plan of ``--plan-s`` seconds (from SC-MDC-TA-strict's plan
and from its own first solution), then the arc loop's root LP and the trial of the time
flows with the gate off (``TIME_FLOW_BINDING_SHARE`` below every plan); the root ends
there (no cap probes). Prints the root LP, the trial's time, the root after it, whether
the flows stay (their lift closes ``TIME_FLOW_GAP_SHARE`` of the root's gap to the
plan), the median finish share the gate looks at and whether the gate lets the trial
run.
"""

from __future__ import annotations

import argparse
import dataclasses
import time

from deadline_gate import ortools_context
from exact import cells_of, label_of, seeds_of

from mdcopt.generator import generate
from mdcopt.models.arcs import driver
from mdcopt.models.classes import deadlines_bind, median_finish_share

_TRIAL = driver.ArcLoop._try_time_flows


def trial_row(loop: driver.ArcLoop, without: float, root_s: float) -> str:
    """Run the trial on ``loop`` and describe it."""
    started = time.perf_counter()
    _TRIAL(loop, without, root_s)
    trial_s = time.perf_counter() - started
    done = (f"root LP {without:.3f} in {root_s:.1f} s; trial {trial_s:.2f} s, "
            f"root after {loop.root_bound:.3f}, kept {loop.time_flows}")
    routes = loop.ctx.routes
    if routes is None:
        return f"{done}; no plan (the gate lets the trial run)"
    datas, classes = loop.data.datas, loop.data.classes
    return (f"{done}; plan {loop.ctx.value_s:.3f}; median finish share "
            f"{median_finish_share(datas, classes, routes):.3f} "
            f"(gate {deadlines_bind(datas, classes, routes)})")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cells", default="all")
    parser.add_argument("--seeds", default="0-9")
    parser.add_argument("--objective", default="avg", choices=["avg", "makespan"])
    parser.add_argument("--deadline-slack", default=None)
    parser.add_argument("--plan-s", type=float, default=6.0)
    args = parser.parse_args()
    cells = cells_of(args.cells)
    driver.TIME_FLOW_BINDING_SHARE = -1.0  # the gate off: every scenario gets the trial
    rows: list[str] = []

    def record(loop: driver.ArcLoop, without: float, root_s: float) -> None:
        rows.append(trial_row(loop, without, root_s))

    driver.ArcLoop._try_time_flows = record  # type: ignore[method-assign]
    driver.probe_caps = lambda loop: 0  # the root ends after the trial
    for cell in cells:
        for seed in seeds_of(args.seeds):
            config = cell.config(50)
            if args.deadline_slack is not None:
                config = dataclasses.replace(config, deadline_slack=args.deadline_slack)
            instance = generate(seed, config)
            ctx = ortools_context(instance, args.objective, args.plan_s, limit_s=600.0)
            rows.clear()
            driver.ArcLoop(ctx).root()
            print(f"{label_of(cell)} s{seed}: {rows[0] if rows else 'no trial (root closed)'}",
                  flush=True)


if __name__ == "__main__":
    main()
