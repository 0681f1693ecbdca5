"""The readings study: planned with the paper cells, sharing their exact optimum, and
reported in its own section; rows of an older mdcopt are still read."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from mdcopt.cli import main
from mdcopt.experiments.families import CELLS, cell_seed
from mdcopt.experiments.readings import PAPER, READINGS, STUDY
from mdcopt.experiments.results import read_rows
from mdcopt.experiments.sweep import SweepConfig, plan_jobs, scenario_runs
from mdcopt.generator import generate
from mdcopt.registry import solve


@pytest.mark.parametrize("reading", READINGS, ids=lambda r: r.name)
def test_every_reading_runs_its_methods_on_its_scenario(reading):
    instance = generate(cell_seed(CELLS[0], 0), reading.config(CELLS[0].config(8)))
    for method in reading.methods:
        result = solve(instance, method, **reading.method_options(method))
        assert result.status in ("feasible", "violated", "incomplete")
    if reading.coverage_radius_m is not None:
        assert set(instance.coverage_m) == {reading.coverage_radius_m}


def test_a_cd_only_reading_names_the_sc_rows_it_is_compared_with():
    names = {r.name for r in READINGS}
    for r in READINGS:
        if "sc-mdc-ta" not in r.methods:
            assert r.sc_from in names


def test_readings_share_the_cell_scenario_unless_they_change_it():
    config = SweepConfig(seeds=1, methods=("sc-mdc-ta", "cd-mdc-ta", "exact"), gap_curve=False,
                         collection=False)
    runs = scenario_runs(config, CELLS[0])
    assert [m for m, r in runs[PAPER] if m == "exact"] == ["exact"]  # once per scenario
    assert {r for _, r in runs[PAPER]} == {PAPER} | {r.name for r in STUDY
                                                     if not r.changes_scenario}
    for r in STUDY:
        if r.changes_scenario:
            assert {m for m, _ in runs[r.name]} == set(r.methods)  # no exact of their own
    jobs = plan_jobs(config, [])
    assert len(jobs) == len(CELLS) * (1 + sum(r.changes_scenario for r in STUDY))
    assert all(j.runs[0][0] == "exact" for j in jobs if j.scenario == PAPER)
    no_readings = plan_jobs(SweepConfig(seeds=1, readings=False, gap_curve=False,
                                        collection=False), [])
    assert len(no_readings) == len(CELLS)


def test_reproduce_readings_reports_which_reading_gives_the_paper_numbers(tmp_path):
    out = tmp_path / "r"
    assert main(["reproduce", "--readings", "--out", str(out), "--seeds", "2", "--tasks", "6",
                 "--methods", "sc-mdc-ta,sc-mdc-ta-strict,cd-mdc-ta,exact",
                 "--time-limit", "5", "--workers", "2"]) == 0
    rows = read_rows(out / "results.csv")
    assert {r["family"] for r in rows} == {c.family for c in CELLS}  # no gap curve, no disc
    assert {r["reading"] for r in rows} == {r.name for r in READINGS}
    assert {r["reading"] for r in rows if r["method"] == "exact"} == {PAPER}
    assert all(r["mdcopt_version"] for r in rows)
    # The shared optimum scores the readings on the same scenario.
    slot = next(r for r in rows if r["reading"] == "slots-5" and r["method"] == "cd-mdc-ta")
    assert slot["gap_to_best_bound"] != ""
    summary = (out / "summary.md").read_text()
    assert "## Which reading gives the paper's numbers" in summary
    assert "| **the paper** | 19.7 | 24.2 |" in summary
    assert "| rounds-cd-task-first | " in summary
    assert (out / "figures" / "readings.png").exists()


def test_an_older_results_file_is_read_and_not_appended_to(tmp_path, capsys):
    old = Path(__file__).parents[1] / "data" / "legacy_results.csv"
    rows = read_rows(old)
    assert rows and {r["reading"] for r in rows} == {PAPER}
    assert {r["mdcopt_version"] for r in rows} == {""}
    out = tmp_path / "old"
    out.mkdir()
    shutil.copy(old, out / "results.csv")
    assert main(["report", str(out)]) == 0
    before = (out / "results.csv").read_bytes()
    assert main(["reproduce", "--out", str(out), "--resume", "--seeds", "1", "--tasks", "5",
                 "--no-report"]) == 2
    assert "older mdcopt" in capsys.readouterr().err
    assert (out / "results.csv").read_bytes() == before
