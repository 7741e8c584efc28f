"""Two equal discs head-on: restitution and contact duration against formulas.

Linear spring-dashpot (spring, spring_builtin, distance, spring_literal: the normal law is
the same):
    e = exp(-pi h / sqrt(1 - h^2)),   t_c = pi / sqrt((k_n / m_eff) (1 - h^2)).
Hertz (hertz_mindlin): F = K sqrt(R) delta^1.5. Undamped, t_c = 2 (delta_max / v0) *
(2/5) B(2/5, 1/2) with delta_max = (5 m_eff v0^2 / (4 K sqrt(R)))^(2/5), e = 1. Damped with
pair granular's tsuji model, eta = alpha sqrt(m_eff K sqrt(R delta)): its restitution and
duration come from integrating m_eff delta'' = -K sqrt(R) delta^1.5 - eta delta' (scipy,
tolerance 1e-11), an independent reference for what that damping model implies.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.special import beta

from engine_helpers import KN, KS, MU, disc_mass, header, run_lammps, thermo_table
from shearbox.physics.laws import ContactSpec, hertz_material, pair_commands

pytestmark = pytest.mark.lammps

RADIUS = 1.5e-3
V_REL = 0.2  # approach speed, m/s
DT = 4e-9


def head_on(engine, folder, pair_lines, dt=DT, v_rel=V_REL, steps=2500):
    gap = 1e-7
    x0 = RADIUS + gap / 2
    deck = header() + "\n".join(
        [
            f"create_atoms 1 single {-x0!r} 0 0",
            f"create_atoms 1 single {x0!r} 0 0",
            f"set atom * diameter {2 * RADIUS!r}",
            "set atom * density/disc 26.5",
            "velocity all set 0 0 0",
            f"set atom 1 vx {v_rel / 2!r}",
            f"set atom 2 vx {-v_rel / 2!r}",
            *pair_lines,
            "fix 1 all nve/sphere disc",
            "fix 2 all enforce2d",
            "variable d equal x[2]-x[1]",
            "variable v1 equal vx[1]",
            "variable v2 equal vx[2]",
            f"timestep {dt!r}",
            "thermo_style custom step v_d v_v1 v_v2",
            "thermo_modify format float %.17g",
            "thermo 1",
            f"run {steps}",
        ]
    ) + "\n"
    data = thermo_table(run_lammps(engine, folder, deck))[-1]
    d, step = data["v_d"], data["Step"]
    touching = np.nonzero(d < 2 * RADIUS)[0]
    assert touching.size > 0, "the discs never touched"
    first, last = touching[0], touching[-1]
    assert last < len(d) - 1, "still in contact at the end of the run"

    def crossing(k0, k1):  # linear interpolation of d = 2R between steps k0, k1
        frac = (2 * RADIUS - d[k0]) / (d[k1] - d[k0])
        return (step[k0] + frac * (step[k1] - step[k0])) * dt

    duration = crossing(last, last + 1) - crossing(first - 1, first)
    u_after = data["v_v2"][-1] - data["v_v1"][-1]
    restitution = u_after / v_rel
    return restitution, duration


def spec(law, h, **kw):
    return ContactSpec(law, KN, KS, MU, h, h, 4 * RADIUS, **kw)


LINEAR_CASES = [
    ("spring", {}),
    ("spring_builtin", {}),
    ("distance", {"mass": "neighbor"}),
    ("distance", {"mass": "reduced"}),
    ("spring_literal", {}),
]


@pytest.mark.parametrize("h", [0.0, 0.215, 0.5])
@pytest.mark.parametrize("law,kw", LINEAR_CASES)
def test_linear_restitution_and_duration(engine, tmp_path, law, kw, h):
    m_eff = disc_mass(RADIUS) / 2
    e_formula = math.exp(-math.pi * h / math.sqrt(1 - h * h))
    t_formula = math.pi / math.sqrt(KN / m_eff * (1 - h * h))
    e, t = head_on(engine, tmp_path, pair_commands(spec(law, h, **kw)))
    print(f"{law} {kw} h={h}: e={e:.6f} (formula {e_formula:.6f}), "
          f"t={t:.6e} (formula {t_formula:.6e})")
    assert e == pytest.approx(e_formula, rel=0.01)
    assert t == pytest.approx(t_formula, rel=0.01)


def test_spring_reference_mass_beyond_tsuji(engine, tmp_path):
    """h = 0.8 is beyond damping tsuji; with reference_mass_kg = m_eff it is exact."""
    h = 0.8
    m_eff = disc_mass(RADIUS) / 2
    lines = pair_commands(spec("spring_builtin", h, reference_mass_kg=m_eff))
    assert "mass_velocity" in lines[-1]
    # strong damping: the dashpot's explicit step error in e is ~ (c/m) dt, so a finer step
    e, t = head_on(engine, tmp_path, lines, dt=1e-9, steps=9000)
    assert e == pytest.approx(math.exp(-math.pi * h / math.sqrt(1 - h * h)), rel=0.01)
    assert t == pytest.approx(math.pi / math.sqrt(KN / m_eff * (1 - h * h)), rel=0.01)


def hertz_reference(m_eff, k_hertz, alpha, v0):
    """Restitution and duration of m x'' = -k x^1.5 - alpha sqrt(m k) x^0.25 x'."""

    def rhs(_t, y):
        x, v = y
        xp = max(x, 0.0)
        return [v, (-k_hertz * xp**1.5 - alpha * math.sqrt(m_eff * k_hertz) * xp**0.25 * v) / m_eff]

    def ended(_t, y):
        return y[0]

    ended.terminal, ended.direction = True, -1
    t_scale = 10 * (m_eff**2 / (k_hertz**2 * v0)) ** 0.2
    sol = solve_ivp(rhs, (0, t_scale), [0.0, v0], events=ended, rtol=1e-11, atol=1e-16,
                    max_step=t_scale / 2000)
    assert sol.t_events[0].size == 1
    return -sol.y_events[0][0][1] / v0, sol.t_events[0][0]


@pytest.mark.parametrize("h", [0.0, 0.215, 0.5])
def test_hertz_mindlin_restitution_and_duration(engine, tmp_path, h):
    m_eff = disc_mass(RADIUS) / 2
    lines = pair_commands(spec("hertz_mindlin", h, hertz_working_force_n=50.0,
                               hertz_reference_radius_m=RADIUS))
    # K from the E and nu actually written into pair_coeff (one material for all types)
    words = lines[-1].split()
    young, nu = float(words[4]), float(words[6])
    big_k = 4.0 / 3.0 * young / (2 * (1 - nu * nu))
    assert big_k == pytest.approx(hertz_material(spec("hertz_mindlin", h,
                                  hertz_working_force_n=50.0,
                                  hertz_reference_radius_m=RADIUS))["K"], rel=1e-12)
    k_hertz = big_k * math.sqrt(RADIUS / 2)
    e, t = head_on(engine, tmp_path, lines, steps=3000)
    if h == 0.0:
        delta_max = (5 * m_eff * V_REL**2 / (4 * k_hertz)) ** 0.4
        t_ref = 2 * delta_max / V_REL * 0.4 * beta(0.4, 0.5)
        e_ref = 1.0
    else:
        e_ref, t_ref = hertz_reference(m_eff, k_hertz, 2 * h, V_REL)
    print(f"hertz_mindlin h={h}: e={e:.6f} (reference {e_ref:.6f}), t={t:.6e} (reference {t_ref:.6e})")
    assert e == pytest.approx(e_ref, rel=0.01)
    assert t == pytest.approx(t_ref, rel=0.01)
