"""The paper numbers its problem (15), constraints (15a)-(15i): so does mdcopt."""

from __future__ import annotations

import re
from pathlib import Path

import pytest

from mdcopt.models.arcs.model import build_arc_model
from mdcopt.models.compact import build_compact_model

from .models.test_exact import tiny

ROOT = Path(__file__).parent.parent
OLD = re.compile(r"\((?:eq\. )?16[a-f]?\)|\(16[a-f]|_16[a-f]|eq\. ?16\b|problem \(?16\b")


def sources() -> list[Path]:
    files = [ROOT / "README.md", *sorted((ROOT / "paper").rglob("*.md")),
             *sorted((ROOT / "paper").rglob("*.py")), *sorted((ROOT / "mdcopt").rglob("*.py"))]
    return [f for f in files if f.is_file()]


@pytest.mark.parametrize("path", sources(), ids=lambda p: str(p.relative_to(ROOT)))
def test_no_reference_to_a_problem_16(path):
    hits = [line for line in path.read_text(encoding="utf-8").splitlines() if OLD.search(line)]
    assert not hits


def test_components_carry_the_papers_labels():
    instance = tiny(0)
    compact = build_compact_model(instance)
    for name in ("coverage_15a", "link_15b", "energy_15c", "deadline_15d",
                 "every_task_once_15ef"):
        assert getattr(compact, name).doc
    arcs, _ = build_arc_model(instance)
    for name in ("every_task_once_15ef", "energy_15c_fleet", "deadline_15d_cuts",
                 "energy_15c_cuts", "battery_15c_count_cuts"):
        assert getattr(arcs, name).doc
    names = {c.name for c in [*compact.component_objects(), *arcs.component_objects()]}
    assert not any("_16" in n for n in names)
