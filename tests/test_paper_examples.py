"""The teaching examples of paper/ run as part of the tests."""

import pytest

from paper.examples import add_a_constraint, solve_by_hand


def test_solve_by_hand(capsys):
    out = solve_by_hand.main()
    result = out["result"]
    assert result.status == "feasible"
    # The solver's objective and the evaluator's agree on the optimum.
    assert out["solver_objective"] == pytest.approx(result.avg_completion_s, rel=1e-6)
    assert "finishes at" in capsys.readouterr().out


def test_add_a_constraint():
    out = add_a_constraint.main()
    assert out["after"] >= out["before"] - 1e-9
    assert out["longest_route"] <= 3
    assert out["after"] > out["before"]  # the rule binds: one UAV had four tasks
    assert out["evaluated"] == pytest.approx(out["after"], rel=1e-6)
