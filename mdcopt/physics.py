"""Physical models of the paper, as pure functions of their parameters.

Two families live here:

* propulsion power of a rotary-wing UAV (Zeng, Xu, Zhang 2019, IEEE TWC, eq. (12)),
  which the paper quotes as its eq. (6) with two typos, and
* the task-to-UAV channel (paper eq. (3)): the SINR at a given distance and the
  distance at which the SINR falls to a threshold.

Each model has the physically sound form as the default and the paper's literal
form as an option; ``paper/formulation.md`` writes both down.
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import ArrayLike, NDArray

SPEED_OF_LIGHT_MPS = 299_792_458.0


def rotary_wing_power_w(
    speed_mps: ArrayLike,
    *,
    blade_profile_power_w: float,
    induced_power_w: float,
    tip_speed_mps: float,
    mean_induced_velocity_mps: float,
    fuselage_drag_ratio: float,
    air_density_kgpm3: float,
    rotor_solidity: float,
    rotor_disc_area_m2: float,
    form: str = "zeng2019",
) -> NDArray[np.float64]:
    """Propulsion power of a rotary-wing UAV in level flight, in W.

    Parameters
    ----------
    speed_mps
        Horizontal speed V (scalar or array), m/s.
    blade_profile_power_w, induced_power_w
        P0 and Pi, the blade-profile and induced power in hover, W.
    tip_speed_mps
        U_tip, the rotor blade tip speed, m/s.
    mean_induced_velocity_mps
        v0, the mean rotor induced velocity in hover, m/s.
    fuselage_drag_ratio, air_density_kgpm3, rotor_solidity, rotor_disc_area_m2
        d0, rho (kg/m^3), s and A (m^2).
    form
        ``"zeng2019"`` (default): Zeng et al. 2019 eq. (12),
        ``P0 (1 + 3V²/U_tip²) + Pi (sqrt(1 + V⁴/(4 v0⁴)) - V²/(2 v0²))^½ + ½ d0 rho s A V³``.
        ``"paper"``: the paper's eq. (6) as printed,
        ``P0 (1 + 3V²/U_tip) + Pi (1 + V²/(4 v0²) - sqrt(V²/(2 v0²)))^½ + ½ A d0 rho s V³``.

    Returns
    -------
    numpy.ndarray
        Power in W, the shape of ``speed_mps``.
    """
    v = np.asarray(speed_mps, dtype=float)
    v0 = mean_induced_velocity_mps
    parasite = (0.5 * fuselage_drag_ratio * air_density_kgpm3 * rotor_solidity
                * rotor_disc_area_m2 * v**3)
    if form == "zeng2019":
        profile = blade_profile_power_w * (1.0 + 3.0 * v**2 / tip_speed_mps**2)
        # sqrt(1 + x^2) - x loses all digits for large x; 1 / (sqrt(1 + x^2) + x) does not.
        x = v**2 / (2.0 * v0**2)
        induced = induced_power_w * np.sqrt(1.0 / (np.sqrt(1.0 + x**2) + x))
    elif form == "paper":
        profile = blade_profile_power_w * (1.0 + 3.0 * v**2 / tip_speed_mps)
        inner = 1.0 + v**2 / (4.0 * v0**2) - np.sqrt(v**2 / (2.0 * v0**2))
        induced = induced_power_w * np.sqrt(inner)
    else:
        raise ValueError(f"unknown rotary-wing power form {form!r}")
    return np.asarray(profile + induced + parasite, dtype=float)


def wavelength_m(carrier_hz: float) -> float:
    """Wavelength of a carrier frequency, in m."""
    return SPEED_OF_LIGHT_MPS / carrier_hz


def reference_gain(wavelength_m: float, antenna_gain: float, form: str = "friis") -> float:
    """Channel power gain at the reference distance of 1 m (dimensionless).

    Parameters
    ----------
    wavelength_m
        Carrier wavelength lambda, m.
    antenna_gain
        The paper's antenna coefficient G (linear, dimensionless).
    form
        ``"friis"`` (default): free-space path gain ``G (lambda / (4 pi))²``, below 1
        as a gain must be. ``"paper"``: the paper's ``4 pi / (lambda sqrt(G))``, which
        exceeds 1 at any practical carrier.
    """
    if form == "friis":
        return antenna_gain * (wavelength_m / (4.0 * math.pi)) ** 2
    if form == "paper":
        return 4.0 * math.pi / (wavelength_m * math.sqrt(antenna_gain))
    raise ValueError(f"unknown reference-gain form {form!r}")


def db_to_linear(value_db: float) -> float:
    """Convert a power ratio from dB to linear."""
    return 10.0 ** (value_db / 10.0)


def sinr(
    distance_m: ArrayLike,
    *,
    tx_power_w: ArrayLike,
    gain_1m: float,
    noise_w: float,
    interference_w: float,
) -> NDArray[np.float64]:
    """SINR (linear) of paper eq. (3) at a link distance: ``P g0 / d² / (I + sigma²)``."""
    d = np.asarray(distance_m, dtype=float)
    p = np.asarray(tx_power_w, dtype=float)
    with np.errstate(divide="ignore"):
        return np.asarray(p * gain_1m / d**2 / (interference_w + noise_w), dtype=float)


def sinr_radius_m(
    *,
    tx_power_w: ArrayLike,
    gain_1m: float,
    noise_w: float,
    interference_w: float,
    threshold_db: float,
) -> NDArray[np.float64]:
    """Link distance at which the SINR of eq. (3) falls to ``threshold_db``, in m.

    Solves ``P g0 / d² / (I + sigma²) = Phi_th`` for d. With no noise and no
    interference the radius is infinite.
    """
    p = np.asarray(tx_power_w, dtype=float)
    denominator = (interference_w + noise_w) * db_to_linear(threshold_db)
    if denominator == 0.0:
        return np.full(p.shape, math.inf)
    return np.asarray(np.sqrt(p * gain_1m / denominator), dtype=float)


def horizontal_radius_m(slant_radius_m: ArrayLike, altitude_m: ArrayLike) -> NDArray[np.float64]:
    """Horizontal distance that keeps the slant distance within ``slant_radius_m``.

    A UAV at altitude h is at slant distance sqrt(d² + h²) from a task at sea level
    and horizontal distance d. Where even d = 0 is too far, the result is -inf: no
    leg of any length satisfies the limit.
    """
    r = np.asarray(slant_radius_m, dtype=float)
    h = np.asarray(altitude_m, dtype=float)
    squared = r**2 - h**2
    with np.errstate(invalid="ignore"):
        return np.asarray(np.where(squared >= 0.0, np.sqrt(np.maximum(squared, 0.0)), -np.inf))
