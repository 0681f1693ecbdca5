"""The teaching examples of paper/ run as part of the tests."""

import pytest

from paper.examples import add_a_constraint, compare_formulations, solve_by_hand


def test_solve_by_hand(capsys):
    out = solve_by_hand.main()
    result = out["result"]
    assert result.status == "feasible"
    # The solver's objective and the evaluator's agree on the optimum.
    assert out["solver_objective"] == pytest.approx(result.avg_completion_s, rel=1e-6)
    printed = capsys.readouterr().out
    # The printed finish times are the evaluator's, and the model's t never undercut them.
    for task, finish in out["finish_s"].items():
        assert f"{task} finishes at t = {finish:.2f} s (evaluator)" in printed
        assert out["model_t"][task] >= finish - 1e-6


def test_add_a_constraint():
    out = add_a_constraint.main()
    assert out["after"] >= out["before"] - 1e-9
    assert out["longest_route"] <= 3
    assert out["after"] > out["before"]  # the rule binds: one UAV had four tasks
    assert out["evaluated"] == pytest.approx(out["after"], rel=1e-6)
    assert out["exported"] == pytest.approx(out["after"], rel=1e-6)


def test_compare_formulations_shows_the_strong_bound():
    rows = compare_formulations.main(sizes=(6, 10), time_limit_s=20.0)
    by = {(r.n, r.formulation): r for r in rows}
    for n in (6, 10):
        arcs = by[n, "arc model with cuts"]
        big_m = by[n, "compact, big-M"]
        tight = by[n, "compact, MTZ with tight M"]
        assert arcs.optimal and big_m.optimal and tight.optimal
        # Same optimum, three relaxations: each at most the optimum, the arc model's
        # far above the big-M ones.
        assert big_m.best_s == pytest.approx(arcs.best_s, rel=1e-6)
        assert tight.best_s == pytest.approx(arcs.best_s, rel=1e-6)
        for row in (arcs, big_m, tight):
            assert row.lp_bound_s <= arcs.best_s + 1e-6
        assert tight.lp_bound_s >= big_m.lp_bound_s - 1e-6
        assert arcs.lp_bound_s > big_m.lp_bound_s + 0.1 * (arcs.best_s - big_m.lp_bound_s)
