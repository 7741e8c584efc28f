"""Wall and plate contacts: the dashpots use the real reduced mass of the two discs.

The rule (custom_pair/README.md, "Walls"; shearbox/physics/laws.py, "Wall and plate contacts"):
every law damps a contact with m_eff = m_i m_j / (m_i + m_j) of the two discs, walls and
plate included; only eq. (7) of the distance law (mass neighbor) lets a wall neighbour count
as having the grain's own mass. So a grain bouncing head-on on a free disc of any mass,
wall group or not, has the two-body oscillator's restitution and duration:

    e = exp(-pi h / sqrt(1 - h^2)),   t_c = pi / sqrt((k_n / m_eff) (1 - h^2)).

Two partners, as in the box: a box-wall disc of 100 largest grains (m_eff = 0.99 m_i, so
the old mirror rule m_i/2 would have given the damping ratio 0.71 h and e = 0.62 instead of
0.50 at h = 0.215) and a plate disc of a third of a d50 grain (m_eff = 0.25 m_i). Both discs
are integrated (the partner's own inertia is part of the two-body problem), and the partner
is in the walls group where the law takes one.
"""

from __future__ import annotations

import math

import pytest

from engine_helpers import KN, KS, MU, disc_mass, header, run_lammps, thermo_table
from shearbox.physics.laws import ContactSpec, pair_commands

pytestmark = pytest.mark.lammps

R_GRAIN = 1.5e-3          # a d50 grain of the paper (3 mm)
R_WALL = 0.5e-3           # wall and plate discs: d_min / 2
M_GRAIN = disc_mass(R_GRAIN)
PARTNERS = {
    "box wall (100 x largest grain)": 100 * disc_mass(2.0e-3),
    "plate disc (1/3 d50 grain)": M_GRAIN / 3,
}
V_REL = 0.2
DT = 4e-9
H = 0.215

LAWS = [
    ("spring", {}),
    ("spring_builtin", {}),
    ("distance", {"mass": "neighbor", "wall_group": "walls"}),
    ("distance", {"mass": "reduced"}),
    ("spring_literal", {}),
]


def bounce(engine, folder, lines, m_partner, steps=2500):
    """Restitution and contact duration of the grain (id 1) on the partner (id 2)."""
    gap = 1e-7
    x1 = -(R_GRAIN + gap / 2)
    x2 = R_WALL + gap / 2
    deck = header(ntypes=2) + "\n".join([
        f"create_atoms 1 single {x1!r} 0 0",
        f"create_atoms 2 single {x2!r} 0 0",
        f"set atom 1 diameter {2 * R_GRAIN!r}",
        f"set atom 2 diameter {2 * R_WALL!r}",
        "set atom 1 density/disc 26.5",
        f"set atom 2 mass {m_partner!r}",
        "group walls type 2",
        "velocity all set 0 0 0",
        f"set atom 1 vx {V_REL!r}",
        *lines,
        "fix 1 all nve/sphere disc",
        "fix 2 all enforce2d",
        "variable d equal x[2]-x[1]",
        "variable v1 equal vx[1]",
        "variable v2 equal vx[2]",
        f"timestep {DT!r}",
        "thermo_style custom step v_d v_v1 v_v2",
        "thermo_modify format float %.17g",
        "thermo 1",
        f"run {steps}",
    ]) + "\n"
    data = thermo_table(run_lammps(engine, folder, deck))[-1]
    d, step = data["v_d"], data["Step"]
    contact = R_GRAIN + R_WALL
    touching = (d < contact).nonzero()[0]
    assert touching.size > 0, "never touched"
    first, last = touching[0], touching[-1]
    assert last < len(d) - 1, "still in contact at the end of the run"

    def crossing(k0, k1):
        frac = (contact - d[k0]) / (d[k1] - d[k0])
        return (step[k0] + frac * (step[k1] - step[k0])) * DT

    duration = crossing(last, last + 1) - crossing(first - 1, first)
    restitution = (data["v_v2"][-1] - data["v_v1"][-1]) / V_REL
    return restitution, duration


@pytest.mark.parametrize("partner", sorted(PARTNERS))
@pytest.mark.parametrize("law,kw", LAWS, ids=[f"{law}-{kw.get('mass', '')}" for law, kw in LAWS])
def test_wall_and_plate_contacts_use_the_real_reduced_mass(engine, tmp_path, law, kw, partner):
    m_partner = PARTNERS[partner]
    m_eff = M_GRAIN * m_partner / (M_GRAIN + m_partner)
    e_formula = math.exp(-math.pi * H / math.sqrt(1 - H * H))
    t_formula = math.pi / math.sqrt(KN / m_eff * (1 - H * H))
    spec = ContactSpec(law, KN, KS, MU, H, H, 2 * R_GRAIN, **kw)
    e, t = bounce(engine, tmp_path, pair_commands(spec), m_partner)
    # what the old mirror rule (m_eff = m_i / 2 at a wall) would have given
    h_mirror = H * math.sqrt(0.5 * M_GRAIN / m_eff)
    e_mirror = math.exp(-math.pi * h_mirror / math.sqrt(1 - h_mirror**2))
    print(f"{law} {kw} on {partner}: m_eff/m_i = {m_eff / M_GRAIN:.4f}: e = {e:.5f} "
          f"(formula {e_formula:.5f}; mirror rule {e_mirror:.5f}), t = {t:.5e} s "
          f"(formula {t_formula:.5e})")
    assert e == pytest.approx(e_formula, rel=0.005)
    assert t == pytest.approx(t_formula, rel=0.005)
    assert abs(e - e_mirror) > 5 * 0.005 * e_formula  # the test tells the two rules apart
