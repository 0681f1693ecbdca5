"""Physics against hand-computed values."""

import math

import numpy as np
import pytest

from mdcopt import physics
from mdcopt.instance import Channel, Instance, RotaryWingEnergy, Task, Uav

ZENG = dict(blade_profile_power_w=79.86, induced_power_w=88.63, tip_speed_mps=120.0,
            mean_induced_velocity_mps=4.03, fuselage_drag_ratio=0.6, air_density_kgpm3=1.225,
            rotor_solidity=0.05, rotor_disc_area_m2=0.503)


def test_rotary_wing_power_matches_zeng_2019():
    # P(0) = P0 + Pi = 79.86 + 88.63; P(25) = 249.0 W as Zeng et al. report.
    assert physics.rotary_wing_power_w(0.0, **ZENG) == pytest.approx(168.49, abs=1e-9)
    assert physics.rotary_wing_power_w(25.0, **ZENG) == pytest.approx(249.0, abs=0.1)


def test_rotary_wing_power_paper_literal_form():
    # By hand: 79.86 (1 + 3*625/120) = 1327.67; 88.63 sqrt(1 + 9.62077 - 4.38652) = 221.30;
    # parasite 0.5*0.6*1.225*0.05*0.503*25^3 = 144.42; total 1693.39 W.
    assert physics.rotary_wing_power_w(25.0, form="paper", **ZENG) == pytest.approx(
        1693.39, abs=0.05)
    assert physics.rotary_wing_power_w(0.0, form="paper", **ZENG) == pytest.approx(168.49)


def test_rotary_wing_energy_model_uses_p_of_v_and_p_of_zero():
    model = RotaryWingEnergy()
    assert model.hover_power_at_w() == pytest.approx(168.49)
    assert model.fly_power_at_w(25.0) == pytest.approx(249.0, abs=0.1)


def test_induced_power_is_stable_at_high_speed():
    # sqrt(1 + x^2) - x cancels catastrophically; the stable form must stay positive.
    p = physics.rotary_wing_power_w(np.array([1e3, 1e5]), **ZENG)
    assert np.all(np.isfinite(p)) and np.all(p > 0)


def test_reference_gain_forms():
    lam = 4 * math.pi  # makes lambda / (4 pi) = 1
    assert physics.reference_gain(lam, 1e-4, "friis") == pytest.approx(1e-4)
    assert physics.reference_gain(lam, 1e-4, "paper") == pytest.approx(100.0)
    # At 2.4 GHz the paper's gain exceeds 1, the Friis gain is about -40 dB.
    lam24 = physics.wavelength_m(2.4e9)
    assert physics.reference_gain(lam24, 1.0, "paper") > 1
    assert 10 * math.log10(physics.reference_gain(lam24, 1.0, "friis")) == pytest.approx(
        -40.05, abs=0.01)


def test_sinr_radius_by_hand():
    # P g0 / d^2 / N = Phi: 0.1 * 1e-4 / d^2 / 1e-12 = 1 (0 dB) -> d = sqrt(1e7) = 3162.28 m.
    r = physics.sinr_radius_m(tx_power_w=0.1, gain_1m=1e-4, noise_w=1e-12,
                              interference_w=0.0, threshold_db=0.0)
    assert r == pytest.approx(3162.2777, abs=1e-3)
    # 10 dB more threshold shortens the radius by sqrt(10).
    r10 = physics.sinr_radius_m(tx_power_w=0.1, gain_1m=1e-4, noise_w=0.5e-12,
                                interference_w=0.5e-12, threshold_db=10.0)
    assert r10 == pytest.approx(1000.0, abs=1e-6)
    assert physics.sinr(r10, tx_power_w=0.1, gain_1m=1e-4, noise_w=1e-12,
                        interference_w=0.0) == pytest.approx(10.0)


def test_sinr_radius_infinite_without_noise():
    r = physics.sinr_radius_m(tx_power_w=0.1, gain_1m=1e-4, noise_w=0.0, interference_w=0.0,
                              threshold_db=5.0)
    assert math.isinf(r)


def test_link_radius_of_instance_both_forms():
    task = Task("T1", 0.0, 0.0, 0.0)
    uav = Uav("U1", 0.0, 0.0, altitude_m=20.0)
    friis = Instance("f", (uav,), (task,), sinr_threshold_db=0.0,
                     channel=Channel(4 * math.pi, 1e-4, 1e-12, 0.0, "friis"))
    # Slant 3162.2777 m at 20 m altitude: horizontal sqrt(1e7 - 400).
    assert friis.link_radius_m(0, 0) == pytest.approx(math.sqrt(1e7 - 400.0))
    paper = Instance("p", (uav,), (task,), sinr_threshold_db=0.0, comm_radius_m=900.0,
                     channel=Channel(4 * math.pi, 1e-4, 1e-12, 0.0, "paper"))
    # Paper gain 100 -> radius sqrt(1e13) m, far above the 900 m communication radius.
    assert paper.link_radius_m(0, 0) == pytest.approx(900.0)


def test_horizontal_radius_below_altitude_is_unreachable():
    assert physics.horizontal_radius_m(10.0, 20.0) == -math.inf
    assert physics.horizontal_radius_m(25.0, 20.0) == pytest.approx(15.0)
