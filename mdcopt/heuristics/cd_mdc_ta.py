"""CD-MDC-TA, the paper's benchmark (Section IV-A): closest-distance allocation.

Each idle UAV takes its closest unexecuted task, by the distance from where it is
now. UAVs idle at the same instant choose in the order of their index (ties between
equally close tasks go to the lower task index). The paper applies no quality
estimation to it, so it respects none of eq. (15)'s constraints by design: it serves
every task, and the evaluator reports each coverage, link, deadline and energy
constraint it breaks.
"""

from __future__ import annotations

from collections.abc import Sequence

from mdcopt.heuristics.simulation import Fleet, TaskPool, run_heuristic
from mdcopt.instance import Instance
from mdcopt.result import Objective, Result


def cd_policy(fleet: Fleet, pool: TaskPool, idle: Sequence[int], t: float) -> dict[int, int]:
    """Give each idle UAV, in index order, its closest unexecuted task."""
    chosen: dict[int, int] = {}
    for i in idle:
        if not pool.count:
            break
        ids, _ = next(pool.candidates(fleet.pos[i]))
        chosen[i] = int(ids[0])
        pool.remove(chosen[i])
    return chosen


def solve_cd_mdc_ta(instance: Instance, objective: Objective = "avg") -> Result:
    """Run CD-MDC-TA on ``instance``; the result is scored by the evaluator."""
    return run_heuristic(instance, cd_policy, "cd-mdc-ta", objective)
