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

again proportional to dt (G ~ 1/dt). ``test_paper_xi_two_step_cycle`` checks that.

Figures: ``.venv/bin/python -m pytest tests/engine/test_distance_creep.py -q -s`` prints one
line per case; ``bench/distance_creep.py`` prints them as a table.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pytest

from engine_helpers import KN, KS, MU, disc_mass, header, run_lammps, thermo_table
from shearbox.laws import ContactSpec, pair_commands

pytestmark = pytest.mark.lammps

RA = 1.5e-3  # the grain: a 3 mm disc
RB = 1.0  # the fixed disc: a floor at the grain's scale
FN = 1000.0  # normal load on A [N]
F_PUSH = 0.4 * MU * FN  # tangential push on A [N], below the cap mu F_N
H = 0.215  # the paper's damping ratio (h_n = h_s)
M_A = disc_mass(RA)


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
    delta0 = FN / KN
    distance = case.law == "distance"
    spec = ContactSpec(
        case.law, KN, KS, MU, H, H, 2 * RB + 0.01,
        mass=case.mass if distance else None, xi=case.xi if distance else None,
        wall_group="wall" if (case.walls and distance and case.mass == "neighbor") else None,
    )
    deck = header(lo=-3.0, hi=3.0, ntypes=2) + "\n".join(
        [
            f"create_atoms 1 single 0 {RA + RB - delta0!r} 0",
            "create_atoms 2 single 0 0 0",
            f"set atom 1 diameter {2 * RA!r}",
            f"set atom 2 diameter {2 * RB!r}",
            "set atom 1 density/disc 26.5",
            f"set atom 2 mass {case.mass_b!r}",
            "velocity all set 0 0 0",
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
    data = thermo_table(run_lammps(engine, folder, deck))[-1]
    out = {k[2:]: v for k, v in data.items() if k.startswith("v_")}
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

TOL = 1e-3  # the geometric error (tilt of the normal) is below 2e-4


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


@pytest.mark.parametrize("case", CREEP_CASES, ids=lambda c: f"{c.label} xi{c.xi} dt{c.dt:g}")
def test_distance_law_creeps_at_the_analytic_speed(engine, tmp_path, case):
    big_m, _ = law_masses(case)
    g, cs = drag(case)
    assert g * case.dt / M_A < 2.0, "case must lie where the fixed point is stable"
    m = measure_creep(engine, tmp_path, case)
    v = creep_speed(case)
    print(f"\n{case.label:26s} xi {case.xi:3g} dt {case.dt:.0e}: M/m_A {big_m / M_A:.3f} "
          f"c_s {cs:.2f} N s/m  v formula {v:.6e}  measured {m['v']:.6e} "
          f"(rel {m['v'] / v - 1:+.1e}); without c_s {creep_speed_without_dashpot(case):.6e}")
    assert m["w_max"] == 0.0  # no spin, so vth = 0 exactly
    # below the cap throughout: the law's linear branch, not Coulomb sliding
    assert m["fs_max"] < MU * FN
    # steady: the same speed in both quarters of the second half
    assert m["v_second"] == pytest.approx(m["v_first"], rel=TOL)
    # the analytic creep speed, dashpot included
    assert m["v"] == pytest.approx(v, rel=TOL)
    assert m["vx_end"] == pytest.approx(v, rel=TOL)
    # and the pair force balances the push
    assert m["fs_end"] == pytest.approx(-F_PUSH, rel=TOL)


def test_creep_speed_scales_as_dt_over_xi(engine, tmp_path):
    """v xi M / (F dt) is 1 / (1 + c_s dt / (xi M)) for every (xi, dt): within 5% of 1, and
    equal for equal dt / xi up to that dashpot term."""
    walls = [c for c in CREEP_CASES if c.label == "walls, neighbor"]
    speeds = {(c.xi, c.dt): measure_creep(engine, tmp_path / f"{c.xi}_{c.dt}", c)["v"]
              for c in walls}
    for c in walls:
        scaled = speeds[(c.xi, c.dt)] / creep_speed_without_dashpot(c)
        expected = 1.0 / (1.0 + drag(c)[1] * c.dt / (c.xi * M_A))
        print(f"\nxi {c.xi:g} dt {c.dt:.0e}: v xi M / (F dt) = {scaled:.5f} (formula {expected:.5f})")
        assert scaled == pytest.approx(expected, rel=TOL)
        assert 0.95 < scaled < 1.0
    # doubling dt doubles v, doubling xi halves it: ratios 2 and 1/2 up to the dashpot
    # term (2.2 % at the most here), which the formula carries
    by = {(c.xi, c.dt): c for c in walls}
    for a, b in [((0.5, 1e-7), (0.5, 2e-7)), ((0.5, 1e-7), (1.0, 1e-7)),
                 ((0.5, 1e-7), (1.0, 2e-7))]:
        ratio = speeds[b] / speeds[a]
        print(f"v{b} / v{a} = {ratio:.5f} (formula {creep_speed(by[b]) / creep_speed(by[a]):.5f}, "
              f"dt/xi ratio {(b[1] / b[0]) / (a[1] / a[0]):g})")
        assert ratio == pytest.approx(creep_speed(by[b]) / creep_speed(by[a]), rel=2 * TOL)
        assert ratio == pytest.approx((b[1] / b[0]) / (a[1] / a[0]), rel=0.03)


CYCLE_CASES = [Case("walls, neighbor", xi=2.0, dt=1e-7, steps=3000),
               Case("walls, neighbor", xi=2.0, dt=2e-7, steps=3000)]


@pytest.mark.parametrize("case", CYCLE_CASES, ids=lambda c: f"xi{c.xi} dt{c.dt:g}")
def test_paper_xi_two_step_cycle(engine, tmp_path, case):
    """xi = 2, M = m_A: the disc still creeps, on a cycle between the cap and the linear
    branch, at the mean speed v_cycle (about 1 % above F / G)."""
    g, _ = drag(case)
    assert g * case.dt / M_A > 2.0, "the fixed point should be unstable here"
    out = run_case(engine, tmp_path, case)
    n = case.steps
    v = mean_speed(out, case.dt, n - 1000, n)
    print(f"\nxi 2 dt {case.dt:.0e}: cycle formula {cycle_speed(case):.6e}  measured {v:.6e} "
          f"(rel {v / cycle_speed(case) - 1:+.1e}); F/G {creep_speed(case):.6e}")
    fs = out["fs"][n - 1000:]
    cap = MU * FN
    # every other step at the cap (|f_n| there differs from F_N by the normal dashpot, < 1e-4)
    assert np.max(np.abs(fs)) == pytest.approx(cap, rel=1e-3)
    at_cap = np.abs(np.abs(fs) - cap) < 1e-3 * cap
    assert 0.45 < at_cap.mean() < 0.55
    assert v == pytest.approx(cycle_speed(case), rel=TOL)
    assert abs(v / creep_speed(case) - 1.0) > 3 * TOL  # it is not the fixed point's speed


# ---------------------------------------------------------------- spring law: it stops

SPRING_CASES = [Case("spring", xi=0.0, dt=1e-7, steps=4000, law=law)
                for law in ("spring", "spring_builtin")] + \
               [Case("spring", xi=0.0, dt=2e-7, steps=2000, law=law)
                for law in ("spring", "spring_builtin")]


@pytest.mark.parametrize("case", SPRING_CASES, ids=lambda c: f"{c.law}-dt{c.dt:g}")
def test_spring_law_stops_at_f_over_ks(engine, tmp_path, case):
    """A disc pushed sideways below the cap: the incremental spring (gran/distance's and
    pair granular's) stops it at F / k_s, where the memoryless laws creep (above)."""
    out = run_case(engine, tmp_path, case)
    n = case.steps
    bound = F_PUSH / KS
    x_half, x_end = out["x"][n // 2], out["x"][-1]
    creep = cycle_speed(Case("walls, neighbor", xi=2.0, dt=case.dt))  # the paper's xi, measured above
    print(f"\nspring dt {case.dt:.0e}: F/k_s {bound:.6e} m  x at {n // 2} steps {x_half:.6e}, "
          f"at {n} steps {x_end:.6e} (rel {x_end / bound - 1:+.1e}); v_end {out['vx'][-1]:.1e} m/s; "
          f"the distance law (xi 2) would have moved {creep * n * case.dt:.3e} m")
    assert np.max(np.abs(out["fs"])) < MU * FN  # never slid
    assert x_end == pytest.approx(bound, rel=TOL)
    assert x_half == pytest.approx(bound, rel=TOL)  # bounded: no further motion
    assert abs(out["vx"][-1]) < 1e-6 * creep
