"""The dimensionless numbers that say whether a protocol setting should move the strength of
a quasi-static 2D granular test, and by about how much (no I/O).

* the inertial number I = gamma_dot d sqrt(rho / sigma): grain inertia against the
  confining stress; mu(I) of dense 2D discs (GDR MiDi 2004; da Cruz et al. 2005) rises
  from its quasi-static value by about b I, b of order 1, so I below 1e-3 is quasi-static;
* the stiffness number kappa = k_n / (sigma t) for a linear contact of a disc of thickness
  t (the stress over the contact stiffness per unit thickness is the typical overlap over
  the diameter, 1 / kappa); rigid-grain behaviour is reached for kappa of about 1e4 and
  above (Roux & Chevoir 2005; da Cruz et al. 2005);
* the damping number 2 h I sqrt(kappa): a contact dashpot of damping ratio h, driven at the
  shear's relative velocity between neighbours (gamma_dot d), over the contact force
  (sigma d t); the dashpot's share of a contact force.
"""

from __future__ import annotations

import math

#: the shear band the box's displacement is taken to be spread over, in median diameters
BAND_THICKNESS_D50 = 10.0


def shear_rate(velocity_m_s: float, d50_m: float,
               band_thickness_d50: float = BAND_THICKNESS_D50) -> float:
    """gamma_dot = V / (band_thickness_d50 d50): the box's velocity over a band of that many
    median diameters."""
    return abs(velocity_m_s) / (band_thickness_d50 * d50_m)


def inertial_number(velocity_m_s: float, d50_m: float, density_kg_m3: float, sigma_pa: float,
                    band_thickness_d50: float = BAND_THICKNESS_D50) -> float:
    """I = gamma_dot d50 sqrt(rho / sigma), with gamma_dot = V / (band_thickness_d50 d50)."""
    return (shear_rate(velocity_m_s, d50_m, band_thickness_d50) * d50_m
            * math.sqrt(density_kg_m3 / sigma_pa))


def stiffness_number(kn_n_per_m: float, sigma_pa: float, thickness_m: float) -> float:
    """kappa = k_n / (sigma t) for a linear normal contact."""
    return kn_n_per_m / (sigma_pa * thickness_m)


def damping_number(damping_ratio: float, inertial: float, stiffness: float) -> float:
    """2 h I sqrt(kappa): the dashpot force at the shear's relative velocity between
    neighbours over the contact force. With c = 2 h sqrt(m k_n), m = rho d^2 t (the disc's
    mass up to pi/4), a relative velocity gamma_dot d and a force sigma d t, the ratio is
    2 h gamma_dot d sqrt(rho d^2 t k_n) / (sigma d t) = 2 h I sqrt(kappa)."""
    return 2.0 * damping_ratio * inertial * math.sqrt(stiffness)
