"""Figures: route maps with labels, the exact solve's trace."""

from __future__ import annotations

from pathlib import Path

import matplotlib.pyplot as plt

from mdcopt import io
from mdcopt.generator import ScenarioConfig, generate
from mdcopt.heuristics.cd_mdc_ta import solve_cd_mdc_ta
from mdcopt.models.exact import solve_exact
from mdcopt.plotting import LABEL_MAX_TASKS, plot_routes, plot_trace

EXAMPLE = Path(__file__).parent.parent / "examples" / "demo.json"


def texts(ax) -> set[str]:
    return {t.get_text() for t in ax.texts}


def test_route_map_labels_tasks_depots_and_violations():
    instance = io.read_instance(EXAMPLE)
    result = solve_cd_mdc_ta(instance)  # breaks coverage at T4 (tests/test_tables.py)
    assert {v.constraint for v in result.violations} == {"coverage"}
    ax = plot_routes(instance, result)
    shown = texts(ax)
    assert {t.id for t in instance.tasks} <= shown and {u.id for u in instance.uavs} <= shown
    assert "coverage" in shown
    plt.close(ax.figure)
    bare = plot_routes(instance, result, labels=False)
    assert not bare.texts
    plt.close(bare.figure)


def test_many_tasks_keep_only_depot_and_violation_labels():
    instance = generate(0, ScenarioConfig(tasks=LABEL_MAX_TASKS + 1, uavs=2))
    ax = plot_routes(instance, solve_cd_mdc_ta(instance))
    assert not any(t.id in texts(ax) for t in instance.tasks)
    assert {"U1", "U2"} <= texts(ax)
    plt.close(ax.figure)


def test_trace_plot_draws_incumbent_and_bound():
    result = solve_exact(io.read_instance(EXAMPLE), "avg", time_limit_s=30)
    ax = plot_trace(result)
    labels = [line.get_label() for line in ax.get_lines()]
    assert labels == ["incumbent (best plan)", "proven bound"]
    plt.close(ax.figure)
