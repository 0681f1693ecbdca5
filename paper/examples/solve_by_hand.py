"""Teaching example 1: a 6-task instance solved with the compact model, read by hand.

Run: python paper/examples/solve_by_hand.py

Two UAVs at the ends of a 1 km coast serve six tasks. We build the compact MILP
(`build_compact_model`), solve it with HiGHS through Pyomo, and read the solution the
way one reads any Pyomo model: which legs x[k, a, b] are 1, what the time variables
t[k, j] hold, and the objective. The evaluator then re-scores the plan: its numbers,
not the solver's, are the ones to report.

A lesson in the output: the model's t[k, j] are *not* the finish times. The rows
``time_first`` and ``time_chain`` only say t[k, b] >= t[k, a] + leg + transmission
when k flies a -> b (big-M rows, Miller-Tucker-Zemlin style); nothing pushes t down,
because the objective is written in the legs, not in t. Any value between the real
finish time and the deadline (or the big-M) satisfies the model, and the solver may
return any of them. The real times come from the route, which the evaluator follows.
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
    plan = Plan.from_indices(instance, read_plan(model))
    scored = evaluate(instance, plan)
    model_t: dict[str, float] = {}
    for k in model.K:
        legs = [(a, b) for (kk, a, b) in model.A if kk == k and model.x[kk, a, b].value > 0.5]
        print(f"UAV {instance.uavs[k - 1].id}: legs {legs}")
        for j in model.J:
            if model.y[k, j].value > 0.5:
                task = instance.tasks[j - 1].id
                model_t[task] = float(model.t[k, j].value)
                real = scored.schedule[task].finish_s
                print(f"  {task} finishes at t = {real:.2f} s (evaluator); the model's "
                      f"t[{k}, {j}] = {model_t[task]:.2f} s")
    print("The model's t are lower-bounded only (big-M rows), so they may exceed the real "
          "finish times; report the evaluator's.")
    print("evaluator:", scored.status, f"{scored.avg_completion_s:.3f} s", scored.routes)
    return {"solver_objective": pyo.value(model.objective), "result": scored,
            "model_t": model_t,
            "finish_s": {t: v.finish_s for t, v in scored.schedule.items()}}


if __name__ == "__main__":
    main()
