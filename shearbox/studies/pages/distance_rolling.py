"""The distance conversion resists pure rolling; its xi term vanishes at twice the rolling spin.

Eq. (7)-(8), as gran/distance computes it (custom_pair/README.md), below the Coulomb cap:

    f_s = (xi/dt) M (vt + (I/(m a^2)) vth) + c_s vs,      vs = vt + vth,

with I/(m a^2) = 1/2 for discs. The xi term acts on vt + vth/2, not on the slip vs. So:

* pure rolling (vs = 0, vth = -vt) leaves vt + vth/2 = vt/2: a force xi M vt / (2 dt),
  where an incremental spring law (history spring and dashpot on the slip) gives none;
* sliding with vth = -2 vt (the spin of twice the rolling rate, in the rolling sense)
  makes the xi term vanish: only the dashpot c_s vs is left.

Set-up (the creep test's, with rotation free). Disc A (id 1, radius 1.5 mm, 1 cm thick
quartz, m_A = 1.8732e-4 kg) rests on disc B (id 2) of radius 1 m, not integrated (zero
velocity and spin throughout). B is NOT in a `walls` group, so the masses are the plain
two-body ones and do not depend on gran/distance's wall rule: M and c_s below are what
the law gives for two real discs of masses m_A and m_B, the dashpot using their reduced
mass m_eff = m_A m_B / (m_A + m_B) under both the old and the new wall rule. A is
integrated by `fix nve/sphere disc` (translation and spin) and pressed towards B's centre
by F_N = 1000 N (an atom-style `fix addforce`, so the load stays central as A moves: a
uniform-gravity load would tilt against the contact normal by x/R_B and need a rolling
friction force of F_N x / (3 R_B) from any law), starting at the overlap F_N / k_n.

Frame of the paper seen from A (i = A, j = B): n = (0, -1), s = (1, 0), so with A's
velocity v_x and spin w (counter-clockwise positive)

    vt = (v_B - v_A).s = -v_x,     vth = -(a_A w_A + a_B w_B) = -a w,

and the force on A along x is f_s, its torque T = f_s a (full radius). Rolling to +x is
clockwise: v_x = -a w. Writing X = v_x + a w / 2 and S = v_x + a w (the slip of A's
contact point over B), below the cap

    f_s = -G X - c_s S,     G = xi M / dt.

Masses (B not a wall): `mass neighbor`: M = m_B (its I/a^2 = m_B/2); `mass reduced`:
M = m_eff. Dashpot: c_s = 2 h_s sqrt(m_eff k_s) in both.

What A does (velocity Verlet; the pair sees the half-step velocities): per step
m dv_x = f_s dt and I dw = f_s a dt, so dX = 2 f_s dt / m and dS = 3 f_s dt / m. Two
consequences, both checked against the runs:

* v_x - a w / 2 (the angular momentum about the contact point over m) and S - 1.5 X are
  conserved whatever f_s is.
* With G dt / m_A < 1 the map of X converges, to the state where f_s = 0:
  X* = -c_s K / (G + 1.5 c_s), S* = 1.5 X* + K, K = S0 - 1.5 X0. A disc set rolling
  (X0 = v/2, S0 = 0) ends sliding without friction (f_s = 0, S* ~ -0.74 v) with a spin
  of about twice the rolling rate: v_x* = 2X* - S*, a w* = 2(S* - X*). Its kinetic
  energy *rises*, by 12.5 % without the dashpot (0.75 m v^2 -> 0.84375 m v^2): the xi
  term does work on the slip it creates.
  At the paper's xi = 2 (G dt / m = 2 for M = m_A) the same map multiplies X by about -3
  a step, so the force reaches the cap within a few steps: below the cap only the first
  steps exist, and those are compared.

Figures: ``.venv/bin/python -m pytest tests/engine/test_distance_rolling.py -q -s``
prints each comparison; ``bench/distance_rolling.py`` prints them as the tables of
docs/distance_law.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from shearbox.physics.laws import LAWS, ContactSpec, pair_commands
from shearbox.studies.pages.two_discs import FN, H, KN, KS, M_A, MU, RA, RB, header, placed, run_variables

V = 0.01  # A's initial speed along +x [m/s]
DT = 1e-7
CAP = MU * FN


@dataclass(frozen=True)
class Setup:
    """The law's mass option and B's mass (B is never in a walls group)."""

    label: str
    mass: str
    mass_b: float

    @property
    def m_eff(self) -> float:
        """The real reduced mass of A and B: what both dashpots use."""
        return M_A * self.mass_b / (M_A + self.mass_b)

    @property
    def big_m(self) -> float:
        """M of eq. (7): the neighbour's mass, or m_eff with `mass reduced`."""
        return self.mass_b if self.mass == "neighbor" else self.m_eff


SETUPS = [
    Setup("neighbor, m_B = m_A", "neighbor", M_A),
    Setup("reduced, m_B = 1000 m_A", "reduced", 1000.0 * M_A),
]


def coefficients(setup: Setup, xi: float, hs: float = H) -> tuple[float, float]:
    """(G, c_s) = (xi M / dt, 2 h_s sqrt(m_eff k_s))."""
    return xi * setup.big_m / DT, 2.0 * hs * math.sqrt(setup.m_eff * KS)


def law_force(g: float, cs: float, vx: float, aw: float) -> float:
    """Eq. (7)-(8) on A below the cap: -G (v_x + a w/2) - c_s (v_x + a w)."""
    return -g * (vx + 0.5 * aw) - cs * (vx + aw)


def predicted(g: float, cs: float, vx0: float, aw0: float, steps: int) -> dict[str, np.ndarray]:
    """The analytic trajectory under velocity Verlet (fix nve/sphere disc): f_s, v_x and
    a w at the full steps 0..steps, as the thermo prints them. Step 0's force uses the
    initial (full-step) velocities, every later one the half-step velocities."""
    k_v = DT / (2.0 * M_A)  # half a step of translation per unit force
    k_w = DT / M_A  # half a step of a w per unit force: (dt/2) a^2 / I = dt / m for a disc
    f = law_force(g, cs, vx0, aw0)
    fs, vs, ws = [f], [vx0], [aw0]
    uh, wh = vx0 + k_v * f, aw0 + k_w * f
    for _ in range(steps):
        f = law_force(g, cs, uh, wh)
        v, w = uh + k_v * f, wh + k_w * f
        fs.append(f), vs.append(v), ws.append(w)
        uh, wh = v + k_v * f, w + k_w * f
    return {"fs": np.array(fs), "vx": np.array(vs), "aw": np.array(ws)}


def fixed_point(g: float, cs: float, vx0: float, aw0: float) -> dict[str, float]:
    """The state the convergent map ends in (f_s = 0), from the two conserved sums."""
    x0, s0 = vx0 + 0.5 * aw0, vx0 + aw0
    k = s0 - 1.5 * x0
    x = -cs * k / (g + 1.5 * cs)
    s = 1.5 * x + k
    return {"X": x, "S": s, "vx": 2.0 * x - s, "aw": 2.0 * (s - x)}


def kinetic_energy(vx: float, aw: float) -> float:
    """1/2 m v^2 + 1/2 I w^2 with I = m a^2 / 2."""
    return 0.5 * M_A * vx**2 + 0.25 * M_A * aw**2


def run_disc(engine, folder, spec: ContactSpec, mass_b: float, vx0: float, aw0: float,
             steps: int) -> dict[str, np.ndarray]:
    """Every step's x, y, v_x, v_y, a w and torque of A; f_s = T / a for gran/distance."""
    deck = header(lo=-3.0, hi=3.0, ntypes=2) + "\n".join(
        [
            *placed(mass_b),
            f"set atom 1 vx {vx0!r} omega 0 0 {aw0 / RA!r}",
            "group grain id 1",
            *pair_commands(spec),
            "neighbor 0.001 nsq",  # a cutoff of 2 m: two atoms need no bins
            "fix 1 grain nve/sphere disc",
            # the load points at B's centre (the origin) wherever A is
            "variable rr atom sqrt(x*x+y*y)",
            f"variable lx atom {-FN!r}*x/v_rr",
            f"variable ly atom {-FN!r}*y/v_rr",
            "fix 2 grain addforce v_lx v_ly 0.0",
            "fix 3 all enforce2d",
            "compute om all property/atom omegaz",
            "compute tq all property/atom tqz",
            "variable x equal x[1]",
            "variable y equal y[1]",
            "variable vx equal vx[1]",
            "variable vy equal vy[1]",
            "variable w equal c_om[1]",
            "variable t equal c_tq[1]",
            f"timestep {DT!r}",
            "thermo_style custom step v_x v_y v_vx v_vy v_w v_t",
            "thermo_modify format float %.17g",
            "thermo 1",
            f"run {steps}",
        ]
    ) + "\n"
    out = run_variables(engine, folder, deck)
    out["aw"] = RA * out["w"]
    out["fs"] = out["t"] / RA  # gran/distance: T_i = f_s a_i (full radius)
    return out


def distance_spec(setup: Setup, xi: float, hs: float = H) -> ContactSpec:
    return ContactSpec("distance", KN, KS, MU, H, hs, 2 * RB + 0.01, mass=setup.mass, xi=xi)


def rolling(engine, folder, setup: Setup, xi: float, steps: int, hs: float = H):
    """A set rolling to +x: v_x = V, a w = -V."""
    return run_disc(engine, folder, distance_spec(setup, xi, hs), setup.mass_b, V, -V, steps)


def twice_rolling(engine, folder, setup: Setup, xi: float, steps: int, hs: float = H):
    """A sliding to +x with twice the rolling spin: v_x = V, a w = -2 V (vt + vth/2 = 0)."""
    return run_disc(engine, folder, distance_spec(setup, xi, hs), setup.mass_b, V, -2 * V, steps)


def below_cap_steps(pred: dict[str, np.ndarray]) -> int:
    """The number of leading steps whose predicted force is below the cap."""
    over = np.nonzero(np.abs(pred["fs"]) >= CAP)[0]
    return int(over[0]) if over.size else len(pred["fs"])


#: the incremental spring as shearbox names it: "spring" (pair granular hooke +
#: linear_history; gran/distance `tangential spring` once that lands, with the built-in
#: one kept as "spring_builtin"); every one present is checked
SPRING_LAWS = [law for law in ("spring", "spring_builtin") if law in LAWS]


def spring_run(engine, folder, law: str, steps: int) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """The rolling disc under a spring law; (run, f_s from the torque)."""
    spec = ContactSpec(law, KN, KS, MU, H, H, 2 * RB + 0.01)
    out = run_disc(engine, folder, spec, M_A, V, -V, steps)
    builtin = any(line.startswith("pair_style granular") for line in pair_commands(spec))
    lever = RA - 0.5 * FN / KN if builtin else RA  # pair granular's lever is a - delta/2
    return out, out["t"] / lever
