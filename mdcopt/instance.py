"""The data model: UAVs, tasks, channel, energy model and the instance itself.

All classes are frozen dataclasses validated on construction; an invalid value
raises :class:`mdcopt.errors.InputError` naming the field. Parsing JSON lives in
:mod:`mdcopt.io`; nothing here reads files.

Units are in the names: metres, seconds, watts, joules.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Literal

import numpy as np
from numpy.typing import NDArray

from mdcopt import physics
from mdcopt.errors import InputError
from mdcopt.tolerances import within

DEFAULT_ALTITUDE_M = 20.0
DEFAULT_SPEED_MPS = 25.0
DEFAULT_TX_POWER_W = 0.1
DEFAULT_FLY_POWER_W = 87.0
DEFAULT_HOVER_POWER_W = 60.0


def _check_finite(value: float, name: str) -> None:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise InputError(f"must be a number, got {value!r}", name)
    if not math.isfinite(value):
        raise InputError(f"must be a finite number, got {value!r}", name)
    if name in RANGES:
        _check_range(value, name)


def _check_positive(value: float, name: str) -> None:
    if isinstance(value, int | float) and not isinstance(value, bool) and value <= 0:
        raise InputError(f"must be > 0, got {value!r}", name)
    _check_finite(value, name)


def _check_nonnegative(value: float, name: str) -> None:
    if isinstance(value, int | float) and not isinstance(value, bool) and value < 0:
        raise InputError(f"must be >= 0, got {value!r}", name)
    _check_finite(value, name)


RANGES: dict[str, tuple[float, float]] = {
    "x": (-1e7, 1e7), "y": (-1e7, 1e7),  # 10,000 km either way of the origin
    "altitude_m": (0.0, 1e5), "speed_mps": (1e-3, 1e4), "battery_j": (0.0, 1e15),
    "coverage_radius_m": (0.0, 1e8), "comm_radius_m": (0.0, 1e8),
    "collection_radius_m": (0.0, 1e6),
    "transmission_s": (0.0, 1e8), "deadline_s": (0.0, 1e10), "tx_power_w": (0.0, 1e6),
    "sinr_threshold_db": (-300.0, 300.0),
    "wavelength_m": (1e-6, 1e6), "antenna_gain": (0.0, 1e9), "noise_w": (0.0, 1.0),
    "interference_w": (0.0, 1.0),
    "fly_power_w": (0.0, 1e7), "hover_power_w": (0.0, 1e7),
    "blade_profile_power_w": (0.0, 1e7), "induced_power_w": (0.0, 1e7),
    "tip_speed_mps": (1e-2, 1e4), "mean_induced_velocity_mps": (1e-3, 1e3),
    "fuselage_drag_ratio": (0.0, 1e3), "air_density_kgpm3": (0.0, 1e3),
    "rotor_solidity": (0.0, 10.0), "rotor_disc_area_m2": (0.0, 1e4),
}
"""The physical range of every number of an instance (a value outside is refused,
naming the field): wide enough for any real scenario, narrow enough that every
figure derived from them (distances, times, energies, powers) stays finite."""


def _check_range(value: float, name: str) -> None:
    lo, hi = RANGES[name]
    if not lo <= value <= hi:
        raise InputError(f"must be between {lo:g} and {hi:g} (the physical range mdcopt "
                         f"takes), got {value!r}", name)


def _check_id(value: str, name: str = "id") -> None:
    if not isinstance(value, str) or not value.strip():
        raise InputError(f"must be a non-empty string, got {value!r}", name)


@dataclass(frozen=True)
class Uav:
    """A UAV that takes off from and returns to its depot ``(x, y)``.

    ``battery_j`` and ``coverage_radius_m`` of ``None`` mean no limit of its own
    (the instance-wide coverage radius then applies).
    """

    id: str
    x: float
    y: float
    altitude_m: float = DEFAULT_ALTITUDE_M
    speed_mps: float = DEFAULT_SPEED_MPS
    battery_j: float | None = None
    coverage_radius_m: float | None = None

    def __post_init__(self) -> None:
        _check_id(self.id)
        _check_finite(self.x, "x")
        _check_finite(self.y, "y")
        _check_nonnegative(self.altitude_m, "altitude_m")
        _check_positive(self.speed_mps, "speed_mps")
        if self.battery_j is not None:
            _check_nonnegative(self.battery_j, "battery_j")
        if self.coverage_radius_m is not None:
            _check_positive(self.coverage_radius_m, "coverage_radius_m")


@dataclass(frozen=True)
class Task:
    """A task requester at sea level; the UAV hovers ``transmission_s`` above it."""

    id: str
    x: float
    y: float
    transmission_s: float
    deadline_s: float | None = None
    tx_power_w: float = DEFAULT_TX_POWER_W
    collection_radius_m: float | None = None

    def __post_init__(self) -> None:
        _check_id(self.id)
        _check_finite(self.x, "x")
        _check_finite(self.y, "y")
        _check_nonnegative(self.transmission_s, "transmission_s")
        if self.deadline_s is not None:
            _check_nonnegative(self.deadline_s, "deadline_s")
        _check_positive(self.tx_power_w, "tx_power_w")
        if self.collection_radius_m is not None:
            _check_nonnegative(self.collection_radius_m, "collection_radius_m")


GainForm = Literal["friis", "paper"]


@dataclass(frozen=True)
class Channel:
    """Task-to-UAV channel of paper eq. (3).

    Parameters
    ----------
    wavelength_m
        Carrier wavelength lambda (default: 2.4 GHz, 0.1249 m).
    antenna_gain
        The paper's antenna coefficient G, linear.
    noise_w, interference_w
        sigma² and I, W.
    gain_form
        ``"friis"``: reference gain ``G (lambda/4pi)²`` and slant distance
        ``sqrt(d² + h²)``; ``"paper"``: the paper's ``4pi/(lambda sqrt G)`` with the
        paper's horizontal distance d_ij (eq. 4).
    """

    wavelength_m: float = physics.wavelength_m(2.4e9)
    antenna_gain: float = 1.0
    noise_w: float = 1e-13
    interference_w: float = 5e-13
    gain_form: GainForm = "friis"

    def __post_init__(self) -> None:
        _check_positive(self.wavelength_m, "wavelength_m")
        _check_positive(self.antenna_gain, "antenna_gain")
        _check_nonnegative(self.noise_w, "noise_w")
        _check_nonnegative(self.interference_w, "interference_w")
        if self.gain_form not in ("friis", "paper"):
            raise InputError(
                f"must be 'friis' or 'paper', got {self.gain_form!r}", "gain_form"
            )

    @property
    def gain_1m(self) -> float:
        """Channel power gain at 1 m, dimensionless."""
        return physics.reference_gain(self.wavelength_m, self.antenna_gain, self.gain_form)


@dataclass(frozen=True)
class ConstantEnergy:
    """The paper's simulation model: constant fly and hover power (Section IV)."""

    fly_power_w: float = DEFAULT_FLY_POWER_W
    hover_power_w: float = DEFAULT_HOVER_POWER_W

    model: Literal["constant"] = field(default="constant", init=False)

    def __post_init__(self) -> None:
        _check_nonnegative(self.fly_power_w, "fly_power_w")
        _check_nonnegative(self.hover_power_w, "hover_power_w")

    def fly_power_at_w(self, speed_mps: float) -> float:
        """Power in level flight at ``speed_mps``, W."""
        return self.fly_power_w

    def hover_power_at_w(self) -> float:
        """Power while hovering, W."""
        return self.hover_power_w


@dataclass(frozen=True)
class RotaryWingEnergy:
    """Rotary-wing propulsion model of Zeng, Xu, Zhang 2019, eq. (12).

    Defaults are that paper's parameters: P(0) = 168.5 W, P(25 m/s) = 249.0 W.
    ``form="paper"`` selects the paper's eq. (6) as printed (see
    :func:`mdcopt.physics.rotary_wing_power_w`).
    """

    blade_profile_power_w: float = 79.86
    induced_power_w: float = 88.63
    tip_speed_mps: float = 120.0
    mean_induced_velocity_mps: float = 4.03
    fuselage_drag_ratio: float = 0.6
    air_density_kgpm3: float = 1.225
    rotor_solidity: float = 0.05
    rotor_disc_area_m2: float = 0.503
    form: Literal["zeng2019", "paper"] = "zeng2019"

    model: Literal["rotary-wing"] = field(default="rotary-wing", init=False)

    def __post_init__(self) -> None:
        _check_nonnegative(self.blade_profile_power_w, "blade_profile_power_w")
        _check_nonnegative(self.induced_power_w, "induced_power_w")
        _check_positive(self.tip_speed_mps, "tip_speed_mps")
        _check_positive(self.mean_induced_velocity_mps, "mean_induced_velocity_mps")
        _check_nonnegative(self.fuselage_drag_ratio, "fuselage_drag_ratio")
        _check_nonnegative(self.air_density_kgpm3, "air_density_kgpm3")
        _check_nonnegative(self.rotor_solidity, "rotor_solidity")
        _check_nonnegative(self.rotor_disc_area_m2, "rotor_disc_area_m2")
        if self.form not in ("zeng2019", "paper"):
            raise InputError(f"must be 'zeng2019' or 'paper', got {self.form!r}", "form")

    def fly_power_at_w(self, speed_mps: float) -> float:
        """Propulsion power P(V) at ``speed_mps``, W."""
        return float(
            physics.rotary_wing_power_w(
                speed_mps,
                blade_profile_power_w=self.blade_profile_power_w,
                induced_power_w=self.induced_power_w,
                tip_speed_mps=self.tip_speed_mps,
                mean_induced_velocity_mps=self.mean_induced_velocity_mps,
                fuselage_drag_ratio=self.fuselage_drag_ratio,
                air_density_kgpm3=self.air_density_kgpm3,
                rotor_solidity=self.rotor_solidity,
                rotor_disc_area_m2=self.rotor_disc_area_m2,
                form=self.form,
            )
        )

    def hover_power_at_w(self) -> float:
        """Hover power P(0), W."""
        return self.fly_power_at_w(0.0)


EnergyModel = ConstantEnergy | RotaryWingEnergy


@dataclass(frozen=True)
class Instance:
    """One task-allocation problem of the paper (eq. 15).

    ``coverage_radius_m``, ``comm_radius_m`` and ``sinr_threshold_db`` of ``None``
    mean no such limit. Derived per-UAV and per-task arrays are computed once and
    cached; pairwise quantities are computed on demand for the pairs asked for,
    so that an instance with 10^5 tasks and 10^3 UAVs stays small in memory.
    """

    name: str
    uavs: tuple[Uav, ...]
    tasks: tuple[Task, ...]
    coverage_radius_m: float | None = None
    comm_radius_m: float | None = None
    sinr_threshold_db: float | None = None
    channel: Channel = field(default_factory=Channel)
    energy: EnergyModel = field(default_factory=ConstantEnergy)
    collection_radius_m: float = 0.0

    def __post_init__(self) -> None:
        _check_nonnegative(self.collection_radius_m, "collection_radius_m")
        if not isinstance(self.name, str):
            raise InputError(f"must be a string, got {self.name!r}", "name")
        if not self.uavs:
            raise InputError("at least one UAV is needed", "uavs")
        for kind, ids in (("uavs", [u.id for u in self.uavs]),
                          ("tasks", [t.id for t in self.tasks])):
            seen: set[str] = set()
            for k, item_id in enumerate(ids):
                if item_id in seen:
                    raise InputError(f"duplicate id {item_id!r}", f"{kind}[{k}].id")
                seen.add(item_id)
        if self.coverage_radius_m is not None:
            _check_positive(self.coverage_radius_m, "coverage_radius_m")
        if self.comm_radius_m is not None:
            _check_positive(self.comm_radius_m, "comm_radius_m")
        if self.sinr_threshold_db is not None:
            _check_finite(self.sinr_threshold_db, "sinr_threshold_db")
        fly = [self.energy.fly_power_at_w(u.speed_mps) for u in self.uavs]
        hover = self.energy.hover_power_at_w()
        for k, power in enumerate(fly):
            if not (math.isfinite(power) and 0 <= power <= RANGES["fly_power_w"][1]):
                raise InputError(f"gives a fly power of {power!r} W at uavs[{k}].speed_mps = "
                                 f"{self.uavs[k].speed_mps}: outside 0-1e7 W", "energy")
        if not (math.isfinite(hover) and 0 <= hover <= RANGES["hover_power_w"][1]):
            raise InputError(f"gives a hover power of {hover!r} W: outside 0-1e7 W", "energy")

    # ----- sizes and index maps -------------------------------------------------
    @property
    def m(self) -> int:
        """Number of UAVs."""
        return len(self.uavs)

    @property
    def n(self) -> int:
        """Number of tasks."""
        return len(self.tasks)

    @cached_property
    def uav_index(self) -> dict[str, int]:
        """UAV id -> position in :attr:`uavs`."""
        return {u.id: i for i, u in enumerate(self.uavs)}

    @cached_property
    def task_index(self) -> dict[str, int]:
        """Task id -> position in :attr:`tasks`."""
        return {t.id: j for j, t in enumerate(self.tasks)}

    # ----- per-UAV arrays --------------------------------------------------------
    @cached_property
    def depot_xy(self) -> NDArray[np.float64]:
        """(m, 2) take-off and landing points, m."""
        return np.array([[u.x, u.y] for u in self.uavs], dtype=float).reshape(-1, 2)

    @cached_property
    def speed_mps(self) -> NDArray[np.float64]:
        """(m,) cruise speeds, m/s."""
        return np.array([u.speed_mps for u in self.uavs], dtype=float)

    @cached_property
    def altitude_m(self) -> NDArray[np.float64]:
        """(m,) flight altitudes, m."""
        return np.array([u.altitude_m for u in self.uavs], dtype=float)

    @cached_property
    def battery_j(self) -> NDArray[np.float64]:
        """(m,) battery capacities, J (inf where unlimited)."""
        return np.array(
            [math.inf if u.battery_j is None else u.battery_j for u in self.uavs], dtype=float
        )

    @cached_property
    def coverage_m(self) -> NDArray[np.float64]:
        """(m,) effective coverage radius of each UAV, m (inf where unlimited)."""
        default = math.inf if self.coverage_radius_m is None else self.coverage_radius_m
        return np.array(
            [default if u.coverage_radius_m is None else u.coverage_radius_m for u in self.uavs],
            dtype=float,
        )

    @cached_property
    def fly_power_w(self) -> NDArray[np.float64]:
        """(m,) propulsion power at each UAV's cruise speed, W."""
        return np.array([self.energy.fly_power_at_w(u.speed_mps) for u in self.uavs])

    @cached_property
    def hover_power_w(self) -> float:
        """Hover power, W (the same for every UAV)."""
        return self.energy.hover_power_at_w()

    @cached_property
    def fly_energy_per_m_j(self) -> NDArray[np.float64]:
        """(m,) energy per metre of flight, J/m."""
        return self.fly_power_w / self.speed_mps

    # ----- per-task arrays -------------------------------------------------------
    @cached_property
    def task_xy(self) -> NDArray[np.float64]:
        """(n, 2) task positions, m."""
        return np.array([[t.x, t.y] for t in self.tasks], dtype=float).reshape(-1, 2)

    @cached_property
    def transmission_s(self) -> NDArray[np.float64]:
        """(n,) transmission (hover) times, s."""
        return np.array([t.transmission_s for t in self.tasks], dtype=float)

    @cached_property
    def deadline_s(self) -> NDArray[np.float64]:
        """(n,) deadlines, s (inf where none)."""
        return np.array(
            [math.inf if t.deadline_s is None else t.deadline_s for t in self.tasks], dtype=float
        )

    @cached_property
    def collection_m(self) -> NDArray[np.float64]:
        """(n,) radius around each task within which a UAV may hover to collect, m
        (0: above the task, the paper's model)."""
        return np.array([self.collection_radius_m if t.collection_radius_m is None
                         else t.collection_radius_m for t in self.tasks], dtype=float)

    @property
    def has_collection(self) -> bool:
        """Whether some task may be served from a hover point away from it."""
        return bool((self.collection_m > 0).any())

    @cached_property
    def tx_power_w(self) -> NDArray[np.float64]:
        """(n,) task transmit powers, W."""
        return np.array([t.tx_power_w for t in self.tasks], dtype=float)

    @cached_property
    def _sinr_radius_slant_m(self) -> NDArray[np.float64]:
        """(n,) radius at which each task's SINR meets the threshold, m (inf if none)."""
        if self.sinr_threshold_db is None:
            return np.full(self.n, math.inf)
        return physics.sinr_radius_m(
            tx_power_w=self.tx_power_w,
            gain_1m=self.channel.gain_1m,
            noise_w=self.channel.noise_w,
            interference_w=self.channel.interference_w,
            threshold_db=self.sinr_threshold_db,
        )

    # ----- pairwise quantities, for the pairs asked for ---------------------------
    def depot_distance_m(self, uav: NDArray[np.intp] | int, task: NDArray[np.intp] | int):
        """Horizontal distance from depot(s) ``uav`` to task(s) ``task`` (broadcast), m."""
        diff = self.depot_xy[uav] - self.task_xy[task]
        return np.hypot(diff[..., 0], diff[..., 1])

    def link_radius_m(self, uav: NDArray[np.intp] | int, task: NDArray[np.intp] | int):
        """Longest allowed leg into ``task`` for ``uav`` (broadcast), m.

        The minimum of ``comm_radius_m`` and the horizontal distance at which the
        task's SINR falls to ``sinr_threshold_db`` (contract "link", eq. 3-5, 15b).
        """
        slant = self._sinr_radius_slant_m[task]
        if self.channel.gain_form == "friis":
            radius = physics.horizontal_radius_m(slant, self.altitude_m[uav])
        else:
            radius = np.broadcast_to(slant, np.broadcast(np.asarray(uav), slant).shape)
        comm = math.inf if self.comm_radius_m is None else self.comm_radius_m
        return np.minimum(radius, comm)

    def covers(self, uav: NDArray[np.intp] | int, task: NDArray[np.intp] | int):
        """Whether ``uav`` may serve ``task`` under coverage (eq. 1, 15a), broadcast."""
        return within(self.depot_distance_m(uav, task), self.coverage_m[uav])


