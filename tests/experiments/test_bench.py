"""mdcopt bench: any instance files, the same runner as reproduce, the profile, frames."""

from __future__ import annotations

import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from mdcopt import io
from mdcopt.cli import main
from mdcopt.experiments import read_results, results_frame
from mdcopt.experiments.bench_report import performance_profile
from mdcopt.experiments.results import BENCH, read_rows
from mdcopt.registry import solve

DATA = Path(__file__).parent.parent / "data"
ROOT = Path(__file__).parent.parent.parent


@pytest.fixture
def folder(tmp_path: Path) -> Path:
    """A JSON file, a .tsp, a .vrp, a broken file and an infeasible instance."""
    d = tmp_path / "instances"
    d.mkdir()
    shutil.copy(DATA / "golden_2.json", d / "golden_2.json")
    shutil.copy(DATA / "formats" / "square.tsp", d / "square.tsp")
    shutil.copy(DATA / "formats" / "tw.vrp", d / "tw.vrp")
    shutil.copy(DATA / "broken" / "negative_speed.json", d / "broken.json")
    shutil.copy(DATA / "infeasible" / "deadlines.json", d / "infeasible.json")
    (d / "notes.txt").write_text("not an instance")
    return d


def test_bench_over_a_folder(folder, tmp_path, capsys):
    out = tmp_path / "run"
    code = main(["bench", str(folder), "--out", str(out), "--methods", "cd-mdc-ta,exact",
                 "--time-limit", "10", "--workers", "1"])
    err = capsys.readouterr().err
    assert code == 1 and "2 runs ended in error" in err  # the broken file, both methods
    df = read_results(out)
    assert len(df) == 10 and set(df["method"]) == {"cd-mdc-ta", "exact"}
    by = {(Path(r.instance).name, r.method): r for r in df.itertuples()}
    assert by["golden_2.json", "exact"].status == "optimal"
    assert by["square.tsp", "exact"].objective_s == pytest.approx(14.0)
    assert by["tw.vrp", "exact"].status in ("optimal", "infeasible")
    assert by["infeasible.json", "exact"].status == "infeasible"
    broken = by["broken.json", "exact"]
    assert broken.status == "error" and "uavs[1].speed_mps" in broken.message
    assert by["golden_2.json", "exact"].gap_to_best_bound == pytest.approx(0.0, abs=1e-9)
    assert by["golden_2.json", "cd-mdc-ta"].mdcopt_version
    summary = (out / "summary.md").read_text()
    assert "performance profile" in summary.lower() and "| exact |" in summary
    assert (out / "figures" / "performance_profile.png").exists()
    assert (out / "figures" / "gap_ecdf.png").exists()
    # --resume with nothing left writes nothing; without it the run is refused.
    assert main(["bench", str(folder), "--out", str(out), "--methods", "cd-mdc-ta,exact",
                 "--resume", "--no-report"]) == 1
    assert len(read_results(out)) == 10
    assert main(["bench", str(folder), "--out", str(out), "--methods", "cd-mdc-ta"]) == 2


def test_bench_resumes_after_a_kill_with_every_pair_once(tmp_path):
    d = tmp_path / "many"
    d.mkdir()
    for k in range(6):
        shutil.copy(DATA / "golden_1.json", d / f"g{k}.json")
    out = tmp_path / "run"
    args = [sys.executable, "-m", "mdcopt", "bench", str(d), "--out", str(out), "--methods",
            "sc-mdc-ta,exact", "--time-limit", "20", "--workers", "1", "--no-report"]
    proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    path = out / "results.csv"
    deadline = time.time() + 90
    while time.time() < deadline and (not path.exists() or len(read_rows(path, BENCH)) < 2):
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGKILL)
    proc.wait()
    before = len(read_rows(path, BENCH))
    assert 2 <= before < 12
    assert subprocess.run([*args, "--resume"], capture_output=True).returncode == 0
    rows = read_rows(path, BENCH)
    keys = [BENCH.key_of(r) for r in rows]
    assert len(keys) == 12 == len(set(keys))


def test_performance_profile_matches_one_computed_by_hand():
    # Three instances, three methods. Objectives (None: no feasible plan):
    #   i1: a 10, b 12, c 20      best 10 -> ratios 1, 1.2, 2
    #   i2: a 30, b 15, c None    best 15 -> ratios 2, 1, inf
    #   i3: a 8,  b 8,  c 16      best 8  -> ratios 1, 1, 2
    table = {"i1": (10, 12, 20), "i2": (30, 15, None), "i3": (8, 8, 16)}
    rows = []
    for inst, values in table.items():
        for method, value in zip(("a", "b", "c"), values, strict=True):
            rows.append({"instance": inst, "method": method, "unserved": 0,
                         "objective_s": value if value is not None else np.nan,
                         "status": "feasible" if value is not None else "no_solution"})
    _taus, rho = performance_profile(pd.DataFrame(rows), taus=np.array([1.0, 1.2, 2.0, 3.0]))
    assert rho["a"].tolist() == pytest.approx([2 / 3, 2 / 3, 1.0, 1.0])
    assert rho["b"].tolist() == pytest.approx([2 / 3, 1.0, 1.0, 1.0])
    assert rho["c"].tolist() == pytest.approx([0.0, 0.0, 2 / 3, 2 / 3])


def test_results_frame_and_read_results_agree(tmp_path):
    instance = io.read_instance(DATA / "golden_1.json")
    results = [solve(instance, m) for m in ("sc-mdc-ta", "cd-mdc-ta")]
    frame = results_frame(results)
    assert list(frame["method"]) == ["sc-mdc-ta", "cd-mdc-ta"]
    assert frame["violations"].dtype == np.int64 and frame["objective_s"].dtype == np.float64
    assert frame["routes"][0] == results[0].routes
    row = results[0].to_row()
    assert row["objective_s"] == results[0].objective_s and isinstance(row["routes"], str)
    # A reproduce results.csv reads as a frame too (the committed run).
    committed = read_results(ROOT / "results")
    assert len(committed) > 0 and committed["seed"].dtype == np.int64
    assert isinstance(committed["routes"].iloc[0], dict)
