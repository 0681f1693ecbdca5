"""Exported models, read back by HiGHS: the compact one to the exact optimum."""

from __future__ import annotations

import json
from pathlib import Path

import highspy
import pytest

from mdcopt import io
from mdcopt.cli import main
from mdcopt.errors import OptionError
from mdcopt.models.export import export_model

DATA = Path(__file__).parent.parent / "data"
GOLDEN = json.loads((DATA / "golden_optima.json").read_text())


def solve_file(path: Path) -> tuple[float, list[str], list[str]]:
    h = highspy.Highs()
    h.setOptionValue("output_flag", False)
    h.setOptionValue("mip_rel_gap", 0.0)
    h.setOptionValue("mip_abs_gap", 0.0)
    assert h.readModel(str(path)) == highspy.HighsStatus.kOk
    h.run()
    assert h.getModelStatus() == highspy.HighsModelStatus.kOptimal
    lp = h.getLp()
    return h.getInfo().objective_function_value, list(lp.col_names_), list(lp.row_names_)


@pytest.mark.parametrize("fmt", ["lp", "mps"])
@pytest.mark.parametrize("objective", ["avg", "makespan"])
def test_compact_export_reads_back_to_the_optimum(tmp_path, fmt, objective):
    instance = io.read_instance(DATA / "golden_2.json")
    path = tmp_path / f"compact.{fmt}"
    export_model(instance, "compact", objective, fmt, path)
    value, cols, rows = solve_file(path)
    assert value == pytest.approx(GOLDEN["golden_2"][objective], rel=1e-7)
    first_uav, first_task = instance.uavs[0].id, instance.tasks[0].id
    bracket = "(" if fmt == "lp" else "["
    assert f"y{bracket}{first_uav},{first_task}" + (")" if fmt == "lp" else "]") in cols
    assert any(r.startswith(f"every_task_once_15ef{bracket}") for r in rows)
    assert any(r.startswith("energy_15c") or r.startswith("deadline_15d") for r in rows)
    marker = "\\" if fmt == "lp" else "*"
    assert path.read_text().startswith(f"{marker} mdcopt export: instance")


@pytest.mark.parametrize("fmt", ["lp", "mps"])
def test_arc_root_export_is_a_relaxation_with_named_legs(tmp_path, fmt):
    instance = io.read_instance(DATA / "golden_1.json")
    path = tmp_path / f"arcs.{fmt}"
    comment = export_model(instance, "arcs", "avg", fmt, path)
    assert "relaxation" in comment and "connectivity cuts" in comment
    value, cols, rows = solve_file(path)
    assert value <= GOLDEN["golden_1"]["avg"] + 1e-7
    assert any(c.startswith("x") and ",depot," in c for c in cols)
    assert any(r.startswith("fleet_size") for r in rows)


def test_export_refuses_what_it_cannot_write(tmp_path):
    instance = io.read_instance(DATA / "tiny.json")
    with pytest.raises(OptionError):
        export_model(instance, "routes", "avg", "lp", tmp_path / "x.lp")
    with pytest.raises(OptionError):
        export_model(instance, "compact", "avg", "gms", tmp_path / "x.gms")


def test_export_command(tmp_path, capsys):
    out = tmp_path / "model.mps"
    assert main(["export", str(DATA / "tiny.json"), "--model", "compact", "-o", str(out)]) == 0
    assert "wrote" in capsys.readouterr().err
    assert out.read_text().startswith("* mdcopt export")
