"""The contact laws shearbox compares, as LAMMPS input lines.

Every law is described by one frozen :class:`ContactSpec` (SI units) and turned into
the lines a deck needs by :func:`pair_commands`: ``comm_modify vel yes`` (every law here
needs the velocity and spin of ghost atoms), ``pair_style`` and ``pair_coeff``.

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
One rule in every law, so that the laws differ only in their tangential force: the normal
and tangential dashpots use the real reduced mass m_eff = m_i m_j / (m_i + m_j) of the two
discs in contact, walls and plate included (box-wall discs weigh 100 largest grains, so
m_eff ≈ m_i; the plate's discs about 1/3 of a d50 grain, so m_eff ≈ 0.25 m_i). That is
what ``pair granular`` does. Only the distance term of eq. (7) under ``mass neighbor``
needs the neighbour's own mass and inertia, which a wall or plate disc does not have in
any meaningful sense: with ``wall_group`` (a LAMMPS group holding the wall and plate
atoms) a wall neighbour counts there as having the grain's own mass and inertia
(M_j = m_i, I_j = I_i). ``wall_group`` is accepted only for ``distance`` with ``mass
neighbor``, the one place it acts (custom_pair/README.md, "Walls").
"""

from __future__ import annotations

import math
from dataclasses import dataclass

LAW_NAMES = ("spring", "spring_builtin", "spring_literal", "distance", "hertz_mindlin")
MASS_OPTIONS = ("neighbor", "reduced")
NORMAL_READINGS = ("linear", "power15")
#: the laws that run on gran/distance (custom_pair/): they take every normal reading
GRAN_DISTANCE_LAWS = ("spring", "spring_literal", "distance")

#: The largest dt / sqrt(m_min/kn) at which each law passed every check at every size
#: tried (docs/stability.md). The map (bench/stability_map.py: 300 discs at 200 kPa, 0.3 mm
#: of shear at 10 mm/s) gave spring 0.8, distance 0.8 (its default xi = 2 and neighbour
#: mass; every xi / mass tried was stable to 0.8 too), spring_literal 1.1, hertz_mindlin
#: 0.5. At full size (bench/creep_limit.py: 1500 discs compacted under 400 kPa) the spring
#: law's specimen creeps under the plate at 0.8 and comes to rest at 0.75; hertz_mindlin
#: comes to rest at 0.4 and lost atoms at 0.44 (100 kPa, the plate's first impact).
#: The spring figures were measured on pair granular (now ``spring_builtin``); ``spring``
#: (gran/distance) has the same normal law and the same tangential spring up to the
#: differences in custom_pair/README.md and keeps that limit until it is re-measured.
#: Under normal_reading "power15" the ratio uses the tangent stiffness at the working
#: force (:func:`tangent_stiffness`). Cases beyond these are warned about, and so are
#: runs (shearbox.stability).
STABLE_DT_RATIO: dict[str, float] = {
    "spring": 0.75, "spring_builtin": 0.75, "distance": 0.8, "spring_literal": 1.1,
    "hertz_mindlin": 0.4,
}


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

    law: one of LAW_NAMES.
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

    An option that has no effect under the law (mass, xi, wall_group) is refused
    (ValueError) rather than ignored.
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

    def __post_init__(self) -> None:
        if self.law not in LAW_NAMES:
            raise ValueError(f"unknown contact law {self.law!r}; expected one of {LAW_NAMES}")
        if self.mass is not None and self.mass not in MASS_OPTIONS:
            raise ValueError(f"mass must be one of {MASS_OPTIONS}, got {self.mass!r}")
        if self.normal_reading not in NORMAL_READINGS:
            raise ValueError(f"normal_reading must be one of {NORMAL_READINGS}, "
                             f"got {self.normal_reading!r}")
        if self.normal_reading != "linear" and self.law not in GRAN_DISTANCE_LAWS:
            raise ValueError(
                f"law {self.law!r} refuses normal_reading {self.normal_reading!r}: "
                + ("hertz_mindlin is its own Hertzian reading of kn, ks (matched at the "
                   "working force)" if self.law == "hertz_mindlin" else
                   "pair granular's hooke normal model is linear")
                + f"; only {GRAN_DISTANCE_LAWS} take it")
        # options that would have no effect are refused, not ignored
        if self.law != "distance":
            for name in ("mass", "xi", "wall_group"):
                if getattr(self, name) is not None:
                    raise ValueError(
                        f"{name} = {getattr(self, name)!r} has no effect under law "
                        f"{self.law!r} (it enters only the distance conversion's eq. 7); "
                        "leave it None")
        if self.law in GRAN_DISTANCE_LAWS and self.reference_mass_kg is not None:
            raise ValueError(
                f"reference_mass_kg = {self.reference_mass_kg!r} has no effect under law "
                f"{self.law!r} (gran/distance damps every pair with its own m_eff); leave it None")
        if self.law != "hertz_mindlin":
            for name in ("hertz_working_force_n", "hertz_reference_radius_m"):
                if getattr(self, name) is not None:
                    raise ValueError(f"{name} = {getattr(self, name)!r} has no effect under "
                                     f"law {self.law!r} (hertz_mindlin only); leave it None")
        if self.law == "distance" and self.mass == "reduced" and self.wall_group is not None:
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
        if self.law == "hertz_mindlin" and (
            self.hertz_working_force_n is None or self.hertz_reference_radius_m is None
        ):
            raise ValueError(
                "law 'hertz_mindlin' needs hertz_working_force_n and hertz_reference_radius_m "
                "(the contact at which its stiffness matches kn, ks)"
            )
        if self.wall_group is not None and (
            not isinstance(self.wall_group, str) or not self.wall_group.strip()
            or any(ch.isspace() for ch in self.wall_group)
        ):
            raise ValueError(f"wall_group must be a LAMMPS group name, got {self.wall_group!r}")
        if self.smooth_group is not None:
            if self.law not in GRAN_DISTANCE_LAWS:
                raise ValueError(
                    f"law {self.law!r} (pair granular) cannot make some walls frictionless: "
                    f"smooth_group = {self.smooth_group!r} needs a gran/distance law "
                    f"({', '.join(GRAN_DISTANCE_LAWS)})")
            if (not isinstance(self.smooth_group, str) or not self.smooth_group.strip()
                    or any(ch.isspace() for ch in self.smooth_group)):
                raise ValueError(f"smooth_group must be a LAMMPS group name, got {self.smooth_group!r}")


def _check_number(name: str, value: object) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ValueError(f"{name} must be a finite number, got {value!r}")


def _g(x: float) -> str:
    """A number as LAMMPS reads it back exactly."""
    return repr(float(x))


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


def pair_commands(spec: ContactSpec) -> list[str]:
    """The LAMMPS lines (pair_style, pair_coeff, and any comm_modify the law needs)."""
    lines = ["comm_modify vel yes"]
    cut = _g(spec.max_contact_distance_m)
    if spec.law == "spring_builtin":
        if spec.cohesion_n != 0.0:
            raise ValueError("law 'spring_builtin' has no cohesion; cohesion_n must be 0")
        model, coeff, xgammat = granular_damping(spec, spec.ks_n_per_m / spec.kn_n_per_m)
        lines += [
            f"pair_style granular {cut}",
            f"pair_coeff * * hooke {_g(spec.kn_n_per_m)} {_g(coeff)} "
            f"tangential linear_history {_g(spec.ks_n_per_m)} {_g(xgammat)} {_g(spec.mu)} "
            f"damping {model}",
        ]
    elif spec.law == "hertz_mindlin":
        if spec.cohesion_n != 0.0:
            raise ValueError("law 'hertz_mindlin' has no cohesion; cohesion_n must be 0")
        hm = hertz_material(spec)
        model, coeff, xgammat = granular_damping(spec, hm["kt"] / hm["K"])
        lines += [
            f"pair_style granular {cut}",
            f"pair_coeff * * hertz/material {_g(hm['E'])} {_g(coeff)} {_g(hm['nu'])} "
            f"tangential mindlin {_g(hm['kt'])} {_g(xgammat)} {_g(spec.mu)} "
            f"damping {model}",
        ]
    else:
        # gran/distance: only the keywords that act under the law (the style refuses others)
        style = (
            f"pair_style gran/distance {_g(spec.kn_n_per_m)} {_g(spec.ks_n_per_m)} "
            f"{_g(spec.damping_ratio_normal)} {_g(spec.damping_ratio_tangential)} "
            f"{_g(spec.mu)} tangential {spec.law} normal {spec.normal_reading}"
        )
        if spec.law == "distance":
            style += f" mass {spec.mass or 'neighbor'} xi {_g(2.0 if spec.xi is None else spec.xi)}"
            if spec.wall_group is not None:
                style += f" walls {spec.wall_group}"
        if spec.smooth_group is not None:
            style += f" smooth {spec.smooth_group}"
        style += f" cohesion {_g(spec.cohesion_n)} cutoff {cut}"
        lines += [style, "pair_coeff * *"]
    return lines
