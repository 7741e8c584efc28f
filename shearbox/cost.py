"""What a study costs before it runs: atoms from the geometry, steps from the protocol,
and the time step's ratio to the smallest grain's contact time.

Why here: the atom count of a box was hard-coded in a bench script (and went stale when
the hard limit of the shear, hence the flanges, grew), and dt / sqrt(m_min/kn) was
computed in four places (case validation, the run diagnostics, the sweep table, bench
constants). Both are now computed here, from the same geometry code that builds the box
(shearbox.geometry) and from one formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from shearbox import geometry, laws, units

if TYPE_CHECKING:      # case imports this module: no import of case at run time here
    from shearbox.case import Case


# --------------------------------------------------------------------------- time step


def contact_time_unit_s(m_min_kg: float, kn_n_per_m: float) -> float:
    """sqrt(m_min / kn) [s]: the time scale of the stiffest, lightest contact, which the
    time step is measured against (a binary contact of two smallest grains lasts
    pi sqrt(m_min / (2 kn)))."""
    return math.sqrt(m_min_kg / kn_n_per_m)


def dt_ratio(dt_s: float, m_min_kg: float, kn_n_per_m: float) -> float:
    """dt / sqrt(m_min / kn): the one formula behind every time-step check and table
    (docs/stability.md; each law record's stable_dt_ratio in shearbox.laws holds the measured limit)."""
    return dt_s / contact_time_unit_s(m_min_kg, kn_n_per_m)


def disc_mass(diameter_m: float, density_kg_m3: float, thickness_m: float) -> float:
    return units.disc_mass(diameter_m, density_kg_m3, thickness_m)


def record_dt_ratio(meta: dict) -> float:
    """dt / sqrt(m_min / kn) of one test from its record (test.json keys). Under
    normal_reading "power15" kn is the tangent stiffness at the test's own working force
    sigma d50 t (laws.tangent_stiffness). NaN where the record lacks a figure."""
    try:
        m_min = disc_mass(float(meta["d_min_m"]), float(meta["grain_density_kg_m3"]),
                          float(meta["thickness_m"]))
        reading = (meta.get("contact") or {}).get("normal_reading", "linear")
        force = (float(meta["sigma_pa"]) * float(meta["d50_m"]) * float(meta["thickness_m"])
                 if reading == "power15" else None)
        kn = laws.tangent_stiffness(float(meta["kn_n_per_m"]), reading, force)
        return dt_ratio(float(meta["dt_s"]), m_min, kn)
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        return math.nan


def case_contact_time_unit_s(case: "Case") -> float:
    """sqrt(m_min / kn) of a case, kn as its time-step checks take it
    (:func:`shearbox.case.dt_stiffness`: the tangent stiffness at the largest working
    force under power15)."""
    from shearbox.case import dt_stiffness
    m = case.model
    return contact_time_unit_s(case.grain_mass(m.particles.d_min_m), dt_stiffness(case))


def case_dt_ratio(case: "Case", dt_s: float | None = None) -> float:
    """dt / sqrt(m_min / kn) of a case (its own time step unless ``dt_s`` is given)."""
    dt = case.model.time.dt_s if dt_s is None else dt_s
    return dt / case_contact_time_unit_s(case)


# --------------------------------------------------------------------------- atoms

#: area fraction assumed for a packed specimen's height when none is given (the shipped
#: full-size specimens pack to about 0.75: n1500-s1 of maru2019_cs is 0.0731 m high). Only
#: the split height depends on it, and the atom count only where the specimen is too tall
#: for the box (2000 discs in the 10 cm box: 2629 estimated, 2625 assembled)
PACKED_AREA_FRACTION = 0.75


def specimen_height_m(case: "Case", n_grains: int,
                      area_fraction: float = PACKED_AREA_FRACTION) -> float:
    """Height of a packed specimen of ``n_grains`` in the case's box: the grains' mean
    area (uniform diameters: E[d²] = (a² + ab + b²)/3) over the width and the area
    fraction."""
    p, width = case.model.particles, case.model.box.width_m
    mean_d2 = (p.d_min_m ** 2 + p.d_min_m * p.d_max_m + p.d_max_m ** 2) / 3
    return n_grains * math.pi * mean_d2 / 4 / (width * area_fraction)


def box_atoms(case: "Case", n_grains: int, height_m: float | None = None) -> int:
    """Atoms of the assembled shear box (grains + wall discs + plate), counted by the
    function that builds it (geometry.assemble_shear_box) around a stand-in specimen.

    The wall count depends on the specimen only through its height (where the specimen
    reaches higher than the box leaves room for, the walls are raised); ``height_m``
    defaults to :func:`specimen_height_m`."""
    m = case.model
    top = specimen_height_m(case, n_grains) if height_m is None else height_m
    d = m.particles.d_max_m
    stand_in = geometry.Atoms(type=np.array([geometry.GRAIN]), diameter=np.array([d]),
                              x=np.array([0.5 * m.box.width_m]), y=np.array([top - d / 2]))
    atoms, _ = geometry.assemble_shear_box(
        stand_in, m.box.width_m, m.box.height_m, case.wall_disc_diameter_m, d,
        m.box.split_fraction, case.flange_length_m, case.plate_gap_m, m.shear.distance_m)
    return n_grains + len(atoms) - 1


# --------------------------------------------------------------------------- steps


@dataclass(frozen=True)
class TestCost:
    """Atom-steps of one test: compaction and a shear of ``shear_m`` at ``velocity``."""

    atoms: int
    dt_s: float
    compaction_steps: float
    shear_steps: float

    @property
    def steps(self) -> float:
        return self.compaction_steps + self.shear_steps

    @property
    def atom_steps(self) -> float:
        return self.atoms * self.steps

    def hours(self, atom_steps_per_s: float) -> float:
        """Wall hours of one core at a measured throughput (atom-steps per second)."""
        return self.atom_steps / atom_steps_per_s / 3600


def test_cost(atoms: int, dt_s: float, velocity_m_s: float, shear_m: float,
              compaction_s: float) -> TestCost:
    """Steps are simulated time over dt: the shear lasts shear_m / V, the compaction as
    long as it takes to settle (``compaction_s``, measured or its limit)."""
    return TestCost(atoms, dt_s, compaction_s / dt_s, shear_m / (velocity_m_s * dt_s))


def study_atom_steps(case: "Case", dt_s: float | None = None,
                     velocity_m_s: float | None = None, shear_m: float | None = None,
                     compaction_s: float | None = None) -> float:
    """Atom-steps of every test of a case (every law, size, seed and load) under its own
    protocol or the one given; the shear to the hard limit unless ``shear_m`` is given
    (the stop rule usually ends it earlier), the compaction to its time limit unless
    ``compaction_s`` is given."""
    m = case.model
    dt = dt_s if dt_s is not None else m.time.dt_s
    velocity = velocity_m_s if velocity_m_s is not None else m.shear.velocity_m_s
    shear = shear_m if shear_m is not None else m.shear.distance_m
    compact = compaction_s if compaction_s is not None else m.compaction.max_time_s
    per_size = {n: box_atoms(case, n) for n in m.study.sizes}
    repeats = len(m.study.laws) * len(m.study.seeds) * len(m.study.normal_stresses_pa)
    return float(sum(repeats * test_cost(atoms, dt, velocity, shear, compact).atom_steps
                     for atoms in per_size.values()))
