"""A disc pressed on a fixed disc and sliding: forces and torques against formulas.

Disc A (id 1, radius a_A) sits on disc B (id 2, radius a_B) with overlap delta0. Neither
is integrated: positions stay put and the velocities/spins set in the deck are held, so
every step sees the same prescribed slip (a history spring builds up step by step).
Frame of the paper's Fig. 1 seen from A: n = (0, -1) from A to B, s = n turned 90 deg
counter-clockwise = (1, 0). Force on A = f_n n + f_s s, so F_A,x = f_s, F_A,y = -f_n.
A moving +x over B (or spinning counter-clockwise) slips +x at the contact, so friction
on A points -x: f_s = -mu |f_n|, and the torque on A is f_s a_A (clockwise); on B the force
is +mu|f_n| in x and its torque f_s a_B (also clockwise), as for two meshing gears.
"""

from __future__ import annotations

import math

import pytest

from engine_helpers import KN, KS, MU, disc_mass, header, run_lammps, thermo_table
from shearbox.physics import laws
from shearbox.physics.laws import ContactSpec, pair_commands

pytestmark = pytest.mark.lammps

RA, RB = 1.5e-3, 2.0e-3
DELTA0 = 1.0e-5
DT = 1e-7
H = 0.215


def slide(engine, folder, pair_lines, va=(0.0, 0.0), wa=0.0, wb=0.0, steps=50, extra=()):
    ya = RA + RB - DELTA0
    deck = header(ntypes=2) + "\n".join(
        [
            f"create_atoms 1 single 0 {ya!r} 0",
            "create_atoms 2 single 0 0 0",
            f"set atom 1 diameter {2 * RA!r}",
            f"set atom 2 diameter {2 * RB!r}",
            "set atom * density/disc 26.5",
            "velocity all set 0 0 0",
            f"set atom 1 vx {va[0]!r} vy {va[1]!r} omega 0 0 {wa!r}",
            f"set atom 2 omega 0 0 {wb!r}",
            "group wall type 2",
            *pair_lines,
            *extra,
            "compute tq all property/atom tqz",
            "variable fxa equal fx[1]",
            "variable fya equal fy[1]",
            "variable fxb equal fx[2]",
            "variable fyb equal fy[2]",
            "variable tqa equal c_tq[1]",
            "variable tqb equal c_tq[2]",
            f"timestep {DT!r}",
            "thermo_style custom step v_fxa v_fya v_tqa v_fxb v_fyb v_tqb",
            "thermo_modify format float %.17g",
            "thermo 1",
            f"run {steps}",
        ]
    ) + "\n"
    data = thermo_table(run_lammps(engine, folder, deck))[-1]
    return {k[2:]: v[-1] for k, v in data.items() if k.startswith("v_")}


def spec(law, **kw):
    return ContactSpec(law, KN, KS, MU, H, H, 2 * (RA + RB), **kw)


# (law, ContactSpec keywords): every gran/distance option and the built-in laws
CASES = [
    ("distance", {"mass": "neighbor"}),
    ("distance", {"mass": "reduced"}),
    ("spring_literal", {}),
    ("spring", {}),
    ("spring_builtin", {}),
    ("hertz_mindlin", {"hertz_working_force_n": 1000.0, "hertz_reference_radius_m": RA}),
]
GRAN_DISTANCE = tuple(name for name, record in laws.LAWS.items() if record.gran_distance)


def normal_force(law, lines):
    """|f_n| at overlap DELTA0 with no normal motion."""
    if law == "hertz_mindlin":
        words = lines[-1].split()
        young, nu = float(words[4]), float(words[6])
        big_k = 4.0 / 3.0 * young / (2 * (1 - nu * nu))
        return big_k * math.sqrt(RA * RB / (RA + RB)) * DELTA0**1.5
    return KN * DELTA0


@pytest.mark.parametrize("motion", ["translate+x", "spin_ccw", "translate-x", "spin_b_ccw"])
@pytest.mark.parametrize("law,kw", CASES)
def test_coulomb_limit_signs_and_torques(engine, tmp_path, law, kw, motion):
    # slip speeds large enough that every law reaches its Coulomb limit within the run
    u = 50.0
    va, wa, wb, direction = {
        "translate+x": ((u, 0.0), 0.0, 0.0, +1),
        "translate-x": ((-u, 0.0), 0.0, 0.0, -1),
        "spin_ccw": ((0.0, 0.0), u / RA, 0.0, +1),  # A's bottom moves +x
        "spin_b_ccw": ((0.0, 0.0), 0.0, u / RB, +1),  # B top moves -x (w x a_B y): same slip as A +x
    }[motion]
    lines = pair_commands(spec(law, **kw))
    out = slide(engine, tmp_path, lines, va=va, wa=wa, wb=wb)
    fn = normal_force(law, lines)
    fs = -direction * MU * fn  # on A along s = +x
    # levers: the paper's a_i for gran/distance; pair granular's documented a_i - delta/2
    la, lb = (RA, RB) if law in GRAN_DISTANCE else (RA - DELTA0 / 2, RB - DELTA0 / 2)
    tol = dict(rel=1e-9, abs=1e-9 * fn)
    assert out["fya"] == pytest.approx(fn, **tol)  # A pushed up
    assert out["fyb"] == pytest.approx(-fn, **tol)
    assert out["fxa"] == pytest.approx(fs, **tol)
    assert out["fxb"] == pytest.approx(-fs, **tol)
    assert out["tqa"] == pytest.approx(fs * la, rel=1e-9, abs=1e-9 * fn * RA)
    assert out["tqb"] == pytest.approx(fs * lb, rel=1e-9, abs=1e-9 * fn * RB)


@pytest.mark.parametrize("mass,walls", [("neighbor", False), ("neighbor", True),
                                        ("reduced", False)])
def test_distance_law_below_the_limit(engine, tmp_path, mass, walls):
    """Eq. (7)-(8) below the cap: f_s = (xi/dt)(M vt + I/a^2 vth) + c_s (vt + vth),
    vt = (v_B - v_A).s, vth = -(a_A w_A + a_B w_B), disc I/a^2 = M/2. The dashpot uses the
    real m_eff of A and B; with walls (mass neighbor) B counts as having A's mass in eq. (7)
    only (custom_pair/README.md, "Walls")."""
    va, wa, wb = (1.0e-6, 0.0), 0.3e-3, -0.1e-3
    extra_kw = {"wall_group": "wall"} if walls else {}
    lines = pair_commands(spec("distance", mass=mass, **extra_kw))
    out = slide(engine, tmp_path, lines, va=va, wa=wa, wb=wb, steps=3)
    ma, mb = disc_mass(RA), disc_mass(RB)
    meff = ma * mb / (ma + mb)             # dashpots: the real pair
    vt = 0.0 - va[0]
    vth = -(RA * wa + RB * wb)
    cs = 2 * H * math.sqrt(meff * KS)
    if mass == "neighbor":
        m_for_a = ma if walls else mb      # a wall neighbour takes the grain's own mass
        m_for_b = ma
    else:
        m_for_a = m_for_b = meff
    fs_a = 2.0 / DT * m_for_a * (vt + 0.5 * vth) + cs * (vt + vth)
    fs_b = 2.0 / DT * m_for_b * (vt + 0.5 * vth) + cs * (vt + vth)
    assert abs(fs_a) < MU * KN * DELTA0 and abs(fs_b) < MU * KN * DELTA0, "should be below the cap"
    print(f"mass {mass} walls {walls}: f_s on A {out['fxa']:.6e} (formula {fs_a:.6e}), "
          f"on B {-out['fxb']:.6e} (formula {fs_b:.6e})")
    assert out["fxa"] == pytest.approx(fs_a, rel=1e-9)
    assert out["tqa"] == pytest.approx(fs_a * RA, rel=1e-9)
    # B's own frame: s' = -s, force on B = -f_s' along x
    assert -out["fxb"] == pytest.approx(fs_b, rel=1e-9)
    assert out["tqb"] == pytest.approx(fs_b * RB, rel=1e-9)
    assert out["fya"] == pytest.approx(KN * DELTA0, rel=1e-9)


def test_spring_literal_below_the_limit(engine, tmp_path):
    """Eq. (1) literally: f_s = k_s (vs dt) sqrt(|vs dt|) + c_s vs."""
    va = (-0.02, 0.0)
    out = slide(engine, tmp_path, pair_commands(spec("spring_literal")), va=va, steps=3)
    ma, mb = disc_mass(RA), disc_mass(RB)
    meff = ma * mb / (ma + mb)
    vs = -va[0]
    step = vs * DT
    fs = KS * step * math.sqrt(abs(step)) + 2 * H * math.sqrt(meff * KS) * vs
    assert out["fxa"] == pytest.approx(fs, rel=1e-9)
    assert -out["fxb"] == pytest.approx(fs, rel=1e-9)
    assert out["tqa"] == pytest.approx(fs * RA, rel=1e-9)


def test_cohesion_and_pulling_normal_force(engine, tmp_path):
    """Cap = C + mu max(0, -f_n): a separating dashpot that makes f_n pull leaves C only."""
    cohesion = 3.0
    lines = pair_commands(spec("distance", cohesion_n=cohesion))
    ma, mb = disc_mass(RA), disc_mass(RB)
    meff = ma * mb / (ma + mb)
    # A moves away from B fast enough that the dashpot exceeds the spring: f_n > 0
    cn = 2 * H * math.sqrt(meff * KN)
    vy = 3 * KN * DELTA0 / cn
    out = slide(engine, tmp_path, lines, va=(50.0, vy), steps=1)
    fn = -KN * DELTA0 + cn * vy  # vn = (v_B - v_A).n with n = (0, -1): (0 - vy)(-1) = vy
    assert fn > 0
    assert out["fya"] == pytest.approx(-fn, rel=1e-9)
    assert out["fxa"] == pytest.approx(-cohesion, rel=1e-9)
