"""Shared helpers for building small instances by hand."""

from __future__ import annotations

from typing import Any

import pytest

from mdcopt.instance import Channel, ConstantEnergy, Instance, Task, Uav


def make_instance(
    uavs: list[tuple[float, float]] | list[Uav],
    tasks: list[tuple[float, float, float]] | list[Task],
    **kwargs: Any,
) -> Instance:
    """Instance from (x, y) depots and (x, y, transmission_s) tasks; speed 10 m/s,
    constant energy 87/60 W, no limits unless given."""
    us = [u if isinstance(u, Uav) else Uav(f"U{i + 1}", u[0], u[1], speed_mps=10.0)
          for i, u in enumerate(uavs)]
    ts = [t if isinstance(t, Task) else Task(f"T{j + 1}", t[0], t[1], t[2])
          for j, t in enumerate(tasks)]
    kwargs.setdefault("channel", Channel())
    kwargs.setdefault("energy", ConstantEnergy())
    return Instance(kwargs.pop("name", "hand"), tuple(us), tuple(ts), **kwargs)


@pytest.fixture
def two_task_instance() -> Instance:
    """U1 at the origin, U2 far away; T1 at (30, 40) hovering 2 s, T2 at (30, 0) for 1 s."""
    return make_instance([(0.0, 0.0), (1000.0, 1000.0)], [(30.0, 40.0, 2.0), (30.0, 0.0, 1.0)])
