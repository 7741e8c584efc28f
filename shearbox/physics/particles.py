"""Figures of the grains that several stages need, from plain numbers: the time scale of
a contact (what every time-step check measures against) and the height a packed specimen
takes in a box. Below the case (shearbox.model.case checks with them) and the cost estimate."""

from __future__ import annotations

import math


def contact_time_unit_s(m_min_kg: float, kn_n_per_m: float) -> float:
    """sqrt(m_min / kn) [s]: the time scale of the stiffest, lightest contact, which the
    time step is measured against (a binary contact of two smallest grains lasts
    pi sqrt(m_min / (2 kn)))."""
    return math.sqrt(m_min_kg / kn_n_per_m)


def dt_ratio(dt_s: float, m_min_kg: float, kn_n_per_m: float) -> float:
    """dt / sqrt(m_min / kn): the one formula behind every time-step check and table
    (docs/stability.md; each law record's stable_dt_ratio in shearbox.physics.laws holds the measured limit)."""
    return dt_s / contact_time_unit_s(m_min_kg, kn_n_per_m)


def mean_squared_diameter(d_min_m: float, d_max_m: float) -> float:
    """E[d^2] of diameters drawn uniformly from [d_min, d_max]: (a^2 + ab + b^2) / 3."""
    return (d_min_m ** 2 + d_min_m * d_max_m + d_max_m ** 2) / 3


#: the area fraction of a dense random packing of polydisperse discs (about 0.82-0.85): the
#: most a poured specimen reaches, so a check that the specimen fits the box before packing
#: refuses with it only a box too small for any packing (the paper's 2000 discs of 2-4 mm in
#: a 20 cm x 10 cm box need about 0.84 to fit); after packing the upper box walls are
#: raised where the real specimen is taller (geometry.assemble_shear_box). Not the height
#: estimate below: that is what the specimens do pack to, this the bound on it.
DENSE_RANDOM_AREA_FRACTION = 0.84

#: area fraction assumed for a packed specimen's height when none is given (the shipped
#: full-size specimens pack to about 0.75: n1500-s1 of maru2019_cs is 0.0731 m high). Only
#: the split height depends on it, and the atom count only where the specimen is too tall
#: for the box (2000 discs in the 10 cm box: 2629 estimated, 2625 assembled)
PACKED_AREA_FRACTION = 0.75


def packed_height_m(n_grains: int, width_m: float, d_min_m: float, d_max_m: float,
                    area_fraction: float = PACKED_AREA_FRACTION) -> float:
    """Height of ``n_grains`` uniform discs packed to ``area_fraction`` across ``width_m``."""
    return (n_grains * math.pi * mean_squared_diameter(d_min_m, d_max_m) / 4
            / (width_m * area_fraction))
