"""Standard instance formats: TSPLIB ``.tsp`` and VRPLIB ``.vrp``, read by ``vrplib``.

Parsing is a pure function of text (``parse_tsplib``, ``parse_vrplib``); reading a file
only opens it and calls the parser (:func:`read_instance_file`, which also reads
mdcopt's JSON). The mappings:

* **TSPLIB** (``.tsp`` with node coordinates): one UAV at the first node (``--uavs M``:
  M of them), speed 1 m/s, no transmission, no limits, so the objective is the tour
  length. Distances stay unrounded Euclidean, as everywhere in mdcopt: TSPLIB's
  published optima round each distance to an integer (eil51: 426), ours do not
  (428.871756).
* **VRPLIB** (``.vrp`` with node coordinates): UAVs at the depots (``VEHICLES`` of them,
  by default one per depot, assigned to the depots in turn), speed 1 m/s, service
  times as ``transmission_s``; a time window's late end is the latest start of service,
  so ``deadline_s`` = late end + service time (the depot's window is not used); an
  early end above 0 is refused (there is no waiting in this model); ``DISTANCE`` is a
  route-length limit, through the energy model (1 J per metre of flight, no hover
  energy, battery = DISTANCE). Demands and ``CAPACITY`` are not part of this problem:
  a file with them is refused unless ``ignore_capacity``.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from mdcopt import io
from mdcopt.errors import InputError
from mdcopt.instance import Channel, ConstantEnergy, Instance, Task, Uav

INSTANCE_SUFFIXES = (".json", ".tsp", ".vrp")
"""The files ``mdcopt bench``, ``solve``, ``info`` and ``evaluate`` read as instances."""

UNIT_SPEED_MPS = 1.0  # times equal distances
ROUTE_LENGTH_ENERGY = ConstantEnergy(fly_power_w=1.0, hover_power_w=0.0)


def _parse(text: str) -> dict[str, Any]:
    import vrplib.parse

    try:
        return vrplib.parse.parse_vrplib(text, compute_edge_weights=False)
    except Exception as exc:  # vrplib raises what its parsing hits (ValueError, IndexError)
        raise InputError(f"not a VRPLIB/TSPLIB file: {type(exc).__name__}: {exc}") from None


def _coords(data: dict[str, Any]) -> np.ndarray:
    coords = data.get("node_coord")
    if coords is None:
        raise InputError("missing: mdcopt needs node coordinates", "NODE_COORD_SECTION")
    coords = np.asarray(coords, dtype=float)
    if coords.ndim != 2 or coords.shape[1] < 2:
        raise InputError("must give x and y per node", "NODE_COORD_SECTION")
    if not np.isfinite(coords).all():
        raise InputError("must be finite numbers", "NODE_COORD_SECTION")
    dimension = data.get("dimension")
    if dimension is not None and int(dimension) != len(coords):
        raise InputError(f"has {len(coords)} nodes, DIMENSION says {dimension}",
                         "NODE_COORD_SECTION")
    return coords[:, :2]


def _name(data: dict[str, Any], default: str) -> str:
    return str(data.get("name") or default)


def parse_tsplib(text: str, name: str = "tsplib", uavs: int | None = None) -> Instance:
    """A TSPLIB file as an instance (see the module docstring)."""
    data = _parse(text)
    coords = _coords(data)
    if len(coords) < 1:
        raise InputError("needs at least one node (the depot)", "NODE_COORD_SECTION")
    m = 1 if uavs is None else uavs
    depot = coords[0]
    fleet = tuple(Uav(f"U{i + 1}", float(depot[0]), float(depot[1]), speed_mps=UNIT_SPEED_MPS)
                  for i in range(m))
    tasks = tuple(Task(f"T{k + 1}", float(x), float(y), 0.0)
                  for k, (x, y) in enumerate(coords[1:], start=1))
    return Instance(_name(data, name), fleet, tasks, channel=Channel())


def parse_vrplib(text: str, name: str = "vrplib", uavs: int | None = None,
                 ignore_capacity: bool = False) -> Instance:
    """A VRPLIB file as an instance (see the module docstring)."""
    data = _parse(text)
    coords = _coords(data)
    demand = np.asarray(data.get("demand", []), dtype=float)
    if not ignore_capacity and ("capacity" in data or (demand.size and (demand != 0).any())):
        raise InputError("has demands or a CAPACITY, which are not part of this problem "
                         "(pass --ignore-capacity to leave them out)",
                         "CAPACITY" if "capacity" in data else "DEMAND_SECTION")
    depots = [int(d) for d in np.atleast_1d(data.get("depot", [0]))]
    if any(not 0 <= d < len(coords) for d in depots):
        raise InputError("names a node that does not exist", "DEPOT_SECTION")
    m = int(uavs if uavs is not None else data.get("vehicles", len(depots)))
    if m < 1:
        raise InputError(f"must be at least 1, got {m}", "VEHICLES")
    battery = data.get("distance")
    homes = [coords[depots[i % len(depots)]] for i in range(m)]
    fleet = tuple(Uav(f"U{i + 1}", float(x), float(y), speed_mps=UNIT_SPEED_MPS,
                      battery_j=None if battery is None else float(battery))
                  for i, (x, y) in enumerate(homes))
    service = np.asarray(data.get("service_time", np.zeros(len(coords))), dtype=float)
    service = np.broadcast_to(service, (len(coords),))
    windows = data.get("time_window")
    tasks = []
    for k in range(len(coords)):
        if k in depots:
            continue
        deadline = None
        if windows is not None:
            early, late = (float(v) for v in np.asarray(windows)[k][:2])
            if early > 0:
                raise InputError(f"node {k + 1} opens at {early:g}: a window that opens "
                                 "after 0 needs waiting, which this model has not",
                                 "TIME_WINDOW_SECTION")
            deadline = late + float(service[k]) if np.isfinite(late) else None
        tasks.append(Task(f"T{k + 1}", float(coords[k, 0]), float(coords[k, 1]),
                          float(service[k]), deadline_s=deadline))
    return Instance(_name(data, name), fleet, tuple(tasks), channel=Channel(),
                    energy=ROUTE_LENGTH_ENERGY)


def read_instance_file(path: str | Path, uavs: int | None = None,
                       ignore_capacity: bool = False) -> Instance:
    """Read an instance: mdcopt's JSON, TSPLIB ``.tsp`` or VRPLIB ``.vrp`` (by suffix).

    Raises
    ------
    InputError
        Naming the file and the field (or section).
    """
    suffix = Path(path).suffix.lower()
    if suffix not in (".tsp", ".vrp"):
        if uavs is not None:
            raise InputError("--uavs applies to .tsp and .vrp files", source=str(path))
        return io.read_instance(path)
    text = io.read_input_text(path)
    stem = Path(path).stem
    try:
        if suffix == ".tsp":
            return parse_tsplib(text, stem, uavs)
        return parse_vrplib(text, stem, uavs, ignore_capacity)
    except InputError as exc:
        raise exc.with_source(str(path)) from None
