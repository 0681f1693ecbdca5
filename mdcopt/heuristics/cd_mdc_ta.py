"""CD-MDC-TA, the paper's benchmark (Section IV-A): closest-distance allocation.

Each idle UAV takes its closest unexecuted task, by the distance from where it is
now. UAVs idle at the same instant choose in the order of their index (ties between
equally close tasks go to the lower task index). That is the ``uav-first`` reading of
"allocate the closest task to each currently idle UAV"; ``order="task-first"`` reads
it the other way round: the unexecuted tasks, in the order of their index, each go to
the closest idle UAV not yet given one (ties to the lower UAV index), until every idle
UAV has a task. With one idle UAV, task-first gives it the first unexecuted task,
wherever it is. The paper applies no quality
estimation to it, so it respects none of eq. (15)'s constraints by design: it serves
every task, and the evaluator reports each coverage, link, deadline and energy
constraint it breaks.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from mdcopt.errors import OptionError
from mdcopt.heuristics.simulation import Fleet, Policy, TaskPool, Timing, run_heuristic
from mdcopt.instance import Instance
from mdcopt.result import Objective, Result

ORDERS = ("uav-first", "task-first")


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


def cd_task_first_policy(fleet: Fleet, pool: TaskPool, idle: Sequence[int],
                         t: float) -> dict[int, int]:
    """Give each unexecuted task, in index order, to its closest idle UAV still free."""
    free = list(idle)
    chosen: dict[int, int] = {}
    for j in np.flatnonzero(pool.alive)[:len(free)]:
        d = np.hypot(*(fleet.pos[free] - fleet.instance.task_xy[j]).T)
        i = free.pop(int(np.argmin(d)))  # argmin: the first of equals, the lower index
        chosen[i] = int(j)
    for j in chosen.values():
        pool.remove(j)
    return chosen


def solve_cd_mdc_ta(instance: Instance, objective: Objective = "avg",
                    order: str = "uav-first", timing: str | Timing = "events") -> Result:
    """Run CD-MDC-TA on ``instance``; the result is scored by the evaluator.

    Parameters
    ----------
    instance
        The problem.
    objective
        How the plan is scored (the algorithm itself does not change).
    order
        ``"uav-first"`` (each idle UAV its closest task) or ``"task-first"`` (each
        task, in index order, to its closest idle UAV).
    timing
        When UAVs decide: ``"events"``, ``"slots:<seconds>"`` or ``"rounds"``
        (:class:`mdcopt.heuristics.simulation.Timing`).
    """
    policies: dict[str, Policy] = {"uav-first": cd_policy, "task-first": cd_task_first_policy}
    if order not in policies:
        raise OptionError(f"must be one of {', '.join(ORDERS)}, got {order!r}", "order")
    return run_heuristic(instance, policies[order], "cd-mdc-ta", objective, timing)
