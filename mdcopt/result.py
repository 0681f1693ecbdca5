"""The one result type that the evaluator builds and every solver returns."""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from typing import Any, Literal

Objective = Literal["avg", "makespan"]
OBJECTIVES: tuple[Objective, ...] = ("avg", "makespan")

Status = Literal[
    "optimal", "feasible", "violated", "incomplete", "infeasible", "no_solution", "error"
]
STATUSES: tuple[Status, ...] = ("optimal", "feasible", "violated", "incomplete", "infeasible",
                                "no_solution", "error")
"""Result statuses.

``optimal``: proven (bound equals objective within 1e-9 relative). ``feasible``: a plan
that breaks no constraint and serves every task (or drop is allowed), not proven
optimal. ``violated``: the plan breaks a constraint (listed in ``violations``).
``incomplete``: no violation, but tasks are unserved and dropping was not allowed.
``infeasible``: the instance is proven to have no feasible plan. ``no_solution``: a
time limit stopped a solver before it found a plan. ``error``: the solver failed (or an
exact search ended before its limit with neither a plan nor a proof).
"""

CONSTRAINT_KINDS = ("coverage", "link", "deadline", "energy", "duplicate", "collection")


def _finite_or_none(value: float | None) -> float | None:
    if value is None or not math.isfinite(value):
        return None
    return float(value)


UNITS = {"coverage": "m", "link": "m", "deadline": "s", "energy": "J", "duplicate": None,
         "collection": "m"}
"""The unit of each constraint's ``amount``."""


@dataclass(frozen=True)
class Violation:
    """One broken constraint: ``constraint`` on ``uav`` (and ``task``, where one), by
    ``amount`` in :data:`UNITS` (metres beyond the radius, seconds past the deadline,
    joules over the battery; None for a duplicate, or where the limit is impossible)."""

    uav: str | None
    task: str | None
    constraint: str
    amount: float | None = None

    @property
    def unit(self) -> str | None:
        """The unit of ``amount``."""
        return UNITS.get(self.constraint)

    def to_dict(self) -> dict[str, str | float | None]:
        """JSON form."""
        return {"uav": self.uav, "task": self.task, "constraint": self.constraint,
                "amount": _finite_or_none(self.amount), "unit": self.unit}


@dataclass(frozen=True)
class Visit:
    """When a task is served: by ``uav``, from ``arrival_s`` to ``finish_s``."""

    uav: str
    arrival_s: float
    finish_s: float

    def to_dict(self) -> dict[str, str | float]:
        """JSON form."""
        return {"uav": self.uav, "arrival_s": self.arrival_s, "finish_s": self.finish_s}


@dataclass(frozen=True)
class Result:
    """A scored plan, as in the result document of the README.

    Every number here is computed by :func:`mdcopt.evaluator.evaluate`; solvers add
    only ``method``, ``status``, ``bound_s`` and ``runtime_s`` (and ``message``).
    """

    instance: str
    method: str
    objective: Objective
    status: Status
    objective_s: float | None
    avg_completion_s: float | None
    makespan_s: float | None
    total_energy_j: float | None
    bound_s: float | None
    gap: float | None
    routes: dict[str, list[str]]
    completion_s: dict[str, float]
    energy_j: dict[str, float]
    flight_m: dict[str, float]
    unserved: list[str]
    violations: list[Violation]
    runtime_s: float
    allow_drop: bool = False
    message: str = ""
    schedule: dict[str, Visit] = field(default_factory=dict)
    hover_points: dict[str, tuple[float, float]] = field(default_factory=dict)
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        """Whether the plan breaks nothing and serves what it must."""
        return self.status in ("optimal", "feasible")

    def to_row(self) -> dict[str, Any]:
        """One flat row of the result (the rows of results.csv are made of these):
        its scalars, the numbers of violations and unserved tasks, the routes as JSON."""
        return {
            "instance": self.instance, "method": self.method, "objective": self.objective,
            "status": self.status, "objective_s": _finite_or_none(self.objective_s),
            "avg_completion_s": _finite_or_none(self.avg_completion_s),
            "makespan_s": _finite_or_none(self.makespan_s),
            "energy_j": _finite_or_none(self.total_energy_j),
            "bound_s": _finite_or_none(self.bound_s), "gap": _finite_or_none(self.gap),
            "violations": len(self.violations), "unserved": len(self.unserved),
            "runtime_s": self.runtime_s, "allow_drop": self.allow_drop,
            "message": self.message,
            "routes": json.dumps(self.routes, separators=(",", ":")),
        }

    def to_dict(self) -> dict[str, Any]:
        """The JSON document (contract names first, then mdcopt's additions)."""
        doc: dict[str, Any] = {
            "instance": self.instance,
            "method": self.method,
            "objective": self.objective,
            "status": self.status,
            "objective_s": _finite_or_none(self.objective_s),
            "avg_completion_s": _finite_or_none(self.avg_completion_s),
            "makespan_s": _finite_or_none(self.makespan_s),
            "total_energy_j": _finite_or_none(self.total_energy_j),
            "bound_s": _finite_or_none(self.bound_s),
            "gap": _finite_or_none(self.gap),
            "routes": self.routes,
            "completion_s": self.completion_s,
            "energy_j": self.energy_j,
            "flight_m": self.flight_m,
            "unserved": self.unserved,
            "violations": [v.to_dict() for v in self.violations],
            "schedule": {task: visit.to_dict() for task, visit in self.schedule.items()},
            **({"hover_points": {t: list(xy) for t, xy in self.hover_points.items()}}
               if self.hover_points else {}),
            "runtime_s": self.runtime_s,
            "allow_drop": self.allow_drop,
            "message": self.message,
        }
        doc.update(self.extra)
        return doc
