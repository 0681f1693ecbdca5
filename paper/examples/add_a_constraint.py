"""Teaching example 2: add a constraint of your own to the Pyomo model and re-solve.

Run: python paper/examples/add_a_constraint.py

The compact model is an ordinary Pyomo ``ConcreteModel``, so a new rule is one
component away. Here a maritime authority limits every UAV to at most three tasks per
sortie (say, for its storage); we add ``max_three_tasks[k]`` and re-solve (the unconstrained
optimum gives one UAV four tasks, so the rule binds). The optimum can
only get worse (or stay), and the evaluator confirms the new plan.

The modified model can go to any other solver as a file: ``export_model`` writes the
stock models (``mdcopt export``); for one of your own, Pyomo writes it, and with
``symbolic_solver_labels`` the names stay readable (``max_three_tasks(1)``). Here it is
written to ``max_three_tasks.lp`` in a temporary folder and read back by HiGHS.
"""

from __future__ import annotations

import pyomo.environ as pyo
from pyomo.contrib.appsi.solvers import Highs

from mdcopt.evaluator import evaluate
from mdcopt.models.compact import build_compact_model, read_plan
from mdcopt.plan import Plan

try:
    from paper.examples.solve_by_hand import six_tasks
except ImportError:  # run as a script from its folder
    from solve_by_hand import six_tasks  # type: ignore[no-redef]


def max_three_tasks_rule(model: pyo.ConcreteModel, k: int) -> pyo.Expression:
    """Our own rule: UAV k serves at most three tasks."""
    return sum(model.y[k, j] for j in model.J) <= 3


def solve(model: pyo.ConcreteModel) -> float:
    solver = Highs()
    solver.config.mip_gap = 0.0
    solver.solve(model)
    return float(pyo.value(model.objective))


def main() -> dict[str, float]:
    instance = six_tasks()
    model = build_compact_model(instance, "avg")
    before = solve(model)
    model.max_three_tasks = pyo.Constraint(model.K, rule=max_three_tasks_rule,
                                           doc="at most three tasks per UAV (our own rule)")
    after = solve(model)
    routes = read_plan(model)
    scored = evaluate(instance, Plan.from_indices(instance, routes))
    print(f"optimum before: {before:.3f} s; with at most three tasks per UAV: {after:.3f} s")
    print("routes:", scored.routes, "status:", scored.status)
    exported = export_and_resolve(model)
    print(f"exported to LP and solved by HiGHS from the file: {exported:.3f} s")
    return {"before": before, "after": after, "evaluated": float(scored.avg_completion_s or 0),
            "longest_route": float(max(len(r) for r in routes)), "exported": exported}


def export_and_resolve(model: pyo.ConcreteModel) -> float:
    """Write the model as an LP file with readable names; solve the file with HiGHS."""
    import tempfile
    from pathlib import Path

    import highspy

    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "max_three_tasks.lp"
        model.write(str(path), io_options={"symbolic_solver_labels": True})
        assert "max_three_tasks(1)" in path.read_text()
        h = highspy.Highs()
        h.setOptionValue("output_flag", False)
        h.setOptionValue("mip_rel_gap", 0.0)
        h.readModel(str(path))
        h.run()
        return float(h.getInfo().objective_function_value)


if __name__ == "__main__":
    main()
