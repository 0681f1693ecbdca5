"""A plan: the ordered tasks of each UAV's route, depot to depot."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass

from mdcopt.errors import InputError
from mdcopt.instance import Instance


@dataclass(frozen=True)
class Plan:
    """Routes by UAV id; every UAV of the instance has an entry (maybe empty).

    Build one with :meth:`from_routes`, which checks the ids against the instance.
    """

    routes: Mapping[str, tuple[str, ...]]

    @classmethod
    def from_routes(cls, instance: Instance, routes: Mapping[str, Sequence[str]]) -> Plan:
        """Check ``routes`` against ``instance`` and fill in the UAVs it leaves out.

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
        return cls(full)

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

    def to_dict(self) -> dict[str, dict[str, list[str]]]:
        """The plan document ``{"routes": {uav: [task, ...]}}``."""
        return {"routes": {u: list(ts) for u, ts in self.routes.items()}}
