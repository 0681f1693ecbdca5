"""Wall time and peak memory of SC-MDC-TA and CD-MDC-TA at scale.

Usage: python benchmarks/heuristics.py [--sizes 50x4,1000x20,...] [--seed S]

The instances are paper scenarios (random tasks, 0-5 s hover) with the area grown so
that the task density stays the paper's (50 tasks in 1.5 km x 1.5 km) and UAVs
spread along the coast edge. Targets (issue 3): n=10,000/m=100 under 2 s,
n=100,000/m=1,000 under 60 s, memory under 2 GiB. Each size runs in a fresh process
so that the peak RSS is that run's.
"""

from __future__ import annotations

import argparse
import json
import math
import resource
import subprocess
import sys
import time

SIZES = "50x4,1000x20,10000x100,100000x1000"


def one(n: int, m: int, method: str, seed: int) -> dict[str, float]:
    from mdcopt.generator import ScenarioConfig, generate
    from mdcopt.registry import solve

    area = 1500.0 * math.sqrt(n / 50.0)
    t0 = time.perf_counter()
    inst = generate(seed, ScenarioConfig(tasks=n, uavs=m, takeoff="edge", area_m=area,
                                         battery_j=None, deadline_slack="none",
                                         sinr_threshold_db=None))
    gen_s = time.perf_counter() - t0
    result = solve(inst, method)
    peak_mib = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return {"n": n, "m": m, "method": method, "generate_s": gen_s,
            "solve_s": result.runtime_s, "avg_s": result.avg_completion_s or 0.0,
            "unserved": len(result.unserved), "violations": len(result.violations),
            "peak_rss_mib": peak_mib}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", default=SIZES)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--methods", default="sc-mdc-ta,sc-mdc-ta-strict,cd-mdc-ta")
    parser.add_argument("--one", help=argparse.SUPPRESS)
    args = parser.parse_args()
    if args.one:
        n, m, method = args.one.split(":")
        print(json.dumps(one(int(n), int(m), method, args.seed)))
        return
    print(f"{'n':>7} {'m':>5} {'method':<17} {'solve_s':>8} {'gen_s':>7} {'avg_s':>9} "
          f"{'unserved':>8} {'viol':>5} {'peak_MiB':>8}")
    for size in args.sizes.split(","):
        n, m = (int(v) for v in size.split("x"))
        for method in args.methods.split(","):
            out = subprocess.run([sys.executable, __file__, "--seed", str(args.seed),
                                  "--one", f"{n}:{m}:{method}"],
                                 capture_output=True, text=True, check=True)
            r = json.loads(out.stdout)
            print(f"{n:>7} {m:>5} {method:<17} {r['solve_s']:>8.2f} {r['generate_s']:>7.2f} "
                  f"{r['avg_s']:>9.1f} {r['unserved']:>8} {r['violations']:>5} "
                  f"{r['peak_rss_mib']:>8.0f}", flush=True)


if __name__ == "__main__":
    main()
