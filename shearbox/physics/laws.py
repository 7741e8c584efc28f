"""The contact laws shearbox compares: one record per law, and its LAMMPS input lines.

Every fact about a law lives in its :class:`Law` record in :data:`LAWS` (the one registry:
its pair style and template, contact history, static friction, pair output, stable time
step ratio, the paper's method, the options that act under it, the engines that run it);
the rest of shearbox asks the record (``laws.law(name)``) rather than listing law names.
A law with its parameters is one frozen :class:`ContactSpec` (SI units), turned into the
lines a deck needs by :func:`pair_commands`, which renders the law's template
(templates/laws/: ``comm_modify vel yes``, which every law here needs for the velocity and
spin of ghost atoms, ``pair_style`` and ``pair_coeff``) with numbers computed here.

Laws
----
``spring``
    The incremental spring (Cundall & Strack 1979) of the custom style ``gran/distance``
    (``tangential spring``, custom_pair/README.md): the tangential force accumulated from
    k_s Δδ_s over the contact's life (a contact history kept through restarts), turned with
    the contact, capped at C + μ max(0, -f_n) with the trial force's sign, plus the
    dashpot c_s δ̇_s. It counts its contacts and those at the cap (``compute pair
    gran/distance``). Also the packing law by default.
``spring_builtin``
    The same law as LAMMPS builds it in: ``pair_style granular`` with ``hooke`` normal and
    ``linear_history`` tangential models, kept for cross-checks (it caps on μ|F_n| of the
    total normal force, and its torque lever is r - δ/2; custom_pair/README.md lists
    every difference).
``hertz_mindlin``
    A non-linear reference: ``pair_style granular`` with ``hertz/material`` normal and
    ``mindlin`` tangential models, whose stiffness equals k_n, k_s at one working contact
    (derivation below). It is its own Hertzian reading of the stiffness: it refuses
    ``normal_reading = "power15"``.
``distance``
    The paper's distance conversion, eq. (7)-(9): ``gran/distance`` (``tangential
    distance``).
``spring_literal``
    The paper's eq. (1)-(2) read literally (no contact memory): ``gran/distance`` with
    ``tangential spring_literal``.

Every ``gran/distance`` law (spring, distance, spring_literal) needs the ``lmp_shearbox``
engine (custom_pair/).

Normal reading (``normal_reading``)
-----------------------------------
``"linear"`` (default): f_n = k_n δ, k_n and k_s in N/m. ``"power15"`` (``gran/distance``
``normal power15``): the paper's stiffness read as a 3/2-power law, f_n = k_n δ^(3/2) while
overlapped, k_n and k_s in N/m^1.5 (the paper's 1e6 N/cm^1.5 = 1e6 x 100^1.5 = 1e9
N/m^1.5; 2.5e5 N/cm^1.5 = 2.5e8 N/m^1.5); every dashpot uses the tangent stiffness,
c = 2 h sqrt(m_eff 1.5 k δ^(1/2)), and the spring law's tangential stiffness is
1.5 k_s δ^(1/2) (incremental). Only the ``gran/distance`` laws take it; ``spring_builtin``
and ``hertz_mindlin`` refuse it (ValueError). :func:`tangent_stiffness` gives the stiffness
that time-step checks use: k_n (linear), or 1.5 k_n^(2/3) F^(1/3) at the working force F.

Damping ratio -> dashpot
------------------------
The paper's damping ratio h gives the dashpot c = 2 h sqrt(m_eff k), with
m_eff = m_i m_j / (m_i + m_j) of the two discs in contact, walls and plate included (below).

* ``gran/distance`` computes exactly this for every pair (normal with k_n, tangential with
  k_s; under power15 with the tangent stiffnesses); any h >= 0 is accepted, so the
  spring law pours at h = 1 exactly, where pair granular needs ``reference_mass_kg``.
* ``pair_style granular`` has no damping-ratio input. Its ``damping tsuji`` model gives
  η_n = α sqrt(m_eff k_n) with α = P(e) a fixed polynomial (degree 6) of the number given
  in place of the restitution coefficient e. P falls monotonically from 1.2728 at e = 0
  to 0.0003 at e = 1, so for 0.00015 <= h_n <= 0.6364 we solve P(e) = 2 h_n for e
  (bisection, to 1e-13) and get η_n = 2 h_n sqrt(m_eff k_n) exactly for every pair of
  discs, equal or not. The tangential dashpot of ``pair granular`` is x_γt η_n, so
  x_γt = (h_s / h_n) sqrt(k_s / k_n) gives η_t = 2 h_s sqrt(m_eff k_s), again exactly.
* h_n above 0.6364 (the paper pours with h = 1.0) is out of tsuji's reach. Then
  ``damping mass_velocity`` (η_n = η0 m_eff) is used with η0 = 2 h_n sqrt(k_n / m_ref),
  which is exact for contacts whose m_eff equals ``reference_mass_kg`` and scales as
  m_eff instead of sqrt(m_eff) otherwise. Without ``reference_mass_kg`` such a request
  raises ValueError (it cannot be met as asked). h_n = h_s = 0 gives undamped contacts;
  h_n = 0 with h_s > 0, and 0 < h_n < 0.00015, are impossible in ``pair granular`` and
  raise.

For ``hertz_mindlin`` the same α is used, so η_n = 2 h_n sqrt(m_eff k_sec), k_sec = F_n/δ
the current secant stiffness; it equals 2 h_n sqrt(m_eff k_n) at the working force,
and the restitution no longer depends on the impact speed (Tsuji's point).

Hertz/Mindlin matched to k_n, k_s
---------------------------------
``hertz/material`` with one material (E, ν) for all types gives
F_n = K sqrt(R) δ^(3/2), K = (4/3) E*, E* = E / (2 (1 - ν²)), R = R_i R_j / (R_i + R_j);
``mindlin`` with an explicit k_t gives a tangential stiffness k_t a, a = sqrt(R δ).
We match the *secant* normal stiffness F_n/δ = K sqrt(R δ) to k_n at the working force
F_w on a reference contact (two discs of radius r_ref = ``hertz_reference_radius_m``,
so R = r_ref/2): δ_w = F_w / k_n (the same overlap the linear spring has under F_w),
a_w = sqrt(R δ_w), K = k_n / a_w, E = 2 (1 - ν²) (3/4) K, and k_t = k_s / a_w.
Then at F_w the Hertz contact has the linear law's overlap, normal dashpot, tangential
stiffness and tangential dashpot (x_γt = (h_s/h_n) sqrt(k_t/K) = (h_s/h_n) sqrt(k_s/k_n)
holds at every overlap). Its tangent normal stiffness dF/dδ there is 1.5 k_n, which
matters for the time step. ν = 0.25 (quartz-like; it enters only through E, because k_t
is given explicitly: the Mindlin value 8G* would force k_s/k_n = 2(1-ν)/(2-ν), i.e.
ν = 0.86 for the paper's 0.25).

Wall and plate contacts
-----------------------
What custom_pair/pair_gran_distance.cpp does (``contact_forces``; pair granular does the
same for its dashpots):

* **Dashpots, every law, every contact.** The normal and tangential dashpots use the real
  reduced mass m_eff = m_i m_j / (m_i + m_j) of the two atoms in contact, from their
  per-atom masses, whatever they are: grain, box-wall disc or plate disc. No group changes
  this, so the laws differ only in their tangential force. The masses are the decks'
  (shearbox.run.deck.areal_densities): a box-wall disc weighs ``box.wall_mass_factor``
  (default 100) largest grains, so against it m_eff ≈ m_i; a plate disc weighs the plate's
  mass over its discs (by default about 1/3 of a d50 grain), so against it m_eff ≈ 0.25 m_i
  for a d50 grain.
* **The distance term of eq. (7): distance law under ``mass neighbor`` only.** The force on
  i is (ξ/Δt) M (v_t + v_θ/2): M the neighbour's mass m_j, and M/2 its I/a² (a disc's). A
  wall or plate disc has no meaningful mass there (a heavy wall would put eq. (7) at the
  cap always). With ``wall_group`` (the style's ``walls GROUP``; the decks give the group
  ``walls``: the box walls, and in compaction and shear the plate too) a neighbour in the
  group met by an atom outside it counts as having that atom's mass: a grain i against a
  wall or plate disc uses M = m_i (so I/a² = m_i/2) instead of the disc's own mass, and the
  force on the disc uses the grain's mass as it would anyway, so both sides of the contact
  carry the same eq. (7) force. Two atoms of the group (excluded from the neighbour lists
  anyway) keep each other's masses. Under ``mass reduced`` eq. (7) uses the real m_eff,
  walls included, so ``wall_group`` is refused there, and under every other law, where it
  would change nothing (custom_pair/README.md, "Walls and plate: one rule in every law").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from types import MappingProxyType
from typing import Mapping

from shearbox.io.templating import render_lines

MASS_OPTIONS = ("neighbor", "reduced")
NORMAL_READINGS = ("linear", "power15")
#: the engine every law runs on (lmp_shearbox: LAMMPS with custom_pair/)
LAMMPS = "lammps"

#: What each ContactSpec option does, for the refusal of an option a law does not use.
OPTION_ROLES = {
    "mass": "it chooses the mass of the distance conversion's eq. 7",
    "xi": "it is the coefficient of the distance conversion's eq. 7",
    "wall_group": "it sets the neighbour mass of the distance conversion's eq. 7",
    "reference_mass_kg": "the m_eff at which pair granular's damping mass_velocity is matched",
    "hertz_working_force_n": "the contact at which the Hertz stiffness matches kn, ks",
    "hertz_reference_radius_m": "the contact at which the Hertz stiffness matches kn, ks",
    "smooth_group": "frictionless atoms; pair granular cannot make some walls frictionless",
    "cohesion_n": "the paper's C in the Coulomb cap",
}


@dataclass(frozen=True)
class Law:
    """Everything shearbox knows about one contact law, in one place, so that adding a law
    or changing one touches this record only.

    Adding a law means one record in :data:`LAWS` and its templates; adding an engine
    means an entry in the ``engines`` of the laws it runs, its template folder (with
    ``laws/<law>.lmp.j2`` for each of them) and its module in shearbox/engines/
    (docs/CONTRACTS.md, "Engines").

    name: the law's name in case files and test ids.
    note: one line saying what it is (written above the contact lines of every deck).
    style: the LAMMPS pair style: "gran/distance" (custom_pair/) or "granular".
    template: templates/laws/<template>: its comm_modify, pair_style and pair_coeff lines.
    tangential: gran/distance's ``tangential`` option (None for pair granular).
    history: its contacts keep a tangential spring (contact history, kept in restarts).
    static_friction: a contact holds a tangential load at rest, so a loaded specimen must
        stop; one that creeps under the plate is a numerical symptom (shearbox.reduction.diagnostics).
        The laws without it (distance, spring_literal) creep by construction.
    pair_output: ``compute pair gran/distance`` counts its contacts and those at the
        Coulomb cap (the series' sliding_fraction); otherwise contacts are counted with
        compute contact/atom and the sliding fraction is not known.
    stable_dt_ratio: the largest dt / sqrt(m_min/kn) at which it passed every check of the
        stability map at every size tried (docs/stability.md; the figures behind each
        are in the comment above :data:`LAWS`), under the linear reading.
        A case or a run beyond it is warned about.
    stable_dt_ratio_power15: the same under normal_reading "power15", kn being the tangent
        stiffness at the working force (None for the laws that refuse power15);
        :meth:`stable_ratio` picks the one of a reading.
    stable_dt_ratio_on: engine -> its own limit under the linear reading, where the law as
        that engine builds it needs a smaller step than the LAMMPS map's (docs/engines.md).
    paper_method: the paper's column (Maru & Yoshida 2019, Tables 3-4) it is set beside,
        "spring" or "distance"; None: no counterpart (shearbox.physics.paper).
    options: the ContactSpec options that act under it; the others are refused, not
        ignored (ContactSpec, shearbox.model.case).
    normal_readings: the readings of kn, ks it takes ("linear", "power15").
    linear_only_because: why it refuses "power15" (None when it takes it).
    engines: engine name -> what the law is there (shearbox/engines/ has each engine);
        every law runs on "lammps".
    """

    name: str
    note: str
    style: str
    template: str
    tangential: str | None
    history: bool
    static_friction: bool
    pair_output: bool
    stable_dt_ratio: float
    paper_method: str | None
    options: frozenset[str]
    normal_readings: tuple[str, ...] = ("linear",)
    linear_only_because: str | None = None
    engines: Mapping[str, str] = field(default_factory=dict)
    stable_dt_ratio_power15: float | None = None
    stable_dt_ratio_on: Mapping[str, float] = field(default_factory=dict)

    def stable_ratio(self, normal_reading: str = "linear",
                     engine: str | None = None) -> float | None:
        """The stability map's limit under a normal reading on an engine (None: not
        mapped). The map was made on LAMMPS; ``stable_dt_ratio_on`` holds an engine's own
        limit where its version of the law is measured to need a smaller step; without
        an engine, the map's own limit."""
        if normal_reading == "power15":
            return self.stable_dt_ratio_power15
        return self.stable_dt_ratio_on.get(engine, self.stable_dt_ratio)

    @property
    def gran_distance(self) -> bool:
        """It runs on the custom style gran/distance (needs lmp_shearbox)."""
        return self.style == "gran/distance"

    def runs_on(self, engine: str) -> bool:
        return engine in self.engines

    def takes(self, option: str) -> bool:
        return option in self.options

    def __post_init__(self) -> None:
        # a record is a constant: its engines table cannot be changed through it
        object.__setattr__(self, "engines", MappingProxyType(dict(self.engines)))
        object.__setattr__(self, "stable_dt_ratio_on",
                           MappingProxyType(dict(self.stable_dt_ratio_on)))


# The stability map behind Law.stable_dt_ratio (docs/stability.md). The map
# (bench/stability_map.py: 300 discs at 200 kPa, 0.3 mm of shear at 10 mm/s) gave spring
# 0.8, distance 0.8 (its default xi = 2 and neighbour mass; every xi / mass tried was
# stable to 0.8 too), spring_literal 1.1, hertz_mindlin 0.5. At full size
# (bench/creep_limit.py: 1500 discs compacted under 400 kPa) the spring law's specimen
# creeps under the plate at 0.8 and comes to rest at 0.75; hertz_mindlin comes to rest at
# 0.4 and lost atoms at 0.44 (100 kPa, the plate's first impact). The spring figures were
# measured on pair granular (``spring_builtin``); ``spring`` (gran/distance) has the
# same normal law and the same tangential spring up to the differences in
# custom_pair/README.md; the map made again on it gave both 0.8, so it keeps the
# full-size 0.75. Under normal_reading "power15" the ratio uses the tangent
# stiffness at the working force (:func:`tangent_stiffness`), and the map gave spring
# 0.65 and distance 0.2 (stable_dt_ratio_power15; not rerun at full size, where the
# paper's own step, ratio 0.16-0.20, ran clean for the spring law).
# On LIGGGHTS hertz_mindlin's Mindlin spring is 3.4 x stiffer (k_t from E and nu): on the
# demo's 300 discs it lost atoms at 0.44 and ran clean at 0.33 (docs/engines.md), hence
# stable_dt_ratio_on["liggghts"] = 0.33 (not mapped between; the full-size check used 0.22).

_GRAN_DISTANCE_OPTIONS = frozenset({"smooth_group", "cohesion_n"})
_GRANULAR_OPTIONS = frozenset({"reference_mass_kg"})
_LIGGGHTS_SPRING = ("LIGGGHTS model hooke/stiffness tangential history (linear "
                    "spring-dashpot, tangential history, Coulomb cap)")
_LIGGGHTS_HERTZ = ("LIGGGHTS model hertz tangential history (the same E, nu and "
                   "restitution as on LAMMPS)")


#: The contact laws, in the order reports and plots list them.
LAWS: Mapping[str, Law] = MappingProxyType({law.name: law for law in (
    Law(name="spring",
        note="incremental Cundall-Strack spring with a Coulomb cap, custom style gran/distance",
        style="gran/distance", template="gran_distance.lmp.j2", tangential="spring",
        history=True, static_friction=True, pair_output=True, stable_dt_ratio=0.75,
        paper_method="spring", options=_GRAN_DISTANCE_OPTIONS, normal_readings=NORMAL_READINGS,
        stable_dt_ratio_power15=0.65,
        engines={LAMMPS: "gran/distance tangential spring", "liggghts": _LIGGGHTS_SPRING}),
    Law(name="spring_builtin",
        note="incremental Cundall-Strack spring with a Coulomb cap, pair granular",
        style="granular", template="spring_builtin.lmp.j2", tangential=None,
        history=True, static_friction=True, pair_output=False, stable_dt_ratio=0.75,
        paper_method="spring", options=_GRANULAR_OPTIONS,
        linear_only_because="pair granular's hooke normal model is linear",
        engines={LAMMPS: "pair granular hooke + linear_history"}),
    Law(name="spring_literal",
        note="the paper's eq. (1)-(2) read literally, custom style gran/distance",
        style="gran/distance", template="gran_distance.lmp.j2", tangential="spring_literal",
        history=False, static_friction=False, pair_output=True, stable_dt_ratio=1.1,
        paper_method="spring", options=_GRAN_DISTANCE_OPTIONS, normal_readings=NORMAL_READINGS,
        engines={LAMMPS: "gran/distance tangential spring_literal"}),
    Law(name="distance",
        note="the paper's distance conversion, custom style gran/distance",
        style="gran/distance", template="gran_distance.lmp.j2", tangential="distance",
        history=False, static_friction=False, pair_output=True, stable_dt_ratio=0.8,
        paper_method="distance",
        options=_GRAN_DISTANCE_OPTIONS | {"mass", "xi", "wall_group"},
        normal_readings=NORMAL_READINGS, stable_dt_ratio_power15=0.2,
        engines={LAMMPS: "gran/distance tangential distance"}),
    Law(name="hertz_mindlin",
        note="Hertz/Mindlin matched to kn, ks at the working force, pair granular",
        style="granular", template="hertz_mindlin.lmp.j2", tangential=None,
        history=True, static_friction=True, pair_output=False, stable_dt_ratio=0.4,
        paper_method=None,
        options=_GRANULAR_OPTIONS | {"hertz_working_force_n", "hertz_reference_radius_m"},
        linear_only_because=("hertz_mindlin is its own Hertzian reading of kn, ks (matched "
                             "at the working force)"),
        engines={LAMMPS: "pair granular hertz/material + mindlin", "liggghts": _LIGGGHTS_HERTZ},
        stable_dt_ratio_on={"liggghts": 0.33}),
)})

#: the law names, in the registry's order
LAW_ORDER: tuple[str, ...] = tuple(LAWS)


def law(name: str) -> Law:
    """The record of a law (ValueError naming the known laws for any other name)."""
    try:
        return LAWS[name]
    except (KeyError, TypeError):
        raise ValueError(f"unknown contact law {name!r}; expected one of {LAW_ORDER}") from None


def laws_taking(option: str) -> tuple[str, ...]:
    """The laws under which a ContactSpec option acts."""
    return tuple(name for name, rec in LAWS.items() if rec.takes(option))


def laws_reading(normal_reading: str) -> tuple[str, ...]:
    """The laws that take a normal reading."""
    return tuple(name for name, rec in LAWS.items() if normal_reading in rec.normal_readings)


def laws_on(engine: str) -> tuple[str, ...]:
    """The laws an engine runs."""
    return tuple(name for name, rec in LAWS.items() if rec.runs_on(engine))


def tangent_stiffness(kn: float, normal_reading: str, force_n: float | None = None) -> float:
    """The normal stiffness dF/dδ that time-step checks use [N/m].

    linear: k_n. power15 (F = k_n δ^1.5, k_n in N/m^1.5): 1.5 k_n δ^0.5 at the overlap
    δ = (F/k_n)^(2/3) that carries ``force_n``, i.e. 1.5 k_n^(2/3) F^(1/3)."""
    if normal_reading == "linear":
        return kn
    if normal_reading != "power15":
        raise ValueError(f"normal_reading must be one of {NORMAL_READINGS}, got {normal_reading!r}")
    if force_n is None or not force_n > 0:
        raise ValueError("normal_reading 'power15' needs the working force (> 0) for its "
                         f"tangent stiffness, got {force_n!r}")
    return 1.5 * kn ** (2.0 / 3.0) * force_n ** (1.0 / 3.0)


#: Poisson's ratio used to express the hertz_mindlin stiffness as a Young's modulus.
HERTZ_POISSON = 0.25

# Tsuji's fit of the damping prefactor α against the restitution coefficient e, as
# documented for this LAMMPS version (doc/src/pair_granular.rst, damping tsuji).
_TSUJI_POLY = (1.2728, -4.2783, 11.087, -22.348, 27.467, -18.022, 4.8218)


def tsuji_alpha(e: float) -> float:
    """α(e) of pair granular's ``damping tsuji``: η_n = α sqrt(m_eff k_n)."""
    return sum(c * e**i for i, c in enumerate(_TSUJI_POLY))


TSUJI_ALPHA_MAX = tsuji_alpha(0.0)  # 1.2728, at e = 0
TSUJI_ALPHA_MIN = tsuji_alpha(1.0)  # 0.0003, at e = 1


def tsuji_input_for_alpha(alpha: float) -> float:
    """The e to give ``damping tsuji`` so that its α equals ``alpha`` (bisection; α(e)
    falls monotonically on [0, 1])."""
    if not (TSUJI_ALPHA_MIN <= alpha <= TSUJI_ALPHA_MAX):
        raise ValueError(
            f"damping tsuji cannot give alpha = {alpha!r}: its range is "
            f"[{TSUJI_ALPHA_MIN:.6g}, {TSUJI_ALPHA_MAX:.6g}]"
        )
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if tsuji_alpha(mid) > alpha:
            lo = mid
        else:
            hi = mid
        if hi - lo < 1e-15:
            break
    return 0.5 * (lo + hi)


@dataclass(frozen=True)
class ContactSpec:
    """One contact law and its parameters, all SI.

    law: the name of one of :data:`LAWS` (its record: :attr:`record`).
    kn_n_per_m, ks_n_per_m: normal and tangential spring constants [N/m; N/m^1.5 under
        normal_reading "power15"].
    mu: Coulomb coefficient [-].
    damping_ratio_normal, damping_ratio_tangential: h_n, h_s; dashpot c = 2 h sqrt(m_eff k).
    max_contact_distance_m: the largest radius sum in the system [m] (neighbour cutoff).
    mass: distance only: "neighbor" (the paper's m_j, I_j; the default) | "reduced".
    xi: distance only: the coefficient in front of m/dt (default: the paper's 2).
    cohesion_n: the paper's C [N].
    hertz_working_force_n: hertz_mindlin: the contact force at which its stiffness
        matches kn, ks [N].
    hertz_reference_radius_m: hertz_mindlin: radius of the two equal discs of that
        reference contact [m] (effective radius R = r/2).
    reference_mass_kg: pair granular laws (spring_builtin, hertz_mindlin) only, used where
        h_n > 0.6364: the m_eff at which the damping ratio is met exactly (damping
        mass_velocity) [kg].
    wall_group: distance with mass neighbor only: LAMMPS group of the wall and plate
        atoms, which count as having the grain's own mass in eq. (7) (module docstring,
        "Wall and plate contacts"). None: their own masses.
    normal_reading: "linear" (f_n = k_n δ) | "power15" (f_n = k_n δ^1.5; gran/distance
        laws only).
    smooth_group: gran/distance laws only: LAMMPS group of frictionless atoms (the box's
        smooth side walls): their contacts carry no tangential force. None: none.

    An option that has no effect under the law (one not in its record's ``options``) is
    refused (ValueError) rather than ignored; so is a normal reading it does not take.
    """

    law: str
    kn_n_per_m: float
    ks_n_per_m: float
    mu: float
    damping_ratio_normal: float
    damping_ratio_tangential: float
    max_contact_distance_m: float
    mass: str | None = None
    xi: float | None = None
    cohesion_n: float = 0.0
    hertz_working_force_n: float | None = None
    hertz_reference_radius_m: float | None = None
    reference_mass_kg: float | None = None
    wall_group: str | None = None
    normal_reading: str = "linear"
    smooth_group: str | None = None

    @property
    def record(self) -> Law:
        """The law's record (:data:`LAWS`)."""
        return law(self.law)

    def __post_init__(self) -> None:
        rec = law(self.law)
        if self.mass is not None and self.mass not in MASS_OPTIONS:
            raise ValueError(f"mass must be one of {MASS_OPTIONS}, got {self.mass!r}")
        if self.normal_reading not in NORMAL_READINGS:
            raise ValueError(f"normal_reading must be one of {NORMAL_READINGS}, "
                             f"got {self.normal_reading!r}")
        if self.normal_reading not in rec.normal_readings:
            raise ValueError(
                f"law {self.law!r} refuses normal_reading {self.normal_reading!r}: "
                f"{rec.linear_only_because}; only {laws_reading(self.normal_reading)} take it")
        # options that would have no effect are refused, not ignored (the law's record
        # says which act under it); cohesion_n = 0 is every law's own value
        for name in OPTION_ROLES:
            value = getattr(self, name)
            if value is None or rec.takes(name) or (name == "cohesion_n" and value == 0.0):
                continue
            raise ValueError(
                f"{name} = {value!r} has no effect under law {self.law!r} ({OPTION_ROLES[name]}; "
                f"used by {', '.join(laws_taking(name))} only); leave it "
                + ("0" if name == "cohesion_n" else "None"))
        if self.mass == "reduced" and self.wall_group is not None:
            raise ValueError(
                f"wall_group = {self.wall_group!r} has no effect with mass 'reduced' (the "
                "pair's reduced mass is used for walls too); leave it None")
        positive = {
            "kn_n_per_m": self.kn_n_per_m,
            "ks_n_per_m": self.ks_n_per_m,
            "max_contact_distance_m": self.max_contact_distance_m,
        }
        non_negative = {
            "mu": self.mu,
            "damping_ratio_normal": self.damping_ratio_normal,
            "damping_ratio_tangential": self.damping_ratio_tangential,
            "xi": 0.0 if self.xi is None else self.xi,
            "cohesion_n": self.cohesion_n,
        }
        for name, value in positive.items():
            _check_number(name, value)
            if not value > 0:
                raise ValueError(f"{name} must be > 0, got {value!r}")
        for name, value in non_negative.items():
            _check_number(name, value)
            if value < 0:
                raise ValueError(f"{name} must be >= 0, got {value!r}")
        for name in ("hertz_working_force_n", "hertz_reference_radius_m", "reference_mass_kg"):
            value = getattr(self, name)
            if value is not None:
                _check_number(name, value)
                if not value > 0:
                    raise ValueError(f"{name} must be > 0 when given, got {value!r}")
        if rec.takes("hertz_working_force_n") and (
            self.hertz_working_force_n is None or self.hertz_reference_radius_m is None
        ):
            raise ValueError(
                f"law {self.law!r} needs hertz_working_force_n and hertz_reference_radius_m "
                "(the contact at which its stiffness matches kn, ks)"
            )
        if self.wall_group is not None and (
            not isinstance(self.wall_group, str) or not self.wall_group.strip()
            or any(ch.isspace() for ch in self.wall_group)
        ):
            raise ValueError(f"wall_group must be a LAMMPS group name, got {self.wall_group!r}")
        if self.smooth_group is not None:
            if (not isinstance(self.smooth_group, str) or not self.smooth_group.strip()
                    or any(ch.isspace() for ch in self.smooth_group)):
                raise ValueError(f"smooth_group must be a LAMMPS group name, got {self.smooth_group!r}")


def _check_number(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")


def granular_damping(spec: ContactSpec, k_ratio: float) -> tuple[str, float, float]:
    """(damping model, normal coefficient, x_γt) for pair granular.

    k_ratio: tangential/normal stiffness ratio that x_γt must carry (k_s/k_n for hooke,
    k_t/K for hertz/material + mindlin; both equal k_s/k_n after matching).
    """
    hn, hs = spec.damping_ratio_normal, spec.damping_ratio_tangential
    if hn == 0.0:
        if hs > 0.0:
            raise ValueError(
                f"law {spec.law!r}: damping_ratio_tangential = {hs!r} with "
                "damping_ratio_normal = 0 is impossible in pair granular (its tangential "
                "dashpot is a multiple of the normal one)"
            )
        return "velocity", 0.0, 0.0
    xgammat = (hs / hn) * math.sqrt(k_ratio)
    alpha = 2.0 * hn
    if alpha < TSUJI_ALPHA_MIN:
        raise ValueError(
            f"law {spec.law!r}: damping_ratio_normal = {hn!r} is below the smallest "
            f"pair granular can give with damping tsuji ({TSUJI_ALPHA_MIN / 2:.3g}); use 0"
        )
    if alpha <= TSUJI_ALPHA_MAX:
        return "tsuji", tsuji_input_for_alpha(alpha), xgammat
    if spec.reference_mass_kg is None:
        raise ValueError(
            f"law {spec.law!r}: damping_ratio_normal = {hn!r} exceeds the largest damping "
            f"ratio pair granular's damping tsuji can give ({TSUJI_ALPHA_MAX / 2:.4f}); "
            "set reference_mass_kg (the m_eff at which it is then matched, with damping "
            "mass_velocity) or lower the damping ratio"
        )
    # for hertz_mindlin k_n is its secant stiffness at the working force
    eta0 = 2.0 * hn * math.sqrt(spec.kn_n_per_m / spec.reference_mass_kg)
    return "mass_velocity", eta0, xgammat


def hertz_material(spec: ContactSpec) -> dict[str, float]:
    """E, ν, k_t (and the reference contact's δ_w, a_w) of the matched Hertz/Mindlin law."""
    assert spec.hertz_working_force_n is not None and spec.hertz_reference_radius_m is not None
    kn, ks = spec.kn_n_per_m, spec.ks_n_per_m
    r_eff = 0.5 * spec.hertz_reference_radius_m
    delta_w = spec.hertz_working_force_n / kn
    a_w = math.sqrt(r_eff * delta_w)
    big_k = kn / a_w
    nu = HERTZ_POISSON
    young = 2.0 * (1.0 - nu * nu) * 0.75 * big_k
    kt = ks / a_w
    return {"E": young, "nu": nu, "kt": kt, "K": big_k, "delta_w": delta_w, "a_w": a_w}


def pair_context(spec: ContactSpec) -> dict:
    """The numbers and words of the law's template (templates/laws/), all computed here:
    the template writes them and does no arithmetic."""
    rec = spec.record
    ctx: dict = {"cutoff": float(spec.max_contact_distance_m), "mu": float(spec.mu),
                 "kn": float(spec.kn_n_per_m), "ks": float(spec.ks_n_per_m)}
    if rec.gran_distance:
        # only the keywords that act under the law (the style refuses the others)
        distance = rec.takes("mass")
        ctx.update({
            "hn": float(spec.damping_ratio_normal), "hs": float(spec.damping_ratio_tangential),
            "tangential": rec.tangential, "normal_reading": spec.normal_reading,
            "mass": (spec.mass or "neighbor") if distance else None,
            "xi": float(2.0 if spec.xi is None else spec.xi) if distance else None,
            "wall_group": spec.wall_group, "smooth_group": spec.smooth_group,
            "cohesion": float(spec.cohesion_n),
        })
        return ctx
    if rec.takes("hertz_working_force_n"):
        hm = hertz_material(spec)
        model, coeff, xgammat = granular_damping(spec, hm["kt"] / hm["K"])
        ctx.update({"young": float(hm["E"]), "poisson": float(hm["nu"]), "kt": float(hm["kt"])})
    else:
        model, coeff, xgammat = granular_damping(spec, spec.ks_n_per_m / spec.kn_n_per_m)
    ctx.update({"damping_model": model, "damping_coeff": float(coeff),
                "xgammat": float(xgammat)})
    return ctx


def pair_commands(spec: ContactSpec) -> list[str]:
    """The LAMMPS lines of the law (comm_modify vel yes, which every law here needs for the
    velocity and spin of ghost atoms; pair_style; pair_coeff), rendered from its template
    templates/laws/<Law.template>."""
    return render_lines(f"laws/{spec.record.template}", pair_context(spec))
