"""Load and validate a case file (TOML) -> a frozen :class:`Case`, all in SI.

A case file describes a *study*: the product sizes x normal stresses x laws x seeds.
Every table and key has a default taken from the paper (Maru & Yoshida 2019, Tables 1-2,
converted to SI; see docs/method.md), so a case file only states what it changes.

Quantities are plain numbers in the SI unit their name carries (``width_m = 0.2``) or
strings with a unit (``width_m = "20 cm"``). Unknown keys, wrong types or units,
non-positive values and impossible geometry are refused with one line naming the file,
the field, the value and the reason (:class:`CaseError`); so is a contact key that acts
under none of the study's laws (each law's record in shearbox.physics.laws says which act under
it). A time step beyond the largest stable ratio the stability map measured for a law of
the study (its record's ``stable_dt_ratio``, docs/stability.md), or beyond the damped
stability limit, is a warning (:class:`TimeStepWarning`), and refused past
``HARD_DT_RATIO`` unless ``time.allow_unstable_dt = true``.

A law may set its own contact, time step and shear (``[per_law.<law>]``, dotted keys as a
sweep's variants write them): Hertz/Mindlin needs half the spring law's step, and the
distance law's force depends on its step, so one study of every law needs a step per
law. Each such law's tests run under the study with those keys set
(:meth:`Case.for_law`), checked as a case of its own; the specimens and loads stay the
study's.
"""

from __future__ import annotations

import copy
import fnmatch
import hashlib
import json
import math
import tomllib
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any, Literal

from pydantic import (BaseModel, BeforeValidator, ConfigDict, Field, ValidationError,
                      model_validator)

from shearbox import engines, paths, units
from shearbox.physics import laws, particles
from shearbox.errors import MissingFileError, ShearboxError
from shearbox.untrusted import control_characters, shown
from shearbox.physics.laws import LAW_ORDER, MASS_OPTIONS, tangent_stiffness

# --- time step limits -------------------------------------------------------------
# A warning is given above the largest ratio at which a law of the study passed every
# check of the stability map (its record's stable_dt_ratio, docs/stability.md).
#: dt / sqrt(m_min / kn) above which the case is refused unless allow_unstable_dt.
#: The paper's own setting (dt 1e-6 s, 1 cm thick discs of 2 mm) gives 1.1 and must be
#: allowed. A lone grain on a heavy wall (m_eff = m) goes unstable under velocity Verlet
#: at omega dt = 2, i.e. at this ratio = 2.0: beyond it even an isolated contact blows up.
HARD_DT_RATIO = 2.0

#: frames of the visual output when output.visual_every_m is not given (10 s at 25/s)
VISUAL_FRAMES = 250

#: the tables a law may set for itself ([per_law.<law>]). The specimen (box, particles,
#: packing), the loads and the compaction's criteria are the study's, so that every law
#: is compacted and sheared from the same packed specimens under the same loads
PER_LAW_TABLES = ("contact", "time", "shear")


# --- plausibility bounds ----------------------------------------------------------
# Every physical quantity of a case has a range outside which it is a slip (of unit, of
# decimal point, of key) rather than a study; each bound and its reason is in
# docs/CONTRACTS.md ("Plausibility bounds"). Relative bounds are computed from the case.
#: grain diameters [m]: from fine sand (below 10 um adhesion, not modelled, dominates) to
#: boulders
GRAIN_DIAMETER_M = (1e-5, 1.0)
#: largest d_max / d_min of the uniform distribution
MAX_DIAMETER_SPREAD = 10.0
#: discs per specimen
GRAINS = (10, 1_000_000)
#: solid density [kg/m^3]: from light polymers to the densest metals (osmium 22 590)
DENSITY_KG_M3 = (100.0, 25_000.0)
#: disc thickness in largest diameters
THICKNESS_D_MAX = (0.01, 100.0)
#: box width in largest diameters (the box is also at least 10 d_max wide)
MAX_WIDTH_D_MAX = 10_000.0
#: box height over the height the largest specimen needs (see _check_geometry)
MAX_HEIGHT_ROOM = 10.0
#: the wall discs' diameter, at least this share of d_min (at most d_min)
MIN_WALL_DISC_D_MIN = 0.05
#: the plate's end gap, at least this share of d_min (below d_min / 2)
MIN_PLATE_GAP_D_MIN = 0.01
#: wall disc mass over the largest grain's
WALL_MASS_FACTOR = (1.0, 1e6)
#: the mean contact overlap, at most this share of d_min
MAX_OVERLAP_D_MIN = 0.05
#: ks / kn
STIFFNESS_RATIO = (1e-3, 1.0)
#: Coulomb coefficient (tan 84 deg)
MAX_FRICTION = 10.0
#: the distance law's xi (ten times the paper's 2)
MAX_XI = 20.0
#: every damping ratio
MAX_DAMPING_RATIO = 10.0
#: gravity [m/s^2]
GRAVITY_M_S2 = (0.1, 100.0)
#: the initial cloud's area fraction (random sequential placement of discs jams at 0.547)
FILL_FRACTION = (0.05, 0.5)
#: a settling criterion's KE per grain / (m50 g d50)
KE_RATIO = (1e-9, 0.1)
#: dt / sqrt(m_min / kn), at least this
MIN_DT_RATIO = 1e-3
#: steps of one stage, and any step interval: LAMMPS's `run N` and `every` take a 32-bit int
MAX_RUN_STEPS = 2**31 - 1
#: segments of a shear (the stop rule runs between two)
MAX_SEGMENTS = 10_000
#: frames of snapshots or visual output of one shear
MAX_FRAMES = 10_000
#: the inertial number at the largest velocity and smallest stress (GDR MiDi: quasi-static
#: below 1e-3, dense flow up to 0.1), shear band BAND_D50 d50 thick
MAX_INERTIAL_NUMBER = 0.1
BAND_D50 = 10.0
#: the compaction's load ramp, at least this many steps
MIN_RAMP_STEPS = 100
#: the compaction's averaging window, at least this many steps
MIN_WINDOW_STEPS = 10
#: the stop rule's relative tolerances (tau_trend, tau_se_fraction), at most
MAX_TAU_TOLERANCE = 1.0
#: the stop rule's height_trend_d50, at most
MAX_HEIGHT_TREND_D50 = 10.0


class CaseError(ShearboxError, ValueError):
    """A bad case file: one line with file, field, value and reason."""

    def __init__(self, file: str | Path, field: str, value: Any, reason: str):
        self.file, self.field, self.value, self.reason = str(file), field, value, reason
        # the file name as one printable line (a name may hold a line break)
        super().__init__(f"{shown(str(file))}: {field} = {value!r}: {reason}")


class TimeStepWarning(UserWarning):
    """The time step is beyond the stability figures (but below the hard limit)."""


def _quantity(kind: str):
    return BeforeValidator(lambda v: units.parse_quantity(v, kind))


Length = Annotated[float, _quantity("length"), Field(gt=0, allow_inf_nan=False)]
Stress = Annotated[float, _quantity("stress"), Field(gt=0, allow_inf_nan=False)]
Stiffness = Annotated[float, _quantity("stiffness"), Field(gt=0, allow_inf_nan=False)]
Density = Annotated[float, _quantity("density"), Field(gt=0, allow_inf_nan=False)]
Time = Annotated[float, _quantity("time"), Field(gt=0, allow_inf_nan=False)]
Velocity = Annotated[float, _quantity("velocity"), Field(gt=0, allow_inf_nan=False)]
Acceleration = Annotated[float, _quantity("acceleration"), Field(gt=0, allow_inf_nan=False)]
Force = Annotated[float, _quantity("force"), Field(ge=0, allow_inf_nan=False)]
PositiveForce = Annotated[float, _quantity("force"), Field(gt=0, allow_inf_nan=False)]
Fraction = Annotated[float, Field(gt=0, lt=1, strict=False, allow_inf_nan=False)]
Ratio = Annotated[float, Field(ge=0, allow_inf_nan=False)]
PositiveRatio = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Steps = Annotated[int, Field(gt=0, strict=True)]
#: a law's name: one of the records of shearbox.physics.laws.LAWS
LawName = Literal[LAW_ORDER]


class _Table(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def _study_name(value: Any) -> Any:
    """The study name is a folder name (runs/<name>): one path component, printable."""
    if isinstance(value, str):
        if found := control_characters(value):
            raise ValueError(f"holds {', '.join(found)}; the name becomes the folder "
                             "runs/<name>: use printable characters")
        if not value.strip() or value in (".", "..") or "/" in value or "\\" in value:
            raise ValueError("the name becomes the folder runs/<name>: it must be one "
                             "folder name (not empty, '.' or '..', no '/' or '\\')")
    return value


class StudyTable(_Table):
    name: Annotated[str, BeforeValidator(_study_name)] = "study"
    description: str = ""
    sizes: list[Steps] = Field(default=[1500, 2000], min_length=1)
    normal_stresses_pa: list[Stress] = Field(default=[1e5, 2e5, 3e5, 4e5], min_length=1)
    laws: list[LawName] = Field(default=["spring", "distance"], min_length=1)
    seeds: list[Annotated[int, Field(ge=0, strict=True)]] = Field(default=[1], min_length=1)


class BoxTable(_Table):
    width_m: Length = 0.20            # bottom width (paper Table 2: 20 cm)
    height_m: Length = 0.10           # box height (paper Table 2, "depth": 10 cm)
    split_fraction: Fraction = 0.5    # split height / packed specimen height
    wall_disc_diameter_m: Length | None = None   # default d_min / 2
    plate_gap_m: Length | None = None            # plate end gap; default d_min / 4
    flange_margin_m: Length | None = None        # flange = shear distance + this; default d_max
    wall_mass_factor: PositiveRatio = 100.0      # box wall disc mass / largest grain mass
    # "smooth": the box's vertical side walls are frictionless in compaction and shear
    # (their contacts carry no tangential force; bottom, flanges and plate stay rough);
    # gran/distance laws only (spring, distance, spring_literal)
    side_walls: Literal["rough", "smooth"] = "rough"
    plate_mass_kg: Annotated[float, _quantity("mass"), Field(gt=0, allow_inf_nan=False)] | None = None
    # total plate mass; default: one layer of grains across the width, (W/d50) m(d50)


class ParticlesTable(_Table):
    d_min_m: Length = 0.002
    d_max_m: Length = 0.004
    distribution: Literal["uniform"] = "uniform"   # diameters uniform in [d_min, d_max]
    density_kg_m3: Density = 2650.0
    thickness_m: Length = 0.01        # disc thickness: NOT stated in the paper (1 cm assumed)


class ContactTable(_Table):
    """The contact parameters. ``normal_reading`` says how the paper's stiffnesses are read
    by the gran/distance laws (spring, distance, spring_literal; shearbox.physics.laws):

    * "linear" (default): f_n = k_n δ; kn_n_per_m, ks_n_per_m in N/m (Table 1's
      1.0e6 N/cm = 1.0e8 N/m, 2.5e5 N/cm = 2.5e7 N/m; units such as "1e6 N/cm" convert).
    * "power15": f_n = k_n δ^1.5 and the spring law's tangential stiffness 1.5 k_s δ^0.5;
      kn_n_per_m, ks_n_per_m are then read in N/m^1.5, as plain numbers (a unit string is
      refused): Table 1's 1.0e6 N/cm^1.5 = 1.0e6 x 100^1.5 = 1.0e9 N/m^1.5 and 2.5e5
      N/cm^1.5 = 2.5e8 N/m^1.5, which are the defaults under this reading. Time-step checks
      use the tangent stiffness 1.5 k_n^(2/3) F^(1/3) at the working force F = sigma_max
      d50 t.

    hertz_mindlin (its own Hertzian reading, matched to kn, ks in N/m at the working force)
    and spring_builtin (pair granular's linear hooke) refuse "power15": a case that lists
    either of them (study.laws or packing.law) with it is refused.
    """

    kn_n_per_m: Stiffness = 1.0e8     # Table 1: 1.0e6 N/cm (power15: 1.0e9 N/m^1.5)
    ks_n_per_m: Stiffness = 2.5e7     # Table 1: 2.5e5 N/cm (power15: 2.5e8 N/m^1.5)
    mu: Ratio = 0.51                  # Table 1 (tan 27 deg)
    mass: Literal["neighbor", "reduced"] = "neighbor"   # distance only
    xi: Ratio = 2.0                   # distance only: coefficient of m v / dt (paper: 2)
    cohesion_n: Force = 0.0           # the paper's C (zero throughout)
    # hertz_mindlin: stiffness matched at this contact force; default sigma * d50 * t
    hertz_working_force_n: PositiveForce | None = None
    hertz_reference_radius_m: Length | None = None    # default d50 / 2
    normal_reading: Literal["linear", "power15"] = "linear"

    @model_validator(mode="before")
    @classmethod
    def _power15_stiffness(cls, data: Any) -> Any:
        """Under power15: the paper's stiffnesses in N/m^1.5 as defaults; no unit strings
        (the unit table converts N/cm, not N/cm^1.5)."""
        if not isinstance(data, dict) or data.get("normal_reading") != "power15":
            return data
        data = dict(data)
        for key, paper in (("kn_n_per_m", 1.0e9), ("ks_n_per_m", 2.5e8)):
            value = data.setdefault(key, paper)
            if isinstance(value, str):
                raise ValueError(
                    f"{key} = {value!r}: under normal_reading 'power15' it is read in "
                    "N/m^1.5 and must be a plain number (the paper's 1e6 N/cm^1.5 is "
                    "1e9 N/m^1.5)")
        return data


class PackingTable(_Table):
    law: LawName = "spring"
    damping_ratio: Ratio = 1.0        # Table 1: h while pouring
    gravity_m_s2: Acceleration = 9.81
    dt_s: Time | None = None          # default: time.dt_s
    # kn and ks while pouring, as a fraction of [contact]'s: gravity overlaps a contact by
    # ~2e-7 d (1/16: ~3e-6 d), so the pour is in the rigid-grain limit at either stiffness,
    # and a softer contact takes a longer step (1/16: 4x; docs/method.md, bench/packing_speed.py)
    stiffness_scale: PositiveRatio = 1.0
    # the pour's own normal reading and stiffnesses (None: [contact]'s), so that a study
    # under another reading can shear the very specimens a linear study pours: the normal
    # reading as a lever. stiffness_scale multiplies these too. Under power15 they are
    # read in N/m^1.5, as plain numbers
    normal_reading: Literal["linear", "power15"] | None = None
    kn_n_per_m: Stiffness | None = None
    ks_n_per_m: Stiffness | None = None
    fill_fraction: Fraction = 0.40    # area fraction of the random initial cloud
    ke_ratio: PositiveRatio = 1e-4    # settled: KE per grain / (m50 g d50) below this ...
    min_time_s: Time = 0.05           # ... after at least this long ...
    max_time_s: Time = 2.0            # ... or give up (stage fails) after this long
    check_every_steps: Steps = 1000
    # MPI ranks the pour runs on: part of the specimen, since another domain decomposition
    # sums the forces in another order and so pours another (equally valid) packing; one
    # rank by default, the pour being cheap (docs/performance.md)
    np_ranks: Annotated[int, Field(ge=1, le=64)] = 1

    @model_validator(mode="before")
    @classmethod
    def _power15_numbers(cls, data: Any) -> Any:
        """A pour under power15 takes its stiffnesses as plain numbers in N/m^1.5 (the unit
        table converts N/cm, not N/cm^1.5)."""
        if isinstance(data, dict) and data.get("normal_reading") == "power15":
            for key in ("kn_n_per_m", "ks_n_per_m"):
                if isinstance(data.get(key), str):
                    raise ValueError(f"{key} = {data[key]!r}: under normal_reading 'power15' "
                                     "it is read in N/m^1.5 and must be a plain number")
        return data


class CompactionTable(_Table):
    # Table 1: h otherwise. Compaction and shear run one pair style, whose dashpots take
    # shear.damping_ratio; this one must equal it where it is set (refused otherwise)
    damping_ratio: Ratio = 0.215
    force_tolerance: Fraction = 0.01  # |plate contact force / (sigma W t) - 1| below this
    plate_speed_m_s: Velocity = 1e-4  # |mean plate speed over the window| below this
    # KE per grain / (m50 g d50) below this; loose on purpose: caged grains (rattlers)
    # roll without loss and keep ~1e-4 of it; the force and the plate carry the criterion
    ke_ratio: PositiveRatio = 1e-3
    ramp_time_s: Time = 0.005         # the plate load grows linearly from 0 over this time
    min_time_s: Time = 0.01
    max_time_s: Time = 1.0
    window_s: Time = 0.002            # criteria use the means over this window


class ShearTable(_Table):
    """The shear stage and its stop rule (docs/analysis.md, "Stop rule").

    The shear runs in segments of ``segment_m``; after each one shearbox reads the series
    and stops when the rule is met. ``distance_m`` is the hard limit: the box (its flanges)
    is built for it, so where the rule stops never changes the specimen."""

    damping_ratio: Ratio = 0.215
    # the tangential dashpot's own damping ratio h_s in compaction and shear; unset, h_s is
    # damping_ratio (the paper's one h for both dashpots). 0 takes the tangential dashpot
    # out, which tells how much of a rate effect it carries (docs/speed_accuracy.md)
    tangential_damping_ratio: Ratio | None = None
    velocity_m_s: Velocity = 1.0e-3   # Table 1: 1 mm/s
    # the box's start-up: unset, the lower half starts at velocity_m_s at once (the
    # paper's); set, it starts from rest and its velocity rises linearly to velocity_m_s
    # over this much of its travel, which tells whether the shock of a sudden start
    # carries a rate effect (docs/speed_accuracy.md)
    ramp_m: Length | None = None
    distance_m: Length = 0.015        # the largest shear displacement (hard limit)
    # "critical_state": stop once the peak has been passed and a critical-state window
    # recorded (below); "distance": always shear to distance_m
    stop: Literal["critical_state", "distance"] = "critical_state"
    segment_m: Length = 0.0005        # the rule is checked after every segment of this length
    min_distance_m: Length = 0.005    # never stop before this displacement
    # the smoothed tau must have stayed below its maximum for this distance ...
    post_peak_m: Length = 0.003
    # ... and the critical-state window (the last window_fraction of the shear, at least
    # window_m long) must show no trend and a precise mean:
    window_fraction: Fraction = 0.5
    window_m: Length = 0.003
    # the 90 % interval of tau's least-squares change over the window lies within
    # +-tau_trend x its mean (a change of that size is excluded at one-sided 95 %)
    tau_trend: PositiveRatio = 0.05
    # standard error of the window's mean tau <= tau_se_fraction x the mean
    tau_se_fraction: PositiveRatio = 0.03
    # |least-squares change of the plate height over the window| <= height_trend_d50 x d50
    height_trend_d50: PositiveRatio = 0.1


class TimeTable(_Table):
    dt_s: Time = 1.0e-6               # Table 1
    allow_unstable_dt: bool = False


class OutputTable(_Table):
    record_every_steps: Steps = 1000  # rows of compact.csv / shear.csv
    snapshots: bool = False           # OVITO-readable dumps (dump custom)
    snapshot_every_steps: Steps = 100000
    keep_final_data: bool = True      # write sheared.data at the end of the shear
    # pictures and films (docs/visualise.md): the shear of the tests whose id matches one
    # of these globs writes per-atom frames (with each disc's accumulated rotation) and
    # per-contact normal forces into tests/<id>/visual/, one file per frame
    visual_tests: list[Annotated[str, Field(min_length=1)]] = []
    visual_every_m: Length | None = None   # shear displacement between frames;
    # default: shear.distance_m / VISUAL_FRAMES (a 10 s film at 25 frames/s)


class EngineTable(_Table):
    """The DEM engine (docs/engines.md; shearbox/engines/): "lammps" (lmp_shearbox, every
    law) or "liggghts" (Debian's liggghts: spring as its hooke/stiffness + tangential
    history, and hertz_mindlin as its hertz + tangential history). The names and the
    default are the registry's (shearbox.engines.names() and default(); a test holds them
    equal)."""

    name: Literal["lammps", "liggghts"] = "lammps"


class CaseModel(_Table):
    engine: EngineTable = EngineTable()
    study: StudyTable = StudyTable()
    box: BoxTable = BoxTable()
    particles: ParticlesTable = ParticlesTable()
    contact: ContactTable = ContactTable()
    packing: PackingTable = PackingTable()
    compaction: CompactionTable = CompactionTable()
    shear: ShearTable = ShearTable()
    time: TimeTable = TimeTable()
    output: OutputTable = OutputTable()


# --- resolved objects ------------------------------------------------------------
@dataclass(frozen=True)
class SpecimenSpec:
    specimen_id: str
    n_particles: int
    seed: int


@dataclass(frozen=True)
class TestSpec:
    test_id: str
    specimen: SpecimenSpec
    law: str
    sigma_pa: float


def specimen_id(n: int, seed: int) -> str:
    return f"n{n}-s{seed}"


def test_id(n: int, seed: int, law: str, sigma_pa: float) -> str:
    return specimen_test_id(specimen_id(n, seed), law, sigma_pa)


def specimen_test_id(specimen: str, law: str, sigma_pa: float) -> str:
    """The id of the test of specimen ``specimen`` under ``law`` at ``sigma_pa``."""
    return f"{specimen}-{law}-{sigma_pa / 1e3:g}kpa"


@dataclass(frozen=True)
class Case:
    """A validated study. ``model`` holds every table with defaults filled in."""

    model: CaseModel
    source: str                      # the file it came from (for messages)
    warnings: tuple[str, ...] = ()
    #: the keys a law sets for itself ([per_law.<law>]: dotted key -> SI value), and the
    #: validated model each such law's tests run under (:meth:`for_law`)
    per_law: dict[str, dict[str, Any]] = field(default_factory=dict)
    law_models: dict[str, CaseModel] = field(default_factory=dict)

    def for_law(self, law: str) -> "Case":
        """The case a test of ``law`` runs under: the study's, with the law's own
        [per_law] keys set where it has them (the study itself otherwise)."""
        if law not in self.law_models:
            return self
        return Case(model=self.law_models[law], source=self.source)

    @property
    def engine(self) -> engines.Engine:
        """The engine the case runs on (its [engine] name; shearbox.engines)."""
        return engines.get(self.model.engine.name)

    # derived figures (all SI)
    @property
    def d50_m(self) -> float:
        p = self.model.particles
        return 0.5 * (p.d_min_m + p.d_max_m)

    @property
    def wall_disc_diameter_m(self) -> float:
        b, p = self.model.box, self.model.particles
        return b.wall_disc_diameter_m if b.wall_disc_diameter_m is not None else 0.5 * p.d_min_m

    @property
    def plate_gap_m(self) -> float:
        b, p = self.model.box, self.model.particles
        return b.plate_gap_m if b.plate_gap_m is not None else 0.25 * p.d_min_m

    @property
    def flange_length_m(self) -> float:
        b, p = self.model.box, self.model.particles
        margin = b.flange_margin_m if b.flange_margin_m is not None else p.d_max_m
        return self.model.shear.distance_m + margin

    @property
    def plate_mass_kg(self) -> float:
        b = self.model.box
        if b.plate_mass_kg is not None:
            return b.plate_mass_kg
        return b.width_m / self.d50_m * self.grain_mass(self.d50_m)

    @property
    def packing_dt_s(self) -> float:
        return self.model.packing.dt_s or self.model.time.dt_s

    def packed_height_m(self, n_grains: int,
                        area_fraction: float = particles.PACKED_AREA_FRACTION) -> float:
        """Height of a specimen of ``n_grains`` packed to ``area_fraction`` in this box
        (the estimate used where the packed specimen is not at hand: the cost, the checks)."""
        p = self.model.particles
        return particles.packed_height_m(n_grains, self.model.box.width_m, p.d_min_m, p.d_max_m,
                                         area_fraction)

    def wall_areal_density(self) -> float:
        """Mass per disc area of the wall discs [kg/m^2]: each weighs wall_mass_factor
        times the largest grain."""
        m_wall = self.model.box.wall_mass_factor * self.grain_mass(self.model.particles.d_max_m)
        return m_wall / units.disc_area(self.wall_disc_diameter_m)

    def grain_mass(self, diameter_m: float) -> float:
        p = self.model.particles
        return units.disc_mass(diameter_m, p.density_kg_m3, p.thickness_m)

    def specimens(self) -> list[SpecimenSpec]:
        s = self.model.study
        return [SpecimenSpec(specimen_id(n, seed), n, seed) for n in s.sizes for seed in s.seeds]

    def tests(self) -> list[TestSpec]:
        s = self.model.study
        out = []
        for spec in self.specimens():
            for law in s.laws:
                for sigma in s.normal_stresses_pa:
                    out.append(TestSpec(test_id(spec.n_particles, spec.seed, law, sigma),
                                        spec, law, sigma))
        return out

    def visual(self, test_id: str) -> bool:
        """Whether the case asks for the visual frames of this test (output.visual_tests)."""
        return any(fnmatch.fnmatchcase(test_id, p) for p in self.model.output.visual_tests)

    def to_dict(self, keep: frozenset = frozenset()) -> dict:
        """The resolved case (case.json). The keys of :data:`ADDED_LATER` that hold their
        default are left out, except those in ``keep``."""
        data = self.model.model_dump(mode="json")
        if data["engine"] == EngineTable().model_dump(mode="json"):
            # the default engine is left out, so that the resolved case (case.json) and
            # its digest of every LAMMPS study stay what they were before [engine] existed
            del data["engine"]
        for (table, key), default in ADDED_LATER.items():
            if (table, key) not in keep and data.get(table, {}).get(key) == default:
                del data[table][key]
        if self.per_law:
            # only where a law sets keys of its own: every study before them keeps its digest
            data["per_law"] = {law: dict(sorted(keys.items()))
                               for law, keys in self.per_law.items()}
        return data

    def digest(self, keep: frozenset = frozenset()) -> str:
        text = json.dumps(self.to_dict(keep), sort_keys=True)
        return hashlib.sha256(text.encode()).hexdigest()

    def accepted_digests(self) -> set[str]:
        """The digests under which a run folder holds this study: with each key added later
        left out or written at its default (a folder made while such a key was written
        whatever its value has it in its case.json)."""
        keys = list(ADDED_LATER)
        return {self.digest(frozenset(k for i, k in enumerate(keys) if mask >> i & 1))
                for mask in range(2 ** len(keys))}


#: keys added after run folders existed, left out of the resolved case (case.json) and its
#: digest while they hold their default (which is what the older folders ran), so that
#: those folders stay the same study (box.side_walls was written for a while: folders of
#: that time are accepted too, Case.accepted_digests)
ADDED_LATER: dict[tuple[str, str], object] = {("packing", "stiffness_scale"): 1.0,
                                              ("box", "side_walls"): "rough",
                                              ("shear", "tangential_damping_ratio"): None,
                                              ("shear", "ramp_m"): None,
                                              ("packing", "normal_reading"): None,
                                              ("packing", "kn_n_per_m"): None,
                                              ("packing", "ks_n_per_m"): None}


def working_force_n(case: Case) -> float:
    """The largest working contact force of the study, sigma_max d50 t [N]: where the
    tangent stiffness of the power15 reading is taken for the time-step checks."""
    m = case.model
    return max(m.study.normal_stresses_pa) * case.d50_m * m.particles.thickness_m


def pour_contact(case: Case) -> tuple[float, float, str]:
    """The pour's k_n, k_s and normal reading: the packing table's own where it sets them,
    else [contact]'s, times packing.stiffness_scale."""
    c, p = case.model.contact, case.model.packing
    kn = p.kn_n_per_m if p.kn_n_per_m is not None else c.kn_n_per_m
    ks = p.ks_n_per_m if p.ks_n_per_m is not None else c.ks_n_per_m
    return (p.stiffness_scale * kn, p.stiffness_scale * ks,
            p.normal_reading or c.normal_reading)


def normal_contact(case: Case, pour: bool = False) -> tuple[float, str]:
    """k_n and the normal reading of the tests' contact, or with ``pour`` of the pour's
    (:func:`pour_contact`)."""
    if pour:
        kn, _, reading = pour_contact(case)
        return kn, reading
    return case.model.contact.kn_n_per_m, case.model.contact.normal_reading


def dt_stiffness(case: Case, pour: bool = False) -> float:
    """The normal stiffness the time-step checks use [N/m]: k_n (linear), or under
    power15 the tangent stiffness 1.5 k_n^(2/3) F^(1/3) at :func:`working_force_n`;
    ``pour``: the pour's (:func:`pour_contact`)."""
    kn, reading = normal_contact(case, pour)
    force = working_force_n(case) if reading == "power15" else None
    return tangent_stiffness(kn, reading, force)


def dt_figures(dt_s: float, m_min_kg: float, kn: float) -> dict[str, float]:
    """Stability figures of a time step: dt / sqrt(m_min/kn), and the duration of a
    binary contact of two smallest grains (m_eff = m_min/2), pi sqrt(m_eff/kn), in steps.
    kn: the normal stiffness in N/m (under power15 the tangent stiffness, :func:`dt_stiffness`)."""
    ratio = particles.dt_ratio(dt_s, m_min_kg, kn)
    duration = math.pi * math.sqrt(0.5 * m_min_kg / kn)
    return {"dt_ratio": ratio, "contact_steps": duration / dt_s, "contact_duration_s": duration}


def _format_pydantic(error: ValidationError, source: str, raw: dict,
                     law_keys: tuple[str, dict] | None = None) -> str:
    """One line for every field pydantic refused; ``law_keys`` (law, its [per_law] keys):
    a refused key of those is named as the law's own."""
    parts = []
    for item in error.errors():
        loc = ".".join(str(x) for x in item["loc"])
        if law_keys is not None and loc in law_keys[1]:
            loc = f"per_law.{law_keys[0]}.{loc}"
        value = item.get("input")
        reason = item["msg"]
        if item["type"] == "extra_forbidden":
            reason = "unknown key"
        elif reason.startswith("Value error, "):
            reason = reason[len("Value error, "):]
        reason = reason.replace("Input should be", "must be")
        parts.append(f"{loc} = {value!r}: {reason}")
    return f"{source}: " + "; ".join(parts)


class _PydanticCaseError(CaseError):
    def __init__(self, message: str):
        ValueError.__init__(self, message)


def _given(raw: Any, dotted: str, index: int | None = None, default: Any = None) -> Any:
    """The value as the case file wrote it ("100 mPa"), for messages; ``default`` (the SI
    value) where the file did not give it."""
    value = raw
    for key in dotted.split("."):
        if not isinstance(value, dict) or key not in value:
            return default
        value = value[key]
    if index is not None:
        return value[index] if isinstance(value, list) and index < len(value) else default
    return value


def flatten(table: dict, prefix: str = "") -> dict[str, Any]:
    """A nested case table as dotted keys (``{"shear": {"velocity_m_s": x}}`` ->
    ``{"shear.velocity_m_s": x}``). TOML writes a dotted key either bare (a nested table)
    or quoted (``"time.dt_s"``, one key holding a dot); both give the same key here. Case
    files hold no table as a value, so every nested table is a path."""
    out: dict[str, Any] = {}
    for key, value in table.items():
        dotted = f"{prefix}.{key}" if prefix else str(key)
        if isinstance(value, dict):
            out.update(flatten(value, dotted))
        else:
            out[dotted] = value
    return out


def contact_overlap_m(case: Case, force_n: float, pour: bool = False) -> float:
    """The overlap of one contact carrying ``force_n`` [m] under the case's normal law:
    f / k_n (linear; also hertz_mindlin, whose stiffness is matched to k_n at the working
    force), (f / k_n)^(2/3) under power15; ``pour``: under the pour's (:func:`pour_contact`)."""
    kn, reading = normal_contact(case, pour)
    ratio = force_n / kn
    return ratio ** (2.0 / 3.0) if reading == "power15" else ratio


def self_weight_stress_pa(case: Case, n_grains: int) -> float:
    """The weight of a specimen of ``n_grains`` per unit of the box's width and the discs'
    thickness, rho g A / W [Pa]: what the grains alone press on the bottom."""
    p, b = case.model.particles, case.model.box
    area = n_grains * math.pi * particles.mean_squared_diameter(p.d_min_m, p.d_max_m) / 4.0
    return p.density_kg_m3 * case.model.packing.gravity_m_s2 * area / b.width_m


def _outside(value: float, low: float, high: float) -> bool:
    return not low <= value <= high


def _refuser(source: str, raw: Any):
    """A CaseError for ``field`` (item ``index`` of a list), naming the value as written."""
    def refuse(field: str, value: Any, reason: str, index: int | None = None):
        name = field if index is None else f"{field}.{index}"
        raise CaseError(source, name, _given(raw, field, index, value), reason)
    return refuse


def _check_ranges(case: Case, raw: Any) -> None:
    """The absolute plausibility ranges (docs/CONTRACTS.md, "Plausibility bounds"), before
    any figure is computed from the case (a power of 1e300 would overflow)."""
    m, src = case.model, case.source
    p, b, c = m.particles, m.box, m.contact
    s, st, out = m.study, m.shear, m.output

    refuse = _refuser(src, raw)

    # --- absolute ranges
    for i, n in enumerate(s.sizes):
        if _outside(n, *GRAINS):
            refuse("study.sizes", n, f"outside {GRAINS[0]}-{GRAINS[1]:,} discs: fewer is no "
                   "granular specimen; more takes minutes to set up in Python and thousands "
                   "of core-hours to shear", i)
    for field in ("d_min_m", "d_max_m"):
        if _outside(getattr(p, field), *GRAIN_DIAMETER_M):
            refuse(f"particles.{field}", getattr(p, field),
                   f"outside {GRAIN_DIAMETER_M[0]:g}-{GRAIN_DIAMETER_M[1]:g} m: grains from "
                   "fine sand to boulders (a unit slip? a plain number is read in metres)")
    if p.d_max_m > MAX_DIAMETER_SPREAD * p.d_min_m:
        refuse("particles.d_max_m", p.d_max_m,
               f"more than {MAX_DIAMETER_SPREAD:g} x particles.d_min_m = {p.d_min_m:g} m: the "
               "smallest grains, which set the time step, would pass through the gaps "
               "between the largest")
    if _outside(p.density_kg_m3, *DENSITY_KG_M3):
        refuse("particles.density_kg_m3", p.density_kg_m3,
               f"outside {DENSITY_KG_M3[0]:g}-{DENSITY_KG_M3[1]:g} kg/m^3, the densities of "
               "solids (a unit slip? 2.65 g/cm3 is 2650 kg/m^3)")
    if _outside(b.wall_mass_factor, *WALL_MASS_FACTOR):
        refuse("box.wall_mass_factor", b.wall_mass_factor,
               f"outside {WALL_MASS_FACTOR[0]:g}-{WALL_MASS_FACTOR[1]:g}: lighter wall discs "
               "than the grains fall outside the time-step checks (made on the grains); "
               "heavier than 1e6 changes nothing")
    if c.ks_n_per_m < STIFFNESS_RATIO[0] * c.kn_n_per_m or c.ks_n_per_m > STIFFNESS_RATIO[1] * c.kn_n_per_m:
        refuse("contact.ks_n_per_m", c.ks_n_per_m,
               f"ks / kn = {c.ks_n_per_m / c.kn_n_per_m:.3g} is outside "
               f"{STIFFNESS_RATIO[0]:g}-{STIFFNESS_RATIO[1]:g}: a tangential spring stiffer "
               "than the normal one has no elastic counterpart and escapes the time-step "
               "checks (made on kn); a thousand times softer carries no load")
    if c.mu > MAX_FRICTION:
        refuse("contact.mu", c.mu, f"above {MAX_FRICTION:g} (tan 84 deg): the Coulomb limit "
               "would never act (a percentage? 0.51 is tan 27 deg)")
    if c.xi > MAX_XI:
        refuse("contact.xi", c.xi, f"above {MAX_XI:g}, ten times the paper's 2")
    # compaction and shear run one pair style (shearbox.run.deck.test_contact_spec), whose
    # dashpots take shear.damping_ratio: a compaction ratio of its own would be ignored
    compaction_h, shear_h = m.compaction.damping_ratio, st.damping_ratio
    if compaction_h != CompactionTable().damping_ratio and compaction_h != shear_h:
        refuse("compaction.damping_ratio", compaction_h,
               f"differs from shear.damping_ratio = {shear_h:g}: compaction and shear run one "
               "pair style, whose dashpots take shear.damping_ratio (set that, for both)")
    for field, h in (("packing.damping_ratio", m.packing.damping_ratio),
                     ("compaction.damping_ratio", m.compaction.damping_ratio),
                     ("shear.damping_ratio", st.damping_ratio),
                     ("shear.tangential_damping_ratio", st.tangential_damping_ratio or 0.0)):
        if h > MAX_DAMPING_RATIO:
            refuse(field, h, f"above {MAX_DAMPING_RATIO:g}: ten times critical damping "
                   "(a percentage? the paper's h is 0.215)")
    if _outside(m.packing.gravity_m_s2, *GRAVITY_M_S2):
        refuse("packing.gravity_m_s2", m.packing.gravity_m_s2,
               f"outside {GRAVITY_M_S2[0]:g}-{GRAVITY_M_S2[1]:g} m/s^2, a hundredth of g to "
               "ten g (a unit slip? 981 is g in cm/s^2)")
    if _outside(m.packing.fill_fraction, *FILL_FRACTION):
        refuse("packing.fill_fraction", m.packing.fill_fraction,
               f"outside {FILL_FRACTION[0]:g}-{FILL_FRACTION[1]:g}: random placement of "
               "discs jams near 0.55 (the cloud then grows by retries), and a sparser cloud "
               "falls many times its packed height")
    for field, value in (("packing.ke_ratio", m.packing.ke_ratio),
                         ("compaction.ke_ratio", m.compaction.ke_ratio)):
        if _outside(value, *KE_RATIO):
            refuse(field, value, f"outside {KE_RATIO[0]:g}-{KE_RATIO[1]:g}: a grain at rest "
                   "keeps ~1e-4 m50 g d50 of kinetic energy (rattlers), and 0.1 is a grain "
                   "that can still hop a tenth of its diameter")
    for field, value, limit in (("shear.tau_trend", st.tau_trend, MAX_TAU_TOLERANCE),
                                ("shear.tau_se_fraction", st.tau_se_fraction, MAX_TAU_TOLERANCE),
                                ("shear.height_trend_d50", st.height_trend_d50, MAX_HEIGHT_TREND_D50)):
        if value > limit:
            refuse(field, value, f"above {limit:g}: a tolerance this wide accepts any series "
                   "as a critical state")
    for field, value in (("output.record_every_steps", out.record_every_steps),
                         ("output.snapshot_every_steps", out.snapshot_every_steps),
                         ("packing.check_every_steps", m.packing.check_every_steps)):
        if value > MAX_RUN_STEPS:
            refuse(field, value, f"above {MAX_RUN_STEPS} steps, the largest interval LAMMPS "
                   "takes (a 32-bit integer)")


def _check_bounds(case: Case, raw: Any) -> None:
    """The plausibility bounds computed from the case (docs/CONTRACTS.md), once every value
    is inside its absolute range (:func:`_check_ranges`) and the time step below the hard
    limit: every figure formed here is finite."""
    m, src = case.model, case.source
    p, b, c = m.particles, m.box, m.contact
    s, st, out = m.study, m.shear, m.output

    refuse = _refuser(src, raw)

    d_min, d_max, d50 = p.d_min_m, p.d_max_m, case.d50_m
    if _outside(p.thickness_m, THICKNESS_D_MAX[0] * d_max, THICKNESS_D_MAX[1] * d_max):
        refuse("particles.thickness_m", p.thickness_m,
               f"outside {THICKNESS_D_MAX[0]:g}-{THICKNESS_D_MAX[1]:g} x d_max = "
               f"{THICKNESS_D_MAX[0] * d_max:g}-{THICKNESS_D_MAX[1] * d_max:g} m (a unit slip?)")
    if b.width_m > MAX_WIDTH_D_MAX * d_max:
        refuse("box.width_m", b.width_m, f"wider than {MAX_WIDTH_D_MAX:g} largest diameters "
               f"({MAX_WIDTH_D_MAX * d_max:g} m; a unit slip?)")
    split = min(b.split_fraction, 1.0 - b.split_fraction)
    for i, n in enumerate(s.sizes):
        height = case.packed_height_m(n)
        if split * height < d_max:
            refuse("study.sizes", n,
                   f"{n} discs make a specimen about {height:.3g} m high in the "
                   f"{b.width_m:g} m wide box; the box half on each side of the split "
                   f"(box.split_fraction = {b.split_fraction:g}) must hold at least one "
                   f"largest grain ({d_max:g} m)", i)
    n_max = max(s.sizes)
    room = (particles.packed_height_m(n_max, b.width_m, d_min, d_max,
                                      particles.DENSE_RANDOM_AREA_FRACTION)
            + d_max + case.wall_disc_diameter_m)
    if b.height_m > MAX_HEIGHT_ROOM * room:
        refuse("box.height_m", b.height_m,
               f"more than {MAX_HEIGHT_ROOM:g} x the {room:.3g} m that {n_max} discs and the "
               "plate need: its walls would cost more atoms than the specimen (a unit slip?)")
    if b.wall_disc_diameter_m is not None and b.wall_disc_diameter_m < MIN_WALL_DISC_D_MIN * d_min:
        refuse("box.wall_disc_diameter_m", b.wall_disc_diameter_m,
               f"below {MIN_WALL_DISC_D_MIN:g} d_min = {MIN_WALL_DISC_D_MIN * d_min:g} m: the "
               "walls' atoms grow as 1/diameter and a wall of such discs is a smooth plane")
    if b.plate_gap_m is not None and b.plate_gap_m < MIN_PLATE_GAP_D_MIN * d_min:
        refuse("box.plate_gap_m", b.plate_gap_m,
               f"below {MIN_PLATE_GAP_D_MIN:g} d_min = {MIN_PLATE_GAP_D_MIN * d_min:g} m: the "
               "plate's end discs would touch the side walls at the slightest tilt")
    if b.flange_margin_m is not None and _outside(b.flange_margin_m, 0.5 * d_min, b.width_m):
        refuse("box.flange_margin_m", b.flange_margin_m,
               f"outside d_min / 2 = {0.5 * d_min:g} m to the box width {b.width_m:g} m: at "
               "the hard limit a shorter flange lets a small grain out; a longer one adds "
               "atoms and no containment")
    force_min = min(s.normal_stresses_pa) * d50 * p.thickness_m
    overlap_limit = MAX_OVERLAP_D_MIN * d_min
    weight = self_weight_stress_pa(case, n_max)
    for i, sigma in enumerate(s.normal_stresses_pa):
        if sigma < weight:
            refuse("study.normal_stresses_pa", sigma,
                   f"{sigma:g} Pa is below the specimen's own weight per width, "
                   f"rho g A / W = {weight:.3g} Pa ({n_max} discs): the shear plane would "
                   "carry the grains' weight, not sigma (units are case-sensitive: mPa is "
                   "1e-3 Pa, MPa 1e6 Pa)", i)
        overlap = contact_overlap_m(case, sigma * d50 * p.thickness_m)
        if overlap > overlap_limit:
            refuse("study.normal_stresses_pa", sigma,
                   f"at {sigma:g} Pa a contact carries sigma d50 t = "
                   f"{sigma * d50 * p.thickness_m:.3g} N and overlaps {overlap / d_min:.3g} "
                   f"d_min under kn = {c.kn_n_per_m:g}, above {MAX_OVERLAP_D_MIN:g} d_min: "
                   "soft-contact DEM needs small overlaps (raise contact.kn_n_per_m or lower "
                   "the stress)", i)
    for field, force in (("contact.cohesion_n", c.cohesion_n),
                         ("contact.hertz_working_force_n", c.hertz_working_force_n)):
        if force is not None and contact_overlap_m(case, force) > overlap_limit:
            refuse(field, force, f"a contact carrying it overlaps "
                   f"{contact_overlap_m(case, force) / d_min:.3g} d_min, above "
                   f"{MAX_OVERLAP_D_MIN:g} d_min")
    if c.hertz_working_force_n is not None and c.hertz_working_force_n < 1e-3 * force_min:
        refuse("contact.hertz_working_force_n", c.hertz_working_force_n,
               f"below 1e-3 of the smallest working force sigma_min d50 t = {force_min:.3g} N: "
               "the stiffness matched there describes another test")
    if c.hertz_reference_radius_m is not None and _outside(c.hertz_reference_radius_m,
                                                           0.5 * d_min, 0.5 * d_max):
        refuse("contact.hertz_reference_radius_m", c.hertz_reference_radius_m,
               f"outside the grains' radii {0.5 * d_min:g}-{0.5 * d_max:g} m")
    gravity_force = weight * d50 * p.thickness_m
    scale = m.packing.stiffness_scale
    if contact_overlap_m(case, gravity_force, pour=True) > overlap_limit:
        field, value = (("packing.kn_n_per_m", m.packing.kn_n_per_m)
                        if m.packing.kn_n_per_m is not None else ("packing.stiffness_scale", scale))
        refuse(field, value,
               f"the specimen's weight on its bottom contacts ({gravity_force:.3g} N) would "
               f"overlap them {contact_overlap_m(case, gravity_force, pour=True) / d_min:.3g} "
               f"d_min under the pour's stiffness, above {MAX_OVERLAP_D_MIN:g} d_min")
    m_min = case.grain_mass(d_min)
    stiffness = dt_stiffness(case)
    for field, dt, k in (("time.dt_s", m.time.dt_s, stiffness),
                         ("packing.dt_s", case.packing_dt_s, dt_stiffness(case, pour=True))):
        ratio = particles.dt_ratio(dt, m_min, k)
        if ratio < MIN_DT_RATIO:
            refuse(field, dt, f"dt / sqrt(m_min / kn) = {ratio:.3g}, below {MIN_DT_RATIO:g}: "
                   f"a thousand steps and more per unit of the contact's time "
                   f"({particles.contact_time_unit_s(m_min, k):.3g} s) buy no accuracy (a unit slip?)")
    if b.plate_mass_kg is not None:
        height = case.packed_height_m(n_max)
        # the plate on the specimen: a mass on a spring of k W / h (W/d50 columns of h/d50
        # contacts); it must follow the dilation faster than the box moves one d50
        reach = d50 / (2.0 * math.pi * st.velocity_m_s)
        heaviest = reach * reach * stiffness * b.width_m / height
        if _outside(b.plate_mass_kg, m_min, heaviest):
            refuse("box.plate_mass_kg", b.plate_mass_kg,
                   f"outside {m_min:.3g}-{heaviest:.3g} kg: lighter than the smallest grain, "
                   "its contacts escape the time-step checks; heavier, its period on the "
                   "specimen is longer than the shear takes to move one d50")
    dt = m.time.dt_s
    step_m = st.velocity_m_s * dt
    stages = (("packing.max_time_s", m.packing.max_time_s, m.packing.max_time_s / case.packing_dt_s),
              ("compaction.max_time_s", m.compaction.max_time_s, m.compaction.max_time_s / dt),
              ("shear.velocity_m_s", st.velocity_m_s, st.distance_m / step_m))
    for field, value, steps in stages:
        if steps > MAX_RUN_STEPS:
            refuse(field, value, f"the stage would run {steps:.3g} steps (at dt = "
                   f"{dt if field != 'packing.max_time_s' else case.packing_dt_s:g} s), more "
                   f"than LAMMPS's largest run of {MAX_RUN_STEPS} (a unit slip?)")
    inertial = st.velocity_m_s / BAND_D50 * math.sqrt(p.density_kg_m3 / min(s.normal_stresses_pa))
    if inertial > MAX_INERTIAL_NUMBER:
        refuse("shear.velocity_m_s", st.velocity_m_s,
               f"inertial number I = V / ({BAND_D50:g} d50) d50 sqrt(rho / sigma_min) = "
               f"{inertial:.3g}, above {MAX_INERTIAL_NUMBER:g}: a granular flow, not a "
               "quasi-static shear test")
    if m.packing.check_every_steps > m.packing.max_time_s / case.packing_dt_s:
        refuse("packing.check_every_steps", m.packing.check_every_steps,
               f"more than the {m.packing.max_time_s / case.packing_dt_s:.3g} steps of the "
               "whole pour (packing.max_time_s / dt): the criterion would never be checked")
    c_steps = m.compaction.max_time_s / dt
    if m.compaction.ramp_time_s < MIN_RAMP_STEPS * dt:
        refuse("compaction.ramp_time_s", m.compaction.ramp_time_s,
               f"shorter than {MIN_RAMP_STEPS} steps ({MIN_RAMP_STEPS * dt:g} s): the load "
               "would strike the plate at once")
    if _outside(m.compaction.window_s, MIN_WINDOW_STEPS * dt, m.compaction.max_time_s):
        refuse("compaction.window_s", m.compaction.window_s,
               f"outside {MIN_WINDOW_STEPS} steps ({MIN_WINDOW_STEPS * dt:g} s) to "
               f"compaction.max_time_s = {m.compaction.max_time_s:g} s: the criteria are "
               "means over it")
    if m.compaction.plate_speed_m_s > st.velocity_m_s:
        refuse("compaction.plate_speed_m_s", m.compaction.plate_speed_m_s,
               f"above the shear velocity {st.velocity_m_s:g} m/s: a plate still moving that "
               "fast is not at rest")
    if st.ramp_m is not None and st.ramp_m >= min(st.min_distance_m, st.distance_m):
        refuse("shear.ramp_m", st.ramp_m,
               f"not shorter than shear.min_distance_m = {st.min_distance_m:g} m (or "
               "shear.distance_m): the stop rule would judge a box still speeding up")
    segment_m = min(st.segment_m, st.distance_m)
    if st.distance_m / segment_m > MAX_SEGMENTS:
        refuse("shear.segment_m", st.segment_m,
               f"{st.distance_m / segment_m:.3g} segments to shear.distance_m, more than "
               f"{MAX_SEGMENTS:,}: the stop rule runs between two")
    segment_steps = segment_m / step_m
    if out.record_every_steps > segment_steps:
        refuse("output.record_every_steps", out.record_every_steps,
               f"more than the {segment_steps:.3g} steps of a shear segment "
               f"(min(shear.segment_m, shear.distance_m) / (V dt)): the stop rule would "
               "see no new record")
    if out.record_every_steps > c_steps:
        refuse("output.record_every_steps", out.record_every_steps,
               f"more than the {c_steps:.3g} steps of the compaction (compaction.max_time_s / "
               "dt): compact.csv would hold no record")
    shear_steps = st.distance_m / step_m
    if out.snapshots and shear_steps / out.snapshot_every_steps > MAX_FRAMES:
        refuse("output.snapshot_every_steps", out.snapshot_every_steps,
               f"{shear_steps / out.snapshot_every_steps:.3g} snapshots of the shear, more "
               f"than {MAX_FRAMES:,} (each a file of every atom)")
    if out.visual_every_m is not None and _outside(out.visual_every_m,
                                                   st.distance_m / MAX_FRAMES, st.distance_m):
        refuse("output.visual_every_m", out.visual_every_m,
               f"outside shear.distance_m / {MAX_FRAMES:,} to shear.distance_m "
               f"({st.distance_m / MAX_FRAMES:g}-{st.distance_m:g} m): more frames than "
               f"{MAX_FRAMES:,}, or none")


def _check_geometry(case: Case) -> None:
    m, src = case.model, case.source
    p, b = m.particles, m.box
    if p.d_min_m > p.d_max_m:
        raise CaseError(src, "particles.d_min_m", p.d_min_m,
                        f"larger than particles.d_max_m = {p.d_max_m!r}")
    if b.width_m < 10 * p.d_max_m:
        raise CaseError(src, "box.width_m", b.width_m,
                        f"the box is narrower than 10 largest diameters (10 x {p.d_max_m:g} m)")
    if case.wall_disc_diameter_m > p.d_min_m:
        raise CaseError(src, "box.wall_disc_diameter_m", case.wall_disc_diameter_m,
                        f"wall discs must not be larger than the smallest grain ({p.d_min_m:g} m)")
    if case.plate_gap_m >= 0.5 * p.d_min_m:
        raise CaseError(src, "box.plate_gap_m", case.plate_gap_m,
                        f"the plate's end gap must be below d_min/2 = {0.5 * p.d_min_m:g} m "
                        "so that no grain escapes past the plate")
    sh = m.shear
    for name in (("min_distance_m", "window_m", "post_peak_m")
                 if sh.stop == "critical_state" else ()):
        if getattr(sh, name) > sh.distance_m:
            raise CaseError(src, f"shear.{name}", getattr(sh, name),
                            f"longer than the hard limit shear.distance_m = {sh.distance_m!r}")
    if m.shear.distance_m > 0.5 * b.width_m:
        raise CaseError(src, "shear.distance_m", m.shear.distance_m,
                        f"more than half the box width ({0.5 * b.width_m:g} m)")
    # do the largest specimens fit?
    n_max = max(m.study.sizes)
    height = particles.packed_height_m(n_max, b.width_m, p.d_min_m, p.d_max_m,
                                       particles.DENSE_RANDOM_AREA_FRACTION)
    room = height + p.d_max_m + case.wall_disc_diameter_m
    if room > b.height_m:
        raise CaseError(src, "box.height_m", b.height_m,
                        f"{n_max} discs of {p.d_min_m:g}-{p.d_max_m:g} m need about "
                        f"{height:.4g} m of height in a {b.width_m:g} m wide box (area fraction "
                        f"{particles.DENSE_RANDOM_AREA_FRACTION}), plus room for the plate: the discs cannot fit")
    if m.packing.min_time_s >= m.packing.max_time_s:
        raise CaseError(src, "packing.min_time_s", m.packing.min_time_s,
                        f"not below packing.max_time_s = {m.packing.max_time_s!r}")
    if m.compaction.min_time_s >= m.compaction.max_time_s:
        raise CaseError(src, "compaction.min_time_s", m.compaction.min_time_s,
                        f"not below compaction.max_time_s = {m.compaction.max_time_s!r}")
    if m.compaction.ramp_time_s >= m.compaction.min_time_s:
        raise CaseError(src, "compaction.ramp_time_s", m.compaction.ramp_time_s,
                        f"not below compaction.min_time_s = {m.compaction.min_time_s!r}")
    if len(set(m.study.sizes)) != len(m.study.sizes):
        raise CaseError(src, "study.sizes", m.study.sizes, "repeated values")
    if len(set(m.study.seeds)) != len(m.study.seeds):
        raise CaseError(src, "study.seeds", m.study.seeds, "repeated values")
    if len(set(m.study.laws)) != len(m.study.laws):
        raise CaseError(src, "study.laws", m.study.laws, "repeated values")
    if len({round(s, 6) for s in m.study.normal_stresses_pa}) != len(m.study.normal_stresses_pa):
        raise CaseError(src, "study.normal_stresses_pa", m.study.normal_stresses_pa, "repeated values")


def damped_limit(h: float) -> float:
    """Largest omega dt of a damped linear spring (damping ratio h) that velocity Verlet
    integrates stably: 2 (sqrt(1 + h^2) - h) (2 at h = 0, 0.83 at h = 1)."""
    return 2.0 * (math.sqrt(1.0 + h * h) - h)


def _beyond_the_map(ratio: float, names: list[str], reading: str, engine: str) -> str:
    """The laws (with their limits) whose stability-map limit under the normal reading on
    the engine (their record's stable_ratio) the ratio passes; 1 % slack, the map's steps
    being rounded (7.3e-7 s is ratio 0.80006)."""
    limits = {name: laws.law(name).stable_ratio(reading, engine) for name in names}

    def named(name: str, limit: float) -> str:
        # a limit other than the (LAMMPS) map's is the engine's own (Law.stable_dt_ratio_on)
        own = limit != laws.law(name).stable_ratio(reading)
        return f"{name} ({limit:g}{f' on {engine}, docs/engines.md' if own else ''})"

    return ", ".join(named(name, limit) for name, limit in limits.items()
                     if limit is not None and ratio > 1.01 * limit)


def _check_normal_reading(case: Case) -> None:
    """A normal reading is taken only by the laws whose record lists it (ContactTable)."""
    m, src = case.model, case.source
    p = m.packing
    if p.normal_reading not in (None, m.contact.normal_reading):
        # the contact's stiffnesses are in another unit under another reading
        for key in ("kn_n_per_m", "ks_n_per_m"):
            if getattr(p, key) is None:
                raise CaseError(src, f"packing.{key}", None,
                                f"packing.normal_reading = {p.normal_reading!r} differs from "
                                f"contact.normal_reading = {m.contact.normal_reading!r}: the "
                                "pour needs its own stiffness in that reading's unit")
    for field, names, reading_field, reading in (
            ("study.laws", m.study.laws, "contact.normal_reading", m.contact.normal_reading),
            ("packing.law", [p.law], "packing.normal_reading" if p.normal_reading
             else "contact.normal_reading", pour_contact(case)[2])):
        refused = [name for name in names if reading not in laws.law(name).normal_readings]
        if refused:
            why = "; ".join(laws.law(name).linear_only_because or name for name in refused)
            raise CaseError(src, reading_field, reading,
                            f"{field} has {', '.join(refused)}, which refuse it ({why}); "
                            f"only {', '.join(laws.laws_reading(reading))} take it")


def _check_side_walls(case: Case) -> None:
    """Smooth side walls need a law that makes some atoms frictionless (gran/distance's
    ``smooth`` group; pair granular has no per-group friction)."""
    m = case.model
    if m.box.side_walls == "rough":
        return
    refused = [name for name in m.study.laws if not laws.law(name).takes("smooth_group")]
    if refused:
        raise CaseError(case.source, "box.side_walls", m.box.side_walls,
                        f"study.laws has {', '.join(refused)} (pair granular), which cannot make "
                        f"the side walls frictionless; only {', '.join(laws.laws_taking('smooth_group'))} can")


#: contact keys of a case file -> the ContactSpec option they set (shearbox.run.deck.contact_spec)
CONTACT_OPTIONS = {"mass": "mass", "xi": "xi", "cohesion_n": "cohesion_n",
                   "hertz_working_force_n": "hertz_working_force_n",
                   "hertz_reference_radius_m": "hertz_reference_radius_m"}


def _check_contact_keys(case: Case, resolved: bool = False) -> None:
    """A contact key the case file sets that acts under none of its laws (study.laws and
    packing.law) is refused, not ignored: e.g. ``xi`` or ``mass`` in a study without the
    distance law, whose eq. (7) is the only place they enter. One contact table serves
    every law of the study, so a key used by one of them is accepted. ``cohesion_n = 0``
    is every law's own value and never refused. ``resolved``: the case is a resolved one
    (:meth:`Case.to_dict`, which writes every key), so a key at its default counts as not
    given."""
    m, src = case.model, case.source
    used = list(dict.fromkeys([*m.study.laws, m.packing.law]))
    given = m.contact.model_fields_set
    fields = type(m.contact).model_fields
    for key, option in CONTACT_OPTIONS.items():
        value = getattr(m.contact, key)
        if key not in given or (option == "cohesion_n" and value == 0.0):
            continue
        if resolved and value == fields[key].default:
            continue
        if not any(laws.law(name).takes(option) for name in used):
            raise CaseError(src, f"contact.{key}", value,
                            f"has no effect under the study's laws ({', '.join(used)}: "
                            f"{laws.OPTION_ROLES[option]}; used by "
                            f"{', '.join(laws.laws_taking(option))} only): remove it")


def _check_engine(case: Case) -> None:
    """What the case's engine cannot run (a law, a feature, a damping ratio: its
    Engine.refusal) is refused here, in one line naming the field, the value and why."""
    if (refused := case.engine.refusal(case.model)) is not None:
        raise CaseError(case.source, *refused)


def _check_time_step(case: Case, own_laws: set[str] = frozenset(),
                     only_law: str | None = None) -> list[str]:
    """The test step against the laws that run on it (those without a case of their own,
    ``own_laws``; with ``only_law``, that law's own case: its step alone) and the pour's
    step against the pour's law."""
    m, src = case.model, case.source
    m_min = case.grain_mass(m.particles.d_min_m)
    found = []
    h_test = max(m.compaction.damping_ratio, m.shear.damping_ratio)
    # each step against the stability map of the laws it runs with
    if only_law is not None:
        checks = [(f"per_law.{only_law}.time.dt_s", m.time.dt_s, h_test,
                   f"compaction and shear of {only_law}", [only_law], False)]
    else:
        test_laws = [law for law in m.study.laws if law not in own_laws]
        checks = ([("time.dt_s", m.time.dt_s, h_test, "compaction and shear", test_laws, False)]
                  if test_laws else [])
        checks.append(("packing.dt_s", case.packing_dt_s, m.packing.damping_ratio, "packing",
                       [m.packing.law], True))
    for field, dt, h, stages, names, pour in checks:
        stiffness = dt_stiffness(case, pour)
        scale = m.packing.stiffness_scale if pour else 1.0
        reading = normal_contact(case, pour)[1]
        if reading == "power15":
            # the packing check uses the same (largest) working force: stiffer than its own
            kn_text = (f"kn = tangent stiffness {stiffness:.3g} N/m of the power15 law at the "
                       f"working force {working_force_n(case):.3g} N")
        else:
            kn_text = f"kn = {stiffness:.3g} N/m, packing.stiffness_scale = {scale:g}" if scale != 1.0 else ""
        fig = dt_figures(dt, m_min, stiffness)
        text = (f"dt/sqrt(m_min/kn) = {fig['dt_ratio']:.3g}"
                + (f" ({kn_text})" if kn_text else "")
                + f", a binary contact of the smallest grains lasts {fig['contact_steps']:.3g} steps")
        if fig["dt_ratio"] > HARD_DT_RATIO and not m.time.allow_unstable_dt:
            raise CaseError(src, field, dt,
                            f"time step beyond stability ({text}; hard limit {HARD_DT_RATIO}); "
                            "set time.allow_unstable_dt = true to run it anyway")
        # two smallest grains: omega = sqrt(kn / (m_min/2))
        omega_dt = math.sqrt(2.0) * fig["dt_ratio"]
        if omega_dt > damped_limit(h):
            found.append(f"{src}: {field} = {dt!r}: {text}; with damping ratio {h} ({stages}) "
                         f"omega dt = {omega_dt:.3g} exceeds the damped stability limit "
                         f"{damped_limit(h):.3g}: expect a blow-up")
        elif beyond := _beyond_the_map(fig["dt_ratio"], names, reading,
                                       m.engine.name):
            found.append(f"{src}: {field} = {dt!r}: {text}: beyond the largest stable ratio "
                         f"of the stability map for {beyond} (docs/stability.md): expect "
                         "grains that never come to rest and chattering contacts")
    return found


def _check_visual(case: Case) -> None:
    """Every output.visual_tests glob matches a test of the study (a typo would silently
    write nothing)."""
    ids = [t.test_id for t in case.tests()]
    for pattern in case.model.output.visual_tests:
        if not any(fnmatch.fnmatchcase(i, pattern) for i in ids):
            raise CaseError(case.source, "output.visual_tests", pattern,
                            f"matches none of the study's {len(ids)} tests (e.g. {ids[0]})")


def set_dotted(raw: dict, key: str, value: Any) -> None:
    """Set ``raw["a"]["b"] = value`` for ``key = "a.b"``, creating tables on the way.
    Refuses to descend into a value that is not a table."""
    parts = key.split(".")
    if not all(parts):
        raise ValueError(f"override key {key!r}: empty part")
    node = raw
    for i, part in enumerate(parts[:-1]):
        child = node.setdefault(part, {})
        if not isinstance(child, dict):
            raise ValueError(f"override key {key!r}: {'.'.join(parts[:i + 1])} is not a table")
        node = child
    node[parts[-1]] = value


def merge_overrides(raw: dict, overrides: dict[str, Any]) -> dict:
    """A deep copy of ``raw`` with every dotted-key override applied (the original is
    left alone)."""
    merged = copy.deepcopy(raw)
    for key, value in overrides.items():
        set_dotted(merged, key, copy.deepcopy(value))
    return merged


def _split_per_law(raw: dict, source: str) -> tuple[dict, dict[str, dict[str, Any]]]:
    """The case without its [per_law] table, and that table as law -> {dotted key: value},
    refused where a law sets a key outside :data:`PER_LAW_TABLES`."""
    if not isinstance(raw, dict) or "per_law" not in raw:
        return raw, {}
    table = raw["per_law"]
    rest = {k: v for k, v in raw.items() if k != "per_law"}
    if not isinstance(table, dict):
        raise CaseError(source, "per_law", table, "must be a table of laws ([per_law.<law>])")
    out: dict[str, dict[str, Any]] = {}
    for law, keys in table.items():
        if not isinstance(keys, dict) or not keys:
            raise CaseError(source, f"per_law.{law}", keys,
                            "must be a table of the keys this law sets for itself")
        flat = flatten(keys)
        for key, value in flat.items():
            if "." not in key or key.split(".")[0] not in PER_LAW_TABLES:
                raise CaseError(source, f"per_law.{law}.{key}", value,
                                f"a law sets only keys of {', '.join(f'[{t}]' for t in PER_LAW_TABLES)} "
                                "for itself; the specimen, the loads and the compaction are the "
                                "study's, shared by every law")
        out[str(law)] = flat
    return rest, out


def parse_case(raw: dict, source: str = "<case>", resolved: bool = False) -> Case:
    """Validate a case already read into a dict (see :func:`load_case`). ``resolved``: the
    dict is a resolved case (:meth:`Case.to_dict`, every key written out; see
    :func:`case_from_dict`). A law's [per_law] keys give it a case of its own, checked as
    one (its errors name ``per_law.<law>.<key>``)."""
    raw, per_law = _split_per_law(raw, source)
    case = _parse_study(raw, source, resolved, own_laws=set(per_law))
    if not per_law:
        return case
    found, models, resolved_keys = list(case.warnings), {}, {}
    study_laws = case.model.study.laws
    for law, keys in per_law.items():
        if law not in study_laws:
            raise CaseError(source, f"per_law.{law}", keys,
                            f"names no law of the study (study.laws = {study_laws})")
        for key, value in keys.items():
            option = CONTACT_OPTIONS.get(key.removeprefix("contact."))
            if key.startswith("contact.") and option and not laws.law(law).takes(option):
                raise CaseError(source, f"per_law.{law}.{key}", value,
                                f"has no effect under {law} ({laws.OPTION_ROLES[option]}; "
                                f"used by {', '.join(laws.laws_taking(option))} only): remove it")
        try:
            merged = merge_overrides(raw, keys)
        except ValueError as error:     # a key that descends into a value, not a table
            raise CaseError(source, f"per_law.{law}", keys, str(error)) from None
        try:
            own = _parse_study(merged, source, resolved, only_law=law, law_keys=keys)
        except _PydanticCaseError:
            raise
        except CaseError as error:
            if error.field in keys:
                raise CaseError(error.file, f"per_law.{law}.{error.field}", error.value,
                                error.reason) from None
            raise
        found += [w for w in own.warnings if w not in found]
        models[law] = own.model
        dumped = own.model.model_dump(mode="json")
        resolved_keys[law] = {key: _given(dumped, key) for key in keys}
    return Case(model=case.model, source=source, warnings=tuple(found),
                per_law=resolved_keys, law_models=models)


def _parse_study(raw: dict, source: str, resolved: bool, own_laws: set[str] = frozenset(),
                 only_law: str | None = None, law_keys: dict | None = None) -> Case:
    """One validated study without [per_law]: its time step is checked for the laws that
    have no case of their own (``own_laws``), or with ``only_law`` for that law alone, as
    ``per_law.<law>.time.dt_s``; a key of ``law_keys`` (that law's own) that pydantic
    refuses is named as the law's."""
    if found := control_characters(source):
        # the source is written into every deck (shearbox.untrusted)
        raise CaseError("<case file>", "path", source,
                        f"holds {', '.join(found)}; shearbox writes the case file's path "
                        "into every deck, where a line break would start a LAMMPS command "
                        "of its own: rename the file")
    try:
        model = CaseModel.model_validate(raw)
    except ValidationError as error:
        raise _PydanticCaseError(_format_pydantic(
            error, source, raw, (only_law, law_keys) if only_law else None)) from None
    case = Case(model=model, source=source)
    _check_ranges(case, raw)
    # first: the stiffnesses the time-step checks read are in this reading's unit
    _check_normal_reading(case)
    found = _check_time_step(case, own_laws, only_law)   # beyond the hard limit: refused here
    _check_geometry(case)
    _check_bounds(case, raw)
    _check_visual(case)
    _check_engine(case)
    _check_side_walls(case)
    _check_contact_keys(case, resolved)
    for text in found:
        warnings.warn(text, TimeStepWarning, stacklevel=3)
    return Case(model=model, source=source, warnings=tuple(found))


def load_case(path: str | Path, engine: str | None = None) -> Case:
    """Read and validate a case file; ``engine`` (the command line's --engine) replaces its
    ``[engine] name``."""
    path = Path(path)
    try:
        text = paths.read_text(path, "case file")      # TextFileError: not UTF-8, one line
    except FileNotFoundError:
        raise MissingFileError(f"case file not found: {path}") from None
    except IsADirectoryError:
        raise CaseError(path, "<file>", str(path), "is a folder, not a case file (TOML)") from None
    except OSError as error:
        raise CaseError(path, "<file>", str(path),
                        f"cannot be read: {error.strerror or error}") from None
    try:
        raw = tomllib.loads(text)
    except tomllib.TOMLDecodeError as error:
        raise CaseError(path, "<toml>", None, f"not valid TOML: {error}") from None
    if engine is not None:
        table = raw.setdefault("engine", {})
        if not isinstance(table, dict):
            raise CaseError(path, "engine", table, "must be a table ([engine])")
        table["name"] = engine
    return parse_case(raw, str(path))


def case_from_dict(data: dict, source: str = "<case.json>") -> Case:
    """Rebuild a Case from its own to_dict() output (the resolved case in a run folder)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        return parse_case(data, source, resolved=True)


__all__ = ["Case", "CaseError", "CaseModel", "SpecimenSpec", "TestSpec", "TimeStepWarning",
           "load_case", "parse_case", "case_from_dict", "dt_figures", "dt_stiffness", "pour_contact",
           "working_force_n", "MASS_OPTIONS"]
