"""What a study costs before it runs: atoms from the geometry, steps from the protocol,
and the time step's ratio to the smallest grain's contact time.

Why here: the atom count of a box was hard-coded in a bench script (and went stale when
the hard limit of the shear, hence the flanges, grew), and dt / sqrt(m_min/kn) was
computed in four places (case validation, the run diagnostics, the sweep table, bench
constants). Both are now computed here, from the same geometry code that builds the box
(shearbox.physics.geometry) and from one formula.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shearbox import units
from shearbox.physics import geometry, laws, particles, travel
from shearbox.model.case import Case, dt_stiffness
from shearbox.errors import ShearboxError
from shearbox.untrusted import shown



# --------------------------------------------------------------------------- time step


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
        return particles.dt_ratio(float(meta["dt_s"]), m_min, kn)
    except (KeyError, TypeError, ValueError, ZeroDivisionError):
        return math.nan


def case_contact_time_unit_s(case: Case) -> float:
    """sqrt(m_min / kn) of a case, kn as its time-step checks take it
    (:func:`shearbox.model.case.dt_stiffness`: the tangent stiffness at the largest working
    force under power15)."""
    m = case.model
    return particles.contact_time_unit_s(case.grain_mass(m.particles.d_min_m), dt_stiffness(case))


def case_dt_ratio(case: Case, dt_s: float | None = None) -> float:
    """dt / sqrt(m_min / kn) of a case (its own time step unless ``dt_s`` is given)."""
    dt = case.model.time.dt_s if dt_s is None else dt_s
    return dt / case_contact_time_unit_s(case)


# --------------------------------------------------------------------------- atoms

def box_atoms(case: Case, n_grains: int, height_m: float | None = None) -> int:
    """Atoms of the assembled shear box (grains + wall discs + plate), counted by the
    function that builds it (geometry.assemble_shear_box) around a stand-in specimen.

    The wall count depends on the specimen only through its height (where the specimen
    reaches higher than the box leaves room for, the walls are raised); ``height_m``
    defaults to Case.packed_height_m."""
    m = case.model
    top = case.packed_height_m(n_grains) if height_m is None else height_m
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


def study_atom_steps(case: Case, dt_s: float | None = None,
                     velocity_m_s: float | None = None, shear_m: float | None = None,
                     compaction_s: float | None = None) -> float:
    """Atom-steps of every test of a case (every law, size, seed and load) under its own
    protocol or the one given; the shear to the hard limit (its start-up ramp included)
    unless ``shear_m`` is given (the stop rule usually ends it earlier), the compaction to its time limit unless
    ``compaction_s`` is given. A law with [per_law] keys of its own costs its own steps."""
    m = case.model
    own = [law for law in m.study.laws if law in case.law_models]
    shared = len(m.study.laws) - len(own)
    total = _laws_atom_steps(case, shared, dt_s, velocity_m_s, shear_m, compaction_s) if shared else 0.0
    for law in own:
        total += _laws_atom_steps(case.for_law(law), 1, dt_s, velocity_m_s, shear_m, compaction_s)
    return float(total)


def _laws_atom_steps(case: Case, n_laws: int, dt_s: float | None, velocity_m_s: float | None,
                     shear_m: float | None, compaction_s: float | None) -> float:
    """Atom-steps of the tests of ``n_laws`` laws that run under ``case``'s settings."""
    m = case.model
    dt = dt_s if dt_s is not None else m.time.dt_s
    velocity = velocity_m_s if velocity_m_s is not None else m.shear.velocity_m_s
    step_m = velocity * dt
    # a ramped start-up runs (R - 1) / 2 steps longer, counted as the decks count them
    shear = shear_m if shear_m is not None else step_m * travel.steps_to_travel(
        m.shear.distance_m, step_m, travel.ramp_steps(m.shear.ramp_m, step_m))
    compact = compaction_s if compaction_s is not None else m.compaction.max_time_s
    per_size = {n: box_atoms(case, n) for n in m.study.sizes}
    repeats = n_laws * len(m.study.seeds) * len(m.study.normal_stresses_pa)
    return float(sum(repeats * test_cost(atoms, dt, velocity, shear, compact).atom_steps
                     for atoms in per_size.values()))


# --------------------------------------------------------------------------- estimate

#: a study estimated above this many core-hours is refused unless the user accepts its
#: cost (--accept-cost): 1.24 x the largest shipped sweep (the levers' 45 variants, 202
#: core-hours by this estimate) and 3.3 x the largest shipped case (maru2019_cs_n6000, 76;
#: the paper's own protocol, maru2019, 53), so that every shipped case and sweep runs as
#: it is and a slip that makes a study a hundred times dearer does not (docs/CONTRACTS.md,
#: "Cost")
COST_LIMIT_CORE_HOURS = 250.0


class CostError(ShearboxError, ValueError):
    """A study above the cost limit that the user has not accepted (one line)."""


@dataclass(frozen=True)
class StudyEstimate:
    """The most a study can cost: every specimen poured to packing.max_time_s, every test
    compacted to compaction.max_time_s and sheared to the hard limit shear.distance_m (the
    criteria and the stop rule usually end them earlier)."""

    pack_atom_steps: float
    test_atom_steps: float
    atom_steps_per_s: float
    specimens: int
    tests: int

    @property
    def atom_steps(self) -> float:
        return self.pack_atom_steps + self.test_atom_steps

    @property
    def core_hours(self) -> float:
        return self.atom_steps / self.atom_steps_per_s / 3600

    def line(self) -> str:
        return (f"estimated cost: at most {self.core_hours:.3g} core-hours "
                f"({self.atom_steps:.3g} atom-steps: {self.specimens} specimen(s) poured to "
                f"packing.max_time_s, {self.tests} test(s) compacted to compaction.max_time_s "
                f"and sheared to shear.distance_m, at {self.atom_steps_per_s / 1e6:g} M "
                f"atom-steps/s per core); limit {COST_LIMIT_CORE_HOURS:g} core-hours")


def pack_atoms(case: Case, n_grains: int) -> int:
    """Atoms of a pour: the grains and the container around their initial cloud (of
    packing.fill_fraction, as shearbox.run.deck builds it)."""
    m = case.model
    p = m.particles
    cloud = case.packed_height_m(n_grains, m.packing.fill_fraction)
    walls = geometry.packing_container(m.box.width_m, cloud + 2 * p.d_max_m,
                                       case.wall_disc_diameter_m)
    return n_grains + len(walls)


def study_estimate(case: Case) -> StudyEstimate:
    """The estimate of a whole study (:class:`StudyEstimate`), from its case alone: nothing
    is written or run."""
    m = case.model
    pack_steps = m.packing.max_time_s / case.packing_dt_s
    pack = sum(pack_atoms(case, s.n_particles) * pack_steps for s in case.specimens())
    return StudyEstimate(pack_atom_steps=float(pack), test_atom_steps=study_atom_steps(case),
                         atom_steps_per_s=case.engine.atom_steps_per_core_s,
                         specimens=len(case.specimens()), tests=len(case.tests()))


def check_cost(estimate: StudyEstimate, source: str, accept: bool) -> None:
    """Refuse (CostError) a study whose estimate is above :data:`COST_LIMIT_CORE_HOURS`
    unless ``accept`` (--accept-cost)."""
    if estimate.core_hours > COST_LIMIT_CORE_HOURS and not accept:
        raise CostError(
            f"{shown(source)}: the study may cost {estimate.core_hours:.3g} core-hours "
            f"({estimate.atom_steps:.3g} atom-steps), above the limit of "
            f"{COST_LIMIT_CORE_HOURS:g}: pass --accept-cost to run it anyway, or make it "
            "smaller (study.sizes, study.seeds, shear.velocity_m_s, shear.distance_m)")
