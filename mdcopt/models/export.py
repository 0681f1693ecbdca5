"""Writing a model to an LP or MPS file, for any other solver to read.

The Pyomo model is loaded into HiGHS (no solve), its columns and rows are renamed
after the instance's ids (``x[U1,T3,T5]``, ``coverage_15a[U2,T7]``; in an LP file the
brackets become parentheses, which that format allows), and HiGHS writes the file in
the format its extension names. A comment line at the top says what the file holds.

* ``compact``: the whole compact model (:mod:`mdcopt.models.compact`); any MIP solver
  reading it finds the optimum ``mdcopt solve --exact --model compact`` finds.
* ``arcs``: the arc model's root (every task once, flow, fleet size, two-cycles, the
  fleet energy row) with the connectivity cuts its root LP separates; deadline, battery
  and subtour cuts are added lazily in a solve, so the file is a relaxation and its
  optimum a lower bound.
"""

from __future__ import annotations

import contextlib
import math
import re
import tempfile
from pathlib import Path
from typing import Any

import pyomo.environ as pyo
from pyomo.common.tee import capture_output

from mdcopt.errors import OptionError
from mdcopt.instance import Instance
from mdcopt.models.budget import TimeUp
from mdcopt.outputs import write_text_atomic
from mdcopt.result import Objective

FORMATS = ("lp", "mps")
EXPORT_MODELS = ("compact", "arcs")

# What each index position of a component stands for: a UAV (k, 1-based), a task
# (j, 1-based), a node of the UAV's route (0: its depot, else task j), a class (c),
# a class's node (0: its depot, else its local task b - 1), an instance task (0-based).
COMPACT_INDEX = {"x": "KNN", "y": "KJ", "t": "KJ", "every_task_once_15ef": "J",
                 "coverage_15a": "KJ", "link_15b": "KNN", "flow_out": "KJ", "flow_in": "KJ",
                 "depot_out": "K", "depot_in": "K", "time_first": "KJ", "time_chain": "KNN",
                 "deadline_15d": "KJ", "energy_15c": "K", "makespan_def": "K"}
ARC_INDEX = {"x": "Cnn", "every_task_once_15ef": "j", "flow": "Cn", "fleet_size": "C",
             "two_cycles": "jj", "energy_15c_fleet": "C", "makespan_def": "C"}


class _Namer:
    """Names of a model's variables and rows after the instance's ids."""

    def __init__(self, instance: Instance, kinds: dict[str, str],
                 classes: list[list[int]] | None = None, class_tasks: list[Any] | None = None):
        self.instance, self.kinds = instance, kinds
        self.classes, self.class_tasks = classes, class_tasks

    def _id(self, kind: str, value: int, context: int | None) -> str:
        inst = self.instance
        if kind == "K":
            return inst.uavs[value - 1].id
        if kind == "J":
            return inst.tasks[value - 1].id
        if kind == "N":
            return "depot" if value == 0 else inst.tasks[value - 1].id
        if kind == "j":
            return inst.tasks[value].id
        assert self.classes is not None and self.class_tasks is not None
        if kind == "C":
            return "+".join(inst.uavs[i].id for i in self.classes[value])
        # kind == "n": node of class ``context``
        assert context is not None
        return "depot" if value == 0 else inst.tasks[int(self.class_tasks[context][value - 1])].id

    def name(self, data: Any) -> str:
        component = data.parent_component().name
        index = data.index()
        if index is None:
            return component
        index = index if isinstance(index, tuple) else (index,)
        kinds = self.kinds.get(component)
        if kinds is None or len(kinds) != len(index):
            return f"{component}[{','.join(str(v) for v in index)}]"
        context = int(index[0]) if kinds[0] == "C" else None
        parts = [self._id(kind, int(v), context) for kind, v in zip(kinds, index, strict=True)]
        return f"{component}[{','.join(parts)}]"


def _sanitise(name: str, fmt: str) -> str:
    """A name the format takes: no spaces; in LP files parentheses for brackets and
    only the characters CPLEX's LP format allows."""
    name = re.sub(r"\s", "_", name)
    if fmt == "lp":
        name = name.replace("[", "(").replace("]", ")")
        name = re.sub(r"[^A-Za-z0-9!\"#$%&()/,.;?@_`'{}|~+-]", "_", name)
        if name[0].isdigit() or name[0] in ".":
            name = "_" + name
    return name


def write_model(model: pyo.ConcreteModel, namer: _Namer, path: Path, fmt: str,
                comment: str) -> None:
    """Load ``model`` into HiGHS, name its columns and rows, write ``path``."""
    from mdcopt.models.highs import exact_highs

    opt = exact_highs()
    opt.set_instance(model)
    highs = opt._solver_model
    seen: set[str] = set()

    def unique(name: str) -> str:
        base, k = name, 1
        while name in seen:  # sanitising may merge two names
            k += 1
            name = f"{base}_{k}"
        seen.add(name)
        return name

    for var in model.component_data_objects(pyo.Var, descend_into=True):
        col = opt._pyomo_var_to_solver_var_map.get(id(var))
        if col is not None:
            highs.passColName(int(col), unique(_sanitise(namer.name(var), fmt)))
    for con in model.component_data_objects(pyo.Constraint, active=True, descend_into=True):
        row = opt._pyomo_con_to_solver_con_map.get(con)
        if row is not None:
            highs.passRowName(int(row), unique(_sanitise(namer.name(con), fmt)))
    marker = "\\" if fmt == "lp" else "*"
    with tempfile.TemporaryDirectory() as folder:
        target = Path(folder) / f"model.{fmt}"  # HiGHS takes the format from the name
        with capture_output(capture_fd=True):  # HiGHS says "Writing the model to ..."
            highs.writeModel(str(target))
        body = target.read_text()
    lines = [f"{marker} {line}" for line in comment.splitlines()]
    write_text_atomic(path, "\n".join([*lines, body]))


def export_model(instance: Instance, model: str, objective: Objective, fmt: str,
                 path: str | Path, root_time_s: float = 60.0) -> str:
    """Write ``model`` of ``instance`` to ``path`` in ``fmt``; returns the comment line.

    Raises
    ------
    OptionError
        For an unknown model or format.
    """
    if model not in EXPORT_MODELS:
        raise OptionError(f"must be one of {', '.join(EXPORT_MODELS)}, got {model!r}", "model")
    if fmt not in FORMATS:
        raise OptionError(f"must be one of {', '.join(FORMATS)}, got {fmt!r}", "format")
    unit = "mean completion time over all UAVs, s" if objective == "avg" else "makespan, s"
    head = (f"mdcopt export: instance {instance.name!r}, model {model}, objective {objective}"
            f" ({unit}).")
    if model == "compact":
        from mdcopt.models.compact import build_compact_model

        pyomo_model = build_compact_model(instance, objective)
        namer = _Namer(instance, COMPACT_INDEX)
        comment = (f"{head}\nThe whole compact model (paper/formulation.md): its optimum is "
                   "the problem's.")
    else:
        pyomo_model, namer, cuts = _arc_root(instance, objective, root_time_s)
        comment = (f"{head}\nThe arc model's root with the {cuts} connectivity cuts its root "
                   "LP separates (subtour_cuts); deadline, battery and further subtour cuts are "
                   "added lazily by mdcopt's solve,\nso this model is a relaxation: its optimum "
                   "is a lower bound on the problem's (paper/exact.md, section 4).")
    write_model(pyomo_model, namer, Path(path), fmt, comment)
    return comment


def _arc_root(instance: Instance, objective: Objective, root_time_s: float
              ) -> tuple[pyo.ConcreteModel, _Namer, int]:
    """The arc model with the connectivity cuts of its root LP, variables binary."""
    from mdcopt.models.arcs.driver import ArcLoop
    from mdcopt.models.context import SolveContext

    ctx = SolveContext.create(instance, objective, root_time_s if root_time_s > 0 else math.inf)
    loop = ArcLoop(ctx)
    with contextlib.suppress(TimeUp):  # a root cut short still makes a valid relaxation
        loop.lp_with_cuts(1, instance.m)
    loop.set_relaxed(False)
    model = loop.model
    namer = _Namer(instance, ARC_INDEX, loop.data.classes, [d.tasks for d in loop.data.datas])
    return model, namer, loop.cuts


__all__ = ["EXPORT_MODELS", "FORMATS", "export_model"]
