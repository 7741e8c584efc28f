"""Two equal discs head-on on LIGGGHTS, with the contact lines shearbox writes for the
``spring`` law (shearbox.engines.liggghts.contact_lines): restitution and contact duration against
the linear spring-dashpot formulas, within 1 %:

    e = exp(-pi h / sqrt(1 - h^2)),   t_c = pi / sqrt((k_n / m_eff) (1 - h^2)),

m_eff = m/2. LIGGGHTS's dashpot is per unit mass (gamma = 2 h sqrt(k_n / m_ref)), and
shearbox takes m_ref = the reduced mass of two reference grains, here the discs themselves,
so the damping ratio is h exactly."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

from shearbox.engines import liggghts
from shearbox.physics.laws import ContactSpec, hertz_material

pytestmark = pytest.mark.liggghts

RADIUS = 1.5e-3
AREAL_DENSITY = 26.5          # 2650 kg/m^3 x 1 cm
KN, KS, MU = 1.0e8, 2.5e7, 0.51
V_REL = 0.2
DT = 4e-9


def head_on(exe, folder, h, steps=2500, law="spring", dt=None, **options):
    dt = DT if dt is None else dt
    mass = AREAL_DENSITY * math.pi * RADIUS**2
    spec = ContactSpec(law, KN, KS, MU, h, h, 4 * RADIUS, **options)
    lines = liggghts.contact_lines(spec, mass, {1: mass, 2: mass, 3: mass, 4: mass})
    x0 = RADIUS + 0.5e-7
    deck = "\n".join([
        "units si", "dimension 2", "boundary f f p", "atom_style granular",
        "atom_modify map array", "newton off",
        "region box block -0.01 0.01 -0.01 0.01 -0.002 0.002 units box",
        "create_box 4 box",
        f"create_atoms 1 single {-x0!r} 0 0 units box",
        f"create_atoms 1 single {x0!r} 0 0 units box",
        f"set atom * diameter {2 * RADIUS!r}",
        f"set type 1 density {AREAL_DENSITY!r}",
        f"set atom 1 vx {V_REL / 2!r}", f"set atom 2 vx {-V_REL / 2!r}",
        *lines,
        "neighbor 0.0005 bin", "neigh_modify delay 0",
        "fix integrate all nve/sphere", "fix flat all enforce2d",
        f"timestep {dt!r}",
        "variable d equal x[2]-x[1]", "variable v1 equal vx[1]", "variable v2 equal vx[2]",
        "variable s equal step", "variable m equal mass[1]",
        'fix out all print 1 "${s} ${d} ${v1} ${v2} ${m}" file series.txt screen no',
        f"run {steps}", "",
    ])
    folder.mkdir(parents=True, exist_ok=True)
    (folder / "in.test").write_text(deck)
    proc = subprocess.run([str(exe), "-in", "in.test", "-log", "log.test", "-nocite",
                           "-screen", "none"], cwd=folder, capture_output=True, text=True,
                          timeout=120)
    log = (folder / "log.test").read_text() if (folder / "log.test").exists() else ""
    assert proc.returncode == 0 and "ERROR" not in log, log[-2000:] + proc.stdout[-2000:]
    data = np.loadtxt(folder / "series.txt", comments="#")
    step, d, v1, v2, m = data.T
    assert m[0] == pytest.approx(mass, rel=1e-12), "disc mass is not rho t pi r^2"
    touching = np.nonzero(d < 2 * RADIUS)[0]
    assert touching.size > 0, "the discs never touched"
    first, last = touching[0], touching[-1]
    assert last < len(d) - 1, "still in contact at the end of the run"

    def crossing(k0, k1):
        frac = (2 * RADIUS - d[k0]) / (d[k1] - d[k0])
        return (step[k0] + frac * (step[k1] - step[k0])) * dt

    duration = crossing(last, last + 1) - crossing(first - 1, first)
    return (v2[-1] - v1[-1]) / V_REL, duration


@pytest.mark.parametrize("h", [0.0, 0.215, 0.5])
def test_spring_restitution_and_duration(liggghts_exe, tmp_path, h):
    mass = AREAL_DENSITY * math.pi * RADIUS**2
    m_eff = mass / 2
    e_theory = math.exp(-math.pi * h / math.sqrt(1 - h * h))
    t_theory = math.pi / math.sqrt(KN / m_eff * (1 - h * h))
    e, t_c = head_on(liggghts_exe, tmp_path, h)
    assert e == pytest.approx(e_theory, rel=0.01)
    assert t_c == pytest.approx(t_theory, rel=0.01)


def hertz_reference(spec, h, v0=V_REL):
    """Restitution and duration of two equal discs under LIGGGHTS's documented Hertz law,
    integrated (scipy): m_eff d'' = -(4/3) Y* sqrt(R) d^1.5 - gamma d', Y* = E / (2 (1 - nu^2)),
    R = r/2, gamma = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R d) m_eff),
    beta = ln e / sqrt(ln^2 e + pi^2), e the restitution shearbox gives it."""
    from scipy.integrate import solve_ivp

    hm = hertz_material(spec)
    y_star = hm["E"] / (2 * (1 - hm["nu"] ** 2))
    r_eff, m_eff = RADIUS / 2, AREAL_DENSITY * math.pi * RADIUS**2 / 2
    e = liggghts.restitution(h)
    beta = math.log(e) / math.sqrt(math.log(e) ** 2 + math.pi**2)

    def rhs(t, y):
        d, v = max(y[0], 0.0), y[1]
        gamma = -2 * math.sqrt(5 / 6) * beta * math.sqrt(2 * y_star * math.sqrt(r_eff * d) * m_eff)
        return [v, (-(4 / 3) * y_star * math.sqrt(r_eff) * d**1.5 - gamma * v) / m_eff]

    def apart(t, y):
        return y[0]
    apart.terminal, apart.direction = True, -1
    sol = solve_ivp(rhs, (0, 1e-3), [0.0, v0], events=apart, rtol=1e-11, atol=1e-20,
                    first_step=1e-12, max_step=1e-8)
    t_end = sol.t_events[0][0]
    return -sol.y_events[0][0][1] / v0, t_end, e


def test_hertz_restitution_and_duration(liggghts_exe, tmp_path):
    h = 0.215
    options = {"hertz_working_force_n": 3.0, "hertz_reference_radius_m": RADIUS}
    spec = ContactSpec("hertz_mindlin", KN, KS, MU, h, h, 4 * RADIUS, **options)
    e_ref, t_ref, e_given = hertz_reference(spec, h)
    assert e_ref == pytest.approx(e_given, rel=1e-3)    # the reference is LIGGGHTS's law
    e, t_c = head_on(liggghts_exe, tmp_path, h, steps=4000, law="hertz_mindlin", dt=1e-9,
                     **options)
    assert e == pytest.approx(e_given, rel=0.01)
    assert t_c == pytest.approx(t_ref, rel=0.01)
