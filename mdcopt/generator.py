"""The paper's simulation scenarios (Section IV), generated from a seed.

Defaults are the paper's: a 1.5 km x 1.5 km sea area, n = 50 tasks, m = 4 UAVs from
the corners, random task positions, transmission (hover) time uniform in 0-5 s,
h = 20 m, v = 25 m/s, P_fly = 87 W, P_hover = 60 W, task transmit power 100 mW.

The paper leaves the coverage radius, deadlines, battery and channel open. Our
choices (``paper/scenarios.md`` gives the reasons):

* coverage radius: 1200 m, raised (to a multiple of 10 m) where needed so that every
  point of the area is covered by some UAV; so every task is covered.
* channel: 2.4 GHz, G = 1, noise -100 dBm, interference 5e-13 W, Friis reference
  gain, SINR threshold 5 dB: a link radius of about 2.28 km, binding only across the
  area's diagonal.
* a *witness plan* proves feasibility: each task goes to its nearest covering depot
  (split into angular sectors among UAVs that share a depot), each UAV visits its
  tasks nearest-neighbour first with every leg within the link radius. The battery
  is 1.5 x the witness's largest UAV energy (rounded up to 100 J), and each task's
  deadline is its witness finish time plus a slack drawn from [1, 2] times the
  witness's makespan (a validity period on the scale of the mission). The
  witness is scored by the evaluator, and generation fails loudly if it breaks
  anything, so every generated scenario has at least one feasible plan.

Explicit values replace the derived ones; then the generator checks that each task
can be served by some UAV on its own (covered, link radius, deadline reachable
flying straight there, battery for the round trip) and fails naming the option if not.
Same seed, same bytes.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mdcopt.errors import InputError
from mdcopt.evaluator import evaluate, score_route
from mdcopt.feasibility import alone_checks, task_blocks
from mdcopt.instance import Channel, ConstantEnergy, EnergyModel, Instance, Task, Uav
from mdcopt.plan import Plan
from mdcopt.tolerances import within

TAKEOFFS = ("center", "corners", "edge")
DISTRIBUTIONS = ("random", "uniform", "clustered")
HOVERS = ("none", "0-5", "10-30")
AUTO = "auto"
MAX_TASKS = 2_000_000
"""The most tasks a generated scenario may have (about 100 MB of JSON)."""
MAX_UAVS = 100_000
"""The most UAVs a generated scenario may have."""
MAX_SEED = 2**63 - 1


def parse_range(text: str, name: str) -> tuple[float, float]:
    """Parse ``"none"`` as (0, 0) or ``"A-B"`` as (A, B) with 0 <= A <= B."""
    if text == "none":
        return (0.0, 0.0)
    try:
        lo_text, hi_text = text.split("-")
        lo, hi = float(lo_text), float(hi_text)
    except ValueError:
        raise InputError(f"must be 'none' or 'LO-HI', got {text!r}", name) from None
    if not (math.isfinite(lo) and math.isfinite(hi) and 0 <= lo <= hi):
        raise InputError(f"needs 0 <= LO <= HI, got {text!r}", name)
    return (lo, hi)


@dataclass(frozen=True)
class ScenarioConfig:
    """Every parameter of a generated scenario; defaults are the paper's and ours."""

    tasks: int = 50
    uavs: int = 4
    takeoff: str = "corners"
    distribution: str = "random"
    hover: str = "0-5"
    area_m: float = 1500.0
    altitude_m: float = 20.0
    speed_mps: float = 25.0
    tx_power_w: float = 0.1
    coverage_radius_m: float | str = AUTO
    comm_radius_m: float | None = None
    sinr_threshold_db: float | None = 5.0
    battery_j: float | str | None = AUTO
    battery_margin: float = 1.5
    deadline_slack: str = "1-2"
    channel: Channel = field(default_factory=Channel)
    energy: EnergyModel = field(default_factory=ConstantEnergy)
    collection_radius_m: float = 0.0  # hover points within this distance (0: above)

    def __post_init__(self) -> None:
        if not 0 <= self.collection_radius_m <= 1e6:
            raise InputError(f"must be between 0 and 1e6 m, got {self.collection_radius_m}",
                             "collection_radius_m")
        if not 0 <= self.tasks <= MAX_TASKS:
            raise InputError(f"must be 0-{MAX_TASKS:,}, got {self.tasks}", "tasks")
        if not 1 <= self.uavs <= MAX_UAVS:
            raise InputError(f"must be 1-{MAX_UAVS:,}, got {self.uavs}", "uavs")
        if self.takeoff not in TAKEOFFS:
            raise InputError(f"must be one of {', '.join(TAKEOFFS)}", "takeoff")
        if self.distribution not in DISTRIBUTIONS:
            raise InputError(f"must be one of {', '.join(DISTRIBUTIONS)}", "distribution")
        parse_range(self.hover, "hover")
        if self.deadline_slack != "none":
            parse_range(self.deadline_slack, "deadline_slack")
        if not 1.0 <= self.battery_margin <= 1e6:
            raise InputError(f"must be between 1 and 1e6, got {self.battery_margin}",
                             "battery_margin")
        for name in ("area_m", "speed_mps", "tx_power_w"):
            if not getattr(self, name) > 0:
                raise InputError(f"must be > 0, got {getattr(self, name)}", name)
        if not self.area_m <= 1e7:  # (NaN fails too) tasks stay within the coordinate range
            raise InputError(f"must be at most 1e7 m, got {self.area_m}", "area_m")
        for name, text in (("hover", self.hover), ("deadline_slack", self.deadline_slack)):
            if text != "none" and parse_range(text, name)[1] > 1e6:
                raise InputError(f"HI must be at most 1e6, got {text!r}", name)


def takeoff_points(takeoff: str, uavs: int, area_m: float) -> np.ndarray:
    """(m, 2) depots: all at the centre; at the corners in turn (two UAVs take opposite
    corners); or evenly spaced along the coast edge y = 0."""
    L = area_m
    if takeoff == "center":
        return np.full((uavs, 2), L / 2)
    if takeoff == "corners":
        corners = np.array([[0.0, 0.0], [L, L], [L, 0.0], [0.0, L]])
        return corners[np.arange(uavs) % 4]
    xs = L * (np.arange(uavs) + 0.5) / uavs
    return np.column_stack([xs, np.zeros(uavs)])


def covering_radius_m(depots: np.ndarray, area_m: float, minimum_m: float = 1200.0) -> float:
    """Smallest multiple of 10 m, at least ``minimum_m``, that covers the whole area.

    The farthest point from its nearest depot is found on a grid of 5 m (at most 300
    cells a side); adding the grid's half diagonal makes the radius an upper bound for
    every point of the area.
    """
    grid = np.linspace(0.0, area_m, min(int(area_m / 5.0), 300) + 1)
    gx, gy = np.meshgrid(grid, grid)
    pts = np.column_stack([gx.ravel(), gy.ravel()])
    nearest = np.full(len(pts), np.inf)
    for d in np.unique(depots, axis=0):
        nearest = np.minimum(nearest, np.hypot(*(pts - d).T))
    half_diagonal = (grid[1] - grid[0]) * math.sqrt(2) / 2 if len(grid) > 1 else 0.0
    needed = float(nearest.max()) + half_diagonal
    return max(minimum_m, math.ceil(needed / 10.0) * 10.0)


def task_positions(rng: np.random.Generator, n: int, distribution: str, L: float) -> np.ndarray:
    """(n, 2) positions: ``random`` i.i.d. uniform; ``uniform`` one per cell of a
    jittered grid; ``clustered`` Gaussian around max(1, round(n/10)) centres."""
    if distribution == "random":
        return rng.uniform(0.0, L, size=(n, 2))
    if distribution == "uniform":
        k = max(1, math.ceil(math.sqrt(n)))
        cell = L / k
        cells = rng.choice(k * k, size=n, replace=False)
        centre = np.column_stack([cells % k, cells // k]) * cell + cell / 2
        return centre + rng.uniform(-0.25 * cell, 0.25 * cell, size=(n, 2))
    clusters = max(1, round(n / 10))
    centres = rng.uniform(0.15 * L, 0.85 * L, size=(clusters, 2))
    out = np.empty((n, 2))
    for j in range(n):
        c = centres[rng.integers(clusters)]
        while True:  # resample instead of clipping, so no task piles up on the boundary
            p = rng.normal(c, 0.05 * L)
            if (p >= 0.0).all() and (p <= L).all():
                out[j] = p
                break
    return out


def witness_plan(instance: Instance) -> Plan:
    """A simple plan that serves every task within coverage and link radius.

    Raises
    ------
    InputError
        If a task is covered by no UAV, or a UAV's tasks cannot be chained within the
        link radius (names ``coverage_radius_m`` or ``comm_radius_m``/``sinr_threshold_db``).
    """
    m = instance.m
    routes: list[list[int]] = [[] for _ in range(m)]
    # UAVs that share a depot split its tasks into angular sectors.
    groups: dict[tuple[float, float], list[int]] = {}
    for i in range(m):
        groups.setdefault(tuple(instance.depot_xy[i]), []).append(i)
    for tasks in task_blocks(instance.n):
        d0 = instance.depot_distance_m(np.arange(m)[:, None], tasks[None, :])
        covered = instance.covers(np.arange(m)[:, None], tasks[None, :])
        for k, j in enumerate(tasks.tolist()):
            cand = np.flatnonzero(covered[:, k])
            if cand.size == 0:
                raise InputError(f"task {instance.tasks[j].id} is covered by no UAV",
                                 "coverage_radius_m")
            i0 = int(cand[np.argmin(d0[cand, k])])
            members = [i for i in groups[tuple(instance.depot_xy[i0])] if covered[i, k]]
            dx, dy = instance.task_xy[j] - instance.depot_xy[i0]
            sector = int((math.atan2(dy, dx) + math.pi) / (2 * math.pi) * len(members))
            routes[members[min(sector, len(members) - 1)]].append(j)
    for i in range(m):
        todo = set(routes[i])
        pos = instance.depot_xy[i]
        order: list[int] = []
        while todo:
            cand = np.array(sorted(todo))
            legs = np.hypot(*(instance.task_xy[cand] - pos).T)
            ok = within(legs, instance.link_radius_m(i, cand))
            if not ok.any():
                raise InputError(
                    f"the tasks of {instance.uavs[i].id} cannot be chained within the link "
                    "radius", "comm_radius_m")
            k = int(np.argmin(np.where(ok, legs, np.inf)))
            order.append(int(cand[k]))
            todo.remove(int(cand[k]))
            pos = instance.task_xy[cand[k]]
        routes[i] = order
    return Plan.from_indices(instance, routes)


def _check_single_task_service(instance: Instance) -> None:
    """Each task must be servable alone by some UAV; name the limiting option if not."""
    for tasks in task_blocks(instance.n):
        c = alone_checks(instance, tasks=tasks)
        ok = np.ones_like(c.covered)
        for option, passed in (("coverage_radius_m", c.covered), ("comm_radius_m", c.link_direct),
                               ("deadline_slack", c.on_time), ("battery_j", c.charged)):
            ok &= passed
            dead = np.flatnonzero(~ok.any(axis=0))
            if dead.size:
                raise InputError(
                    f"task {instance.tasks[tasks[dead[0]]].id} cannot be served by any UAV",
                    option)


def generate(seed: int, config: ScenarioConfig | None = None, name: str | None = None) -> Instance:
    """Generate one paper scenario.

    Parameters
    ----------
    seed
        Seed of the random generator (numpy PCG64); same seed and config, same instance.
    config
        The scenario's parameters; ``None`` for the paper's default scenario.
    name
        Instance name; by default it spells out the family and the seed.

    Returns
    -------
    Instance
        A scenario with at least one feasible plan (see the module docstring).
    """
    if isinstance(seed, bool) or not isinstance(seed, int) or not 0 <= seed <= MAX_SEED:
        raise InputError(f"must be a whole number 0-{MAX_SEED}, got {seed!r}", "seed")
    cfg = config or ScenarioConfig()
    rng = np.random.default_rng(seed)
    L, n, m = cfg.area_m, cfg.tasks, cfg.uavs
    depots = takeoff_points(cfg.takeoff, m, L)
    xy = np.round(task_positions(rng, n, cfg.distribution, L), 1)
    lo, hi = parse_range(cfg.hover, "hover")
    tran = np.round(rng.uniform(lo, hi, size=n), 2)
    slack = None
    if cfg.deadline_slack != "none":
        slo, shi = parse_range(cfg.deadline_slack, "deadline_slack")
        slack = rng.uniform(slo, shi, size=n)
    coverage = (covering_radius_m(depots, L) if cfg.coverage_radius_m == AUTO
                else float(cfg.coverage_radius_m))
    fixed_battery = None if cfg.battery_j in (AUTO, None) else float(cfg.battery_j)
    uav_list = tuple(
        Uav(f"U{i + 1}", float(depots[i, 0]), float(depots[i, 1]), cfg.altitude_m,
            cfg.speed_mps, fixed_battery)
        for i in range(m)
    )
    task_list = tuple(
        Task(f"T{j + 1}", float(xy[j, 0]), float(xy[j, 1]), float(tran[j]), None, cfg.tx_power_w)
        for j in range(n)
    )
    label = name or (f"paper-{cfg.takeoff}-{cfg.distribution}-hover{cfg.hover}"
                     f"-n{n}-m{m}-s{seed}")
    base = Instance(label, uav_list, task_list, coverage, cfg.comm_radius_m,
                    cfg.sinr_threshold_db, cfg.channel, cfg.energy)
    witness = witness_plan(base)
    scored = evaluate(base, witness)
    if cfg.battery_j == AUTO:
        worst = max(scored.energy_j.values(), default=0.0)
        battery = math.ceil(cfg.battery_margin * worst / 100.0) * 100.0
        uav_list = tuple(Uav(u.id, u.x, u.y, u.altitude_m, u.speed_mps, battery)
                         for u in uav_list)
    if slack is not None:
        mission_s = scored.makespan_s or 0.0
        finish: dict[str, float] = {}
        for i, u in enumerate(base.uavs):
            route = [base.task_index[t] for t in witness.routes[u.id]]
            for j, f in zip(route, score_route(base, i, route).finish_s, strict=True):
                finish[base.tasks[j].id] = f
        task_list = tuple(
            Task(t.id, t.x, t.y, t.transmission_s,
                 math.ceil((finish[t.id] + slack[j] * mission_s) * 10.0) / 10.0, t.tx_power_w)
            for j, t in enumerate(task_list)
        )
    instance = Instance(label, uav_list, task_list, coverage, cfg.comm_radius_m,
                        cfg.sinr_threshold_db, cfg.channel, cfg.energy,
                        collection_radius_m=cfg.collection_radius_m)
    _check_single_task_service(instance)
    if cfg.battery_j in (AUTO, None):
        check = evaluate(instance, witness)
        if not check.feasible:  # cannot happen by construction; never hand out a broken scenario
            raise RuntimeError(f"witness plan of {label} is not feasible: {check.violations}")
    return instance
