"""The dimensionless numbers against hand calculations at the study's protocol
(cases/maru2019_cs.toml: d 2-4 mm, so d50 = 3 mm; rho 2650 kg/m^3; k_n 1e8 N/m; t 1 cm;
h 0.215; V 5 mm/s)."""

import math

import pytest

from shearbox.physics import regimes

D50, RHO, KN, T, H = 3e-3, 2650.0, 1.0e8, 0.01, 0.215


def test_inertial_number_at_the_protocol():
    # gamma_dot = 5e-3 / (10 * 3e-3) = 1/6 per s; I = (1/6) 3e-3 sqrt(2650 / 1e5)
    assert regimes.shear_rate(5e-3, D50) == pytest.approx(1 / 6)
    assert regimes.inertial_number(5e-3, D50, RHO, 1e5) == pytest.approx(
        0.5e-3 * math.sqrt(0.0265), rel=1e-12)
    assert regimes.inertial_number(5e-3, D50, RHO, 1e5) == pytest.approx(8.1e-5, rel=0.01)
    # the direction of shear does not matter; four times the stress halves I
    assert regimes.inertial_number(-5e-3, D50, RHO, 4e5) == pytest.approx(
        regimes.inertial_number(5e-3, D50, RHO, 1e5) / 2)


def test_stiffness_number_at_100_and_400_kpa():
    assert regimes.stiffness_number(KN, 1e5, T) == pytest.approx(1e5)
    assert regimes.stiffness_number(KN, 4e5, T) == pytest.approx(2.5e4)


def test_damping_number_is_the_dashpot_share_of_a_contact_force():
    inertial = regimes.inertial_number(5e-3, D50, RHO, 1e5)
    kappa = regimes.stiffness_number(KN, 1e5, T)
    number = regimes.damping_number(H, inertial, kappa)
    # from its parts: c = 2 h sqrt(m k_n) with m = rho d^2 t, relative velocity
    # gamma_dot d, contact force sigma d t
    c = 2 * H * math.sqrt(RHO * D50 ** 2 * T * KN)
    by_hand = c * regimes.shear_rate(5e-3, D50) * D50 / (1e5 * D50 * T)
    assert number == pytest.approx(by_hand, rel=1e-12)
    assert number == pytest.approx(0.011, rel=0.05)
    # three times the velocity, three times the share
    fast = regimes.damping_number(H, regimes.inertial_number(15e-3, D50, RHO, 1e5), kappa)
    assert fast == pytest.approx(3 * number)
