"""Teaching example 3: why formulations matter — three models of the same problem.

Run: python paper/examples/compare_formulations.py

On generated paper scenarios with n = 6, 10 and 15 tasks (two UAVs), it prints for
each formulation its LP bound (the relaxation HiGHS starts from), the integer optimum
(or the best plan and bound when the time limit stops it) and the solve time:

* **compact, big-M**: ``build_compact_model`` as it is; the time rows
  t[b] >= t[a] + step - M (1 - x[a, b]) use one M, the longest conceivable route;
* **compact, MTZ with tight M**: the same model with each time row's M cut down to
  what the arc needs: the latest finish at a (its deadline) plus the step a -> b, the
  most the row can ever have to give way (t[b] may be 0 where b is not on the route);
  and a floor t[k, j] >= (direct flight + transmission) y[k, j]. The model is changed
  in place, as ``add_a_constraint.py`` does;
* **arc model with cuts**: :mod:`mdcopt.models.arcs`, no time variables at all; its LP
  bound is the root LP with the connectivity cuts it separates.

The lesson: all three have the same integer optimum, but the big-M relaxations are
far below it (the LP can set x to small fractions and pay little), while the arc
model's LP is close; a MIP solver's work grows with that gap.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import pyomo.environ as pyo
from pyomo.contrib.appsi.solvers import Highs

from mdcopt.generator import ScenarioConfig, generate
from mdcopt.instance import Instance
from mdcopt.models.compact import DEPOT, build_compact_model


@dataclass
class Row:
    """One formulation on one instance."""

    n: int
    formulation: str
    lp_bound_s: float
    best_s: float | None
    bound_s: float | None
    optimal: bool
    time_s: float


def tight_time_rows(model: pyo.ConcreteModel) -> None:
    """Replace ``time_chain``'s single big-M with one per arc (latest finish at a plus
    the step a -> b), and add the floor of each served task's finish time.

    Valid: with t the real finish times on k's route and 0 elsewhere, a row of an arc
    k does not fly asks t[b] >= t[a] + step - (latest_a + step) = t[a] - latest_a <= 0.
    """
    inst = model.instance
    earliest = {(k, j): _earliest(model, k, j) for k in model.K for j in model.J}

    def rule(m: pyo.ConcreteModel, k: int, a: int, b: int) -> pyo.Expression:
        if a == b or DEPOT in (a, b):
            return pyo.Constraint.Skip
        step = _leg_s(m, k, a, b) + inst.transmission_s[b - 1]
        latest_a = min(float(inst.deadline_s[a - 1]), float(pyo.value(m.big_m[k])))
        return m.t[k, b] >= m.t[k, a] + step - (latest_a + step) * (1 - m.x[k, a, b])

    model.time_chain.deactivate()
    model.time_chain_tight = pyo.Constraint(model.A, rule=rule,
                                            doc="finish times along the route, per-arc M, s")
    model.t_floor = pyo.Constraint(model.K, model.J, rule=lambda m, k, j:
                                   m.t[k, j] >= earliest[k, j] * m.y[k, j],
                                   doc="a served task finishes no earlier than flown straight")


def _leg_s(model: pyo.ConcreteModel, k: int, a: int, b: int) -> float:
    inst = model.instance
    xy = [inst.depot_xy[k - 1] if v == DEPOT else inst.task_xy[v - 1] for v in (a, b)]
    return float(math.dist(xy[0], xy[1]) / inst.speed_mps[k - 1])


def _earliest(model: pyo.ConcreteModel, k: int, j: int) -> float:
    return _leg_s(model, k, DEPOT, j) + float(model.instance.transmission_s[j - 1])


def lp_bound(model: pyo.ConcreteModel) -> float:
    """The LP relaxation's optimum (the model is left as it was)."""
    relaxed = model.clone()
    pyo.TransformationFactory("core.relax_integer_vars").apply_to(relaxed)
    opt = Highs()
    opt.solve(relaxed)
    return float(pyo.value(relaxed.objective))


def solve_compact_variant(instance: Instance, tight: bool, time_limit_s: float) -> Row:
    model = build_compact_model(instance, "avg")
    if tight:
        tight_time_rows(model)
    start = time.perf_counter()
    lp = lp_bound(model)
    opt = Highs()
    opt.config.mip_gap = 0.0
    opt.config.time_limit = time_limit_s
    opt.config.load_solution = False
    res = opt.solve(model)
    best = res.best_feasible_objective
    bound = res.best_objective_bound
    optimal = str(res.termination_condition).endswith("optimal")
    name = "compact, MTZ with tight M" if tight else "compact, big-M"
    return Row(instance.n, name, lp, best, bound, optimal, time.perf_counter() - start)


def solve_arc_variant(instance: Instance, time_limit_s: float) -> Row:
    from mdcopt.models.arcs.driver import ArcLoop
    from mdcopt.models.context import SolveContext
    from mdcopt.models.exact import solve_exact

    start = time.perf_counter()
    loop = ArcLoop(SolveContext.create(instance, "avg", time_limit_s))
    lp = loop.lp_with_cuts(1, instance.m)
    result = solve_exact(instance, "avg", time_limit_s=time_limit_s, model="arcs")
    return Row(instance.n, "arc model with cuts", float(lp or 0.0), result.objective_s,
               result.bound_s, result.status == "optimal", time.perf_counter() - start)


def main(sizes: tuple[int, ...] = (6, 10, 15), time_limit_s: float = 60.0) -> list[Row]:
    rows: list[Row] = []
    print(f"{'n':>3}  {'formulation':<26} {'LP bound':>9} {'optimum':>9} {'bound':>9} "
          f"{'proven':>6} {'time s':>7}")
    for n in sizes:
        instance = generate(3, ScenarioConfig(tasks=n, uavs=2), name=f"compare-n{n}")
        for row in (solve_compact_variant(instance, False, time_limit_s),
                    solve_compact_variant(instance, True, time_limit_s),
                    solve_arc_variant(instance, time_limit_s)):
            rows.append(row)
            best = "-" if row.best_s is None else f"{row.best_s:9.3f}"
            bound = "-" if row.bound_s is None else f"{row.bound_s:9.3f}"
            print(f"{n:>3}  {row.formulation:<26} {row.lp_bound_s:9.3f} {best:>9} {bound:>9} "
                  f"{'yes' if row.optimal else 'no':>6} {row.time_s:7.2f}")
    return rows


if __name__ == "__main__":
    main()
