"""The shipped JSON Schemas against every golden file, example, result and broken file."""

from __future__ import annotations

import json
from pathlib import Path

import jsonschema
import pytest

from mdcopt import io
from mdcopt.cli import main
from mdcopt.schema import SCHEMAS, schema

DATA = Path(__file__).parent / "data"
ROOT = Path(__file__).parent.parent
INSTANCES = [*sorted(DATA.glob("golden_*.json")), DATA / "tiny.json",
             *sorted((DATA / "infeasible").glob("*.json")), ROOT / "examples" / "demo.json"]
INSTANCES = [p for p in INSTANCES if p.name != "golden_optima.json"]
# Broken files the schema can express (the rest need the parser: duplicate keys or ids,
# NaN, malformed JSON, unknown ids of a plan, ...).
SCHEMA_REJECTS = ["missing_transmission", "missing_tasks", "mistyped_speed",
                  "misspelled_field", "negative_speed", "negative_battery",
                  "negative_transmission", "no_uavs", "unknown_energy_model", "bool_as_number",
                  "tasks_not_list", "negative_coverage", "bad_gain_form", "not_an_object",
                  "huge_coordinate", "tiny_speed", "huge_transmission", "tiny_tip_speed",
                  "huge_power", "zero_speed", "plan_no_routes", "plan_not_list"]


def validator(name: str) -> jsonschema.Draft202012Validator:
    doc = schema(name)
    jsonschema.Draft202012Validator.check_schema(doc)
    return jsonschema.Draft202012Validator(doc)


@pytest.mark.parametrize("name", SCHEMAS)
def test_schemas_are_valid_draft_2020_12_and_printed(name, capsys):
    validator(name)
    assert main(["schema", name]) == 0
    assert json.loads(capsys.readouterr().out) == schema(name)


@pytest.mark.parametrize("path", INSTANCES, ids=lambda p: p.name)
def test_every_instance_we_ship_meets_the_schema(path):
    validator("instance").validate(json.loads(path.read_text()))
    # and what we write of it too
    validator("instance").validate(io.instance_to_dict(io.read_instance(path)))


@pytest.mark.parametrize("method", ["sc-mdc-ta", "cd-mdc-ta", "exact"])
def test_every_result_the_cli_writes_meets_the_schema(tmp_path, capsys, method):
    out = tmp_path / "result.json"
    assert main(["solve", str(ROOT / "examples" / "demo.json"), "--method", method,
                 "-o", str(out), "--json"]) == 0
    doc = json.loads(capsys.readouterr().out)
    validator("result").validate(doc)
    validator("result").validate(json.loads(out.read_text()))
    validator("plan").validate(doc)  # a result is a plan


@pytest.mark.parametrize("name", SCHEMA_REJECTS)
def test_broken_files_the_schema_can_express_are_rejected_by_it(name):
    doc = json.loads((DATA / "broken" / f"{name}.json").read_text())
    kind = "plan" if name.startswith("plan_") else "instance"
    assert not validator(kind).is_valid(doc)
