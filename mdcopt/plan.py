"""A plan: the ordered tasks of each UAV's route, depot to depot."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

from mdcopt.errors import InputError
from mdcopt.instance import Instance


@dataclass(frozen=True)
class Plan:
    """Routes by UAV id; every UAV of the instance has an entry (maybe empty).

    Build one with :meth:`from_routes`, which checks the ids against the instance.
    """

    routes: Mapping[str, tuple[str, ...]]
    hover_points: Mapping[str, tuple[float, float]] = field(default_factory=dict)
    """Where the UAV hovers to collect a task's data (absent: above the task)."""

    @classmethod
    def from_routes(cls, instance: Instance, routes: Mapping[str, Sequence[str]],
                    hover_points: Mapping[str, Sequence[float]] | None = None) -> Plan:
        """Check ``routes`` (and ``hover_points``) against ``instance`` and fill in the
        UAVs it leaves out.

        Raises
        ------
        InputError
            If a route names an unknown UAV or task.
        """
        for uav, tasks in routes.items():
            if uav not in instance.uav_index:
                raise InputError(f"unknown UAV {uav!r}", f"routes.{uav}")
            for k, task in enumerate(tasks):
                if task not in instance.task_index:
                    raise InputError(f"unknown task {task!r}", f"routes.{uav}[{k}]")
        full = {u.id: tuple(routes.get(u.id, ())) for u in instance.uavs}
        points = {}
        for task, xy in (hover_points or {}).items():
            if task not in instance.task_index:
                raise InputError(f"unknown task {task!r}", f"hover_points.{task}")
            points[task] = (float(xy[0]), float(xy[1]))
        return cls(full, points)

    @classmethod
    def from_indices(cls, instance: Instance, routes: Sequence[Sequence[int]]) -> Plan:
        """Build a plan from task indices per UAV index (what solvers produce)."""
        return cls(
            {
                u.id: tuple(instance.tasks[j].id for j in routes[i])
                for i, u in enumerate(instance.uavs)
            }
        )

    @classmethod
    def empty(cls, instance: Instance) -> Plan:
        """The plan in which no UAV flies."""
        return cls({u.id: () for u in instance.uavs})

    def with_points(self, hover_points: Mapping[str, tuple[float, float]]) -> Plan:
        """The same routes with these hover points."""
        return Plan(self.routes, dict(hover_points))

    def to_dict(self) -> dict[str, dict[str, list]]:
        """The plan document ``{"routes": {uav: [task, ...]}, "hover_points": {...}}``
        (hover points only where there are some)."""
        doc: dict[str, dict[str, list]] = {"routes": {u: list(ts)
                                                      for u, ts in self.routes.items()}}
        if self.hover_points:
            doc["hover_points"] = {t: list(xy) for t, xy in self.hover_points.items()}
        return doc
