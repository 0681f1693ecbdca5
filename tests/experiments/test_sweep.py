"""The sweep: resumable after a kill, same rows on a Dask cluster, report from the CSV."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from collections import Counter

import pytest

from mdcopt.cli import main
from mdcopt.experiments.families import CELLS
from mdcopt.experiments.report import mean_ci
from mdcopt.experiments.results import ResultsWriter, key_of, read_rows, repair
from mdcopt.experiments.sweep import SweepConfig, plan_jobs

SMALL = ["--tasks", "6", "--methods", "sc-mdc-ta,cd-mdc-ta,exact", "--time-limit", "5",
         "--no-gap-curve", "--no-collection", "--no-readings", "--workers", "2"]


def test_killed_sweep_resumes_with_every_run_exactly_once(tmp_path):
    out = tmp_path / "sweep"
    csv = out / "results.csv"
    cmd = [sys.executable, "-m", "mdcopt", "reproduce", "--out", str(out), "--seeds", "2",
           "--no-report", *SMALL]
    proc = subprocess.Popen(cmd, start_new_session=True, stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while time.monotonic() < deadline and proc.poll() is None:
        if csv.exists() and csv.read_text().count("\n") >= 12:
            break
        time.sleep(0.05)
    assert proc.poll() is None, "the sweep ended before it could be killed"
    os.killpg(proc.pid, signal.SIGKILL)  # the main process and its workers
    proc.wait()
    before = read_rows(csv)
    assert 0 < len(before) < 72
    assert main(["reproduce", "--out", str(out), "--seeds", "2", "--resume", "--no-report",
                 *SMALL]) == 0
    rows = read_rows(csv)
    counts = Counter(key_of(r) for r in rows)
    assert len(counts) == 12 * 2 * 3
    assert set(counts.values()) == {1}
    assert {key_of(r) for r in before} <= set(counts)


def test_existing_results_need_resume(tmp_path, capsys):
    out = tmp_path / "s"
    args = ["--seeds", "1", "--no-report", "--methods", "cd-mdc-ta", "--tasks", "4",
            "--no-gap-curve", "--no-collection", "--no-readings", "--workers", "1"]
    assert main(["reproduce", "--out", str(out), *args]) == 0
    assert main(["reproduce", "--out", str(out), *args]) == 2
    assert "--resume" in capsys.readouterr().err


def test_dask_local_gives_the_same_rows(tmp_path):
    args = ["--seeds", "1", "--tasks", "5", "--methods", "sc-mdc-ta,cd-mdc-ta",
            "--no-gap-curve", "--no-collection", "--no-readings", "--workers", "2",
            "--no-report"]
    assert main(["reproduce", "--out", str(tmp_path / "pool"), *args]) == 0
    assert main(["reproduce", "--out", str(tmp_path / "dask"), "--dask", "local", *args]) == 0

    def table(name: str) -> dict:
        return {key_of(r): (r["objective_s"], r["energy_j"], r["routes"])
                for r in read_rows(tmp_path / name / "results.csv")}

    pool, dask = table("pool"), table("dask")
    assert len(pool) == 24 and pool == dask  # same seed, same results, any executor


def test_report_rebuilds_everything_from_the_csv(tmp_path):
    out = tmp_path / "r"
    assert main(["reproduce", "--out", str(out), "--seeds", "2", "--tasks", "6", "--methods",
                 "sc-mdc-ta,cd-mdc-ta,exact", "--time-limit", "5", "--workers", "2",
                 "--no-collection", "--no-readings", "--no-report"]) == 0
    assert main(["report", str(out)]) == 0
    summary = (out / "summary.md").read_text()
    assert "| hover | 0-5 | 24.2 |" in summary and "| uavs | 3 | -4.6 |" in summary
    assert "exact optimal" in summary
    figures = {p.name for p in (out / "figures").glob("*.png")}
    assert {"hover_means.png", "uavs_boxplots.png", "gap_vs_n.png",
            "routes_takeoff_edge.png"} <= figures
    assert len([f for f in figures if f.startswith("routes_")]) == len(CELLS)


def test_plan_jobs_skips_what_is_done():
    config = SweepConfig(seeds=1, methods=("sc-mdc-ta", "exact"), gap_curve=False)
    done = [{"family": "hover", "cell": "none", "seed": "0", "method": "exact",
             "bound_s": "12.5", "reading": "paper"}]
    jobs = plan_jobs(config, done)
    first = next(j for j in jobs if (j.cell.family, j.cell.cell) == ("hover", "none"))
    assert first.methods == ("sc-mdc-ta",) and first.known_bound_s == 12.5
    other = next(j for j in jobs if (j.cell.family, j.cell.cell) == ("uavs", "2"))
    assert other.methods == ("exact", "sc-mdc-ta")  # the exact solver first


def test_torn_last_line_is_dropped_and_cut(tmp_path):
    path = tmp_path / "results.csv"
    writer = ResultsWriter(path)
    writer.write({"family": "hover", "cell": "none", "seed": 0, "n": 5, "m": 4,
                  "method": "cd-mdc-ta", "objective_s": 1.0, "status": "feasible",
                  "violations": 0, "unserved": 0, "runtime_s": 0.1, "reading": "paper",
                  "routes": "{}"})
    writer.close()
    with path.open("a") as f:
        f.write("hover,none,1,5,4,cd-mdc")  # a run killed while writing
    assert len(read_rows(path)) == 1
    repair(path)
    assert path.read_text().endswith("\n") and len(read_rows(path)) == 1


def test_mean_ci():
    import pandas as pd

    mean, half, count = mean_ci(pd.Series([1.0, 2.0, 3.0]))
    # t(0.975, 2) = 4.3027; sd = 1; half width = 4.3027 / sqrt(3)
    assert (mean, count) == (2.0, 3)
    assert half == pytest.approx(4.302653 / 3 ** 0.5, rel=1e-5)


def _crash(instance, objective="avg"):
    raise RuntimeError("solver crashed")


def test_a_failing_method_becomes_an_error_row(monkeypatch):
    from mdcopt import registry
    from mdcopt.experiments.sweep import Job, run_job

    monkeypatch.setitem(registry.METHODS, "broken", registry.Method(
        "broken", "always fails", "tests.experiments.test_sweep:_crash"))
    runs = (("broken", "paper"), ("cd-mdc-ta", "paper"))
    rows = {r["method"]: r for r in run_job(Job(CELLS[0], 0, runs, 5, 5.0, 1.0))}
    assert rows["broken"]["status"] == "error"
    assert rows["cd-mdc-ta"]["status"] in ("feasible", "violated")


def test_collection_family_shares_scenarios_and_reports_the_shortening(tmp_path):
    from mdcopt.experiments.families import COLLECTION, cell_seed

    assert len({cell_seed(c, 3) for c in COLLECTION}) == 1
    assert [c.config(50).collection_radius_m for c in COLLECTION] == [0.0, 25.0, 50.0, 100.0]
    out = tmp_path / "c"
    assert main(["reproduce", "--out", str(out), "--seeds", "1", "--tasks", "5", "--methods",
                 "cd-mdc-ta,exact", "--time-limit", "2", "--no-gap-curve",
                 "--workers", "2"]) == 0
    rows = [r for r in read_rows(out / "results.csv") if r["family"] == "collection"]
    assert {r["cell"] for r in rows} == {"0", "25", "50", "100"}
    exact = {r["cell"]: float(r["objective_s"]) for r in rows if r["method"] == "exact"}
    # A larger radius can only shorten the optimum (the solver's plans, up to its gap).
    assert exact["100"] <= exact["0"] + 1e-6 and exact["50"] <= exact["0"] + 1e-6
    summary = (out / "summary.md").read_text()
    assert "Hover points within a collection radius" in summary
    assert (out / "figures" / "routes_collection_50.png").exists()
