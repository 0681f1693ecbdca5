"""Teaching example 1: a 6-task instance solved with the compact model, read by hand.

Run: python paper/examples/solve_by_hand.py

Two UAVs at the ends of a 1 km coast serve six tasks. We build the compact MILP
(`build_compact_model`), solve it with HiGHS through Pyomo, and read the solution the
way one reads any Pyomo model: which legs x[k, a, b] are 1, what the finish times
t[k, j] are, and the objective. The evaluator then re-scores the plan: its number,
not the solver's, is the one to report.
"""

from __future__ import annotations

import pyomo.environ as pyo
from pyomo.contrib.appsi.solvers import Highs

from mdcopt.evaluator import evaluate
from mdcopt.instance import Instance, Task, Uav
from mdcopt.models.compact import build_compact_model, read_plan
from mdcopt.plan import Plan


def six_tasks() -> Instance:
    """Depots at (0, 0) and (1000, 0); six tasks; 20 m/s; coverage 700 m; a deadline."""
    uavs = (Uav("U1", 0.0, 0.0, speed_mps=20.0), Uav("U2", 1000.0, 0.0, speed_mps=20.0))
    tasks = (
        Task("T1", 150.0, 200.0, 4.0),
        Task("T2", 300.0, 50.0, 2.0, deadline_s=20.0),
        Task("T3", 450.0, 300.0, 5.0),
        Task("T4", 600.0, 250.0, 3.0),
        Task("T5", 800.0, 150.0, 1.0),
        Task("T6", 900.0, 400.0, 2.0),
    )
    return Instance("six-tasks", uavs, tasks, coverage_radius_m=700.0)


def main() -> dict[str, object]:
    instance = six_tasks()
    model = build_compact_model(instance, "avg")
    solver = Highs()
    solver.config.mip_gap = 0.0
    results = solver.solve(model)
    print("termination:", results.termination_condition)
    print(f"objective (mean completion time): {pyo.value(model.objective):.3f} s")
    for k in model.K:
        legs = [(a, b) for (kk, a, b) in model.A if kk == k and model.x[kk, a, b].value > 0.5]
        print(f"UAV {instance.uavs[k - 1].id}: legs {legs}")
        for j in model.J:
            if model.y[k, j].value > 0.5:
                print(f"  {instance.tasks[j - 1].id} finishes at t = {model.t[k, j].value:.2f} s")
    plan = Plan.from_indices(instance, read_plan(model))
    scored = evaluate(instance, plan)
    print("evaluator:", scored.status, f"{scored.avg_completion_s:.3f} s", scored.routes)
    return {"solver_objective": pyo.value(model.objective), "result": scored}


if __name__ == "__main__":
    main()
