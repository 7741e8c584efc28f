"""No static friction in the distance conversion: a loaded contact creeps at a set speed.

Below the Coulomb cap, eq. (7)-(8) as gran/distance computes it is, per contact, a linear
dashpot on the slip velocity:

    f_s = (xi/dt) (M vt + (I/a^2) vth) + c_s (vt + vth),   c_s = 2 h_s sqrt(m_eff k_s).

With no spin (vth = 0) a disc pushed along the contact by a constant force F < mu|f_n|
therefore cannot stop: it slides at the speed where the drag balances F,

    v = F / G,   G = xi M / dt + c_s            (v = F dt / (xi M) without the dashpot),

so v is proportional to dt / xi. The built-in spring law (pair granular hooke +
linear_history, shearbox's law ``spring``) instead stops the same disc after a bounded
displacement F / k_s: static friction.

Set-up, the same for every case. Disc A (id 1, radius 1.5 mm, 1 cm thick quartz) rests on
disc B (id 2) of radius 1 m, which over the few micrometres A moves is a flat floor: the
tilt of the contact normal adds at most F_N x / R_B ~ 0.04 N to the 204 N push (2e-4).
B is not integrated (it stays put, zero velocity and spin); its mass is set by hand, so the
mass that eq. (7) uses can be chosen independently of its size. A is integrated by
``fix nve`` (translation only: its spin stays exactly 0, so vth = 0), pressed down by
F_N = 1000 N and pushed along +x by F = 0.4 mu F_N with ``fix addforce``, and starts at the
overlap F_N / k_n, at rest. Frame of the paper seen from A: n = (0, -1), s = (1, 0), so
vt = -v_A and the force on A along x is f_s.

Which mass enters (custom_pair/README.md): the dashpots always use the real
m_eff = m_A m_B / (m_A + m_B), B's hand-set mass included.
* ``walls`` (mass neighbor): B is a wall, so in eq. (7) it counts as having A's mass:
  M = m_A (as tests/engine/test_sliding.py also asserts).
* ``mass neighbor``, no walls: M = m_B.
* ``mass reduced``: M = m_eff (walls are refused with it: they would change nothing).

The per-step map of A's half-step velocity u (what velocity Verlet feeds the pair style)
is u' = u + (dt/m_A)(F - G u): it converges when G dt / m_A < 2, i.e. xi M / m_A <
2 - c_s dt / m_A. The creep cases use xi = 0.5 and 1. At the paper's xi = 2 with M = m_A the
fixed point is (just) unstable and A settles on a two-step cycle, one step at the cap
(f_s = -C, C = mu F_N), the next on the linear branch; from u_b = u_a + (dt/m_A)(F - C)
and u_a = u_b + (dt/m_A)(F - G u_b) its mean speed is

    v_cycle = (2F - C) / G + (C - F) dt / (2 m_A),

again proportional to dt (G ~ 1/dt). tests/engine/test_distance_creep.py checks each
formula here against the runs.

Figures: ``.venv/bin/python -m pytest tests/engine/test_distance_creep.py -q -s`` prints one
line per case; ``bench/distance_creep.py`` prints them as a table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shearbox.physics.laws import ContactSpec, pair_commands
from shearbox.studies.pages.two_discs import FN, H, KN, KS, M_A, MU, RB, header, placed, run_variables

F_PUSH = 0.4 * MU * FN  # tangential push on A [N], below the cap mu F_N


@dataclass(frozen=True)
class Case:
    """One creep run: the law's options, the step, and how long to run."""

    label: str
    xi: float
    dt: float
    mass: str = "neighbor"
    walls: bool = True
    mass_b: float = M_A  # B's own mass (matters only without walls)
    steps: int = 400
    law: str = "distance"


def law_masses(case: Case) -> tuple[float, float]:
    """(M, m_eff): the mass in eq. (7) and in the dashpots, from the README's rules:
    the dashpots use the real pair's m_eff; under mass neighbor a wall neighbour counts
    as having the grain's own mass in eq. (7)."""
    meff = M_A * case.mass_b / (M_A + case.mass_b)
    if case.mass == "neighbor":
        big_m = M_A if case.walls else case.mass_b
    else:
        big_m = meff
    return big_m, meff


def drag(case: Case) -> tuple[float, float]:
    """(G, c_s): the drag coefficient xi M / dt + c_s of the contact, and c_s alone."""
    big_m, meff = law_masses(case)
    cs = 2.0 * H * math.sqrt(meff * KS)
    return case.xi * big_m / case.dt + cs, cs


def creep_speed(case: Case) -> float:
    """The analytic steady slip speed F / G."""
    return F_PUSH / drag(case)[0]


def creep_speed_without_dashpot(case: Case) -> float:
    """F dt / (xi M): the distance term alone."""
    return F_PUSH * case.dt / (case.xi * law_masses(case)[0])


def cycle_speed(case: Case) -> float:
    """Mean speed of the two-step cycle when the fixed point is unstable (G dt / m_A > 2)."""
    g = drag(case)[0]
    cap = MU * FN
    return (2.0 * F_PUSH - cap) / g + (cap - F_PUSH) * case.dt / (2.0 * M_A)


def run_case(engine, folder, case: Case) -> dict[str, np.ndarray]:
    """Run one case; every step's x, vx, vy and spin of A and the pair's f_s on A."""
    distance = case.law == "distance"
    spec = ContactSpec(
        case.law, KN, KS, MU, H, H, 2 * RB + 0.01,
        mass=case.mass if distance else None, xi=case.xi if distance else None,
        wall_group="wall" if (case.walls and distance and case.mass == "neighbor") else None,
    )
    deck = header(lo=-3.0, hi=3.0, ntypes=2) + "\n".join(
        [
            *placed(case.mass_b),
            "group grain id 1",
            "group wall id 2",
            *pair_commands(spec),
            # binning refuses a cutoff of 2 m in this box; two atoms need no bins
            "neighbor 0.001 nsq",
            "fix 1 grain nve",  # translation only: omega of A stays 0
            f"fix 2 grain addforce {F_PUSH!r} {-FN!r} 0.0",
            "fix 3 all enforce2d",
            "compute om all property/atom omegaz",
            "variable x equal x[1]",
            "variable vx equal vx[1]",
            "variable vy equal vy[1]",
            "variable w equal c_om[1]",
            "variable fx equal fx[1]",
            f"timestep {case.dt!r}",
            "thermo_style custom step v_x v_vx v_vy v_w v_fx",
            "thermo_modify format float %.17g",
            "thermo 1",
            f"run {case.steps}",
        ]
    ) + "\n"
    out = run_variables(engine, folder, deck)
    out["fs"] = out["fx"] - F_PUSH  # fx[1] holds pair + addforce; B's floor pushes only in y
    return out


def mean_speed(out, dt: float, first: int, last: int) -> float:
    """Mean speed of A between two steps, from its positions (the half-step velocities)."""
    return (out["x"][last] - out["x"][first]) / ((last - first) * dt)


# ---------------------------------------------------------------- distance law: creep

CREEP_CASES = [
    Case("walls, neighbor", xi=0.5, dt=1e-7),
    Case("walls, neighbor", xi=1.0, dt=1e-7),
    Case("walls, neighbor", xi=0.5, dt=2e-7),
    Case("walls, neighbor", xi=1.0, dt=2e-7),
    Case("neighbor, m_B = 1.5 m_A", xi=0.5, dt=1e-7, walls=False, mass_b=1.5 * M_A),
    Case("reduced, m_B = 1.5 m_A", xi=1.0, dt=1e-7, mass="reduced", walls=False,
         mass_b=1.5 * M_A),
    Case("reduced, heavy B (100 m_A)", xi=1.0, dt=1e-7, mass="reduced", walls=False,
         mass_b=100 * M_A),
    Case("walls, neighbor, heavy B (100 m_A)", xi=0.5, dt=1e-7, mass_b=100 * M_A),
]


def measure_creep(engine, folder, case: Case) -> dict[str, float]:
    out = run_case(engine, folder, case)
    n = case.steps
    return {
        "v": mean_speed(out, case.dt, n // 2, n),  # second half of the run
        "v_first": mean_speed(out, case.dt, n // 2, 3 * n // 4),
        "v_second": mean_speed(out, case.dt, 3 * n // 4, n),
        "vx_end": float(out["vx"][-1]),
        "w_max": float(np.max(np.abs(out["w"]))),
        "fs_max": float(np.max(np.abs(out["fs"]))),
        "fs_end": float(out["fs"][-1]),
        "x_end": float(out["x"][-1]),
    }


CYCLE_CASES = [Case("walls, neighbor", xi=2.0, dt=1e-7, steps=3000),
               Case("walls, neighbor", xi=2.0, dt=2e-7, steps=3000)]

SPRING_CASES = [Case("spring", xi=0.0, dt=1e-7, steps=4000, law=law)
                for law in ("spring", "spring_builtin")] + \
               [Case("spring", xi=0.0, dt=2e-7, steps=2000, law=law)
                for law in ("spring", "spring_builtin")]
