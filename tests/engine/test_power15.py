"""``normal power15``: the paper's stiffness read as f_n = k_n delta^(3/2) (k_n in N/m^1.5).

Against independent solutions:
* undamped head-on: the Hertzian duration t_c = 2.9432 delta_max / v_rel with
  delta_max = (5 m_eff v_rel^2 / (4 k_n))^(2/5) (2.9432 = 2 (2/5) B(2/5, 1/2)), and e = 1;
* damped: the dashpot 2 h sqrt(m_eff k_tan), k_tan = 1.5 k_n delta^(1/2), is Tsuji's form
  eta ~ delta^(1/4), whose restitution does not depend on the impact speed: the same e at
  0.05, 0.2 and 0.8 m/s, equal to the solution of m x'' = -k x^1.5 - 2h sqrt(1.5 m k)
  x^(1/4) x' (scipy, tests/engine/test_head_on.py's hertz_reference);
* one sheared contact at a fixed overlap delta0: f_n = k_n delta0^1.5; the spring law's
  tangential stiffness is 1.5 k_s delta0^(1/2) (incremental) and every tangential dashpot
  is 2 h_s sqrt(m_eff 1.5 k_s delta0^(1/2)).
"""

from __future__ import annotations

import math

import pytest
from scipy.special import beta

from engine_helpers import MU, disc_mass
from shearbox.physics.laws import ContactSpec, pair_commands
from test_head_on import RADIUS, head_on, hertz_reference
from test_sliding import RA, RB, slide

pytestmark = pytest.mark.lammps

KN15, KS15 = 1.0e9, 2.5e8       # the paper's 1e6 and 2.5e5 N/cm^1.5 in N/m^1.5
M_EFF = disc_mass(RADIUS) / 2
LAWS = ["spring", "distance", "spring_literal"]


def spec(law, h, cutoff=4 * RADIUS, **kw):
    return ContactSpec(law, KN15, KS15, MU, h, h, cutoff, normal_reading="power15", **kw)


def test_hertz_duration_constant():
    assert 2 * 0.4 * beta(0.4, 0.5) == pytest.approx(2.9432, abs=1e-4)


@pytest.mark.parametrize("law", LAWS)
def test_undamped_head_on_duration(engine, tmp_path, law):
    v = 0.2
    delta_max = (5 * M_EFF * v**2 / (4 * KN15)) ** 0.4
    t_ref = 2.9432 * delta_max / v
    e, t = head_on(engine, tmp_path, pair_commands(spec(law, 0.0)), dt=2e-8, v_rel=v,
                   steps=3000)
    print(f"{law} power15 undamped: t = {t:.6e} s (2.9432 delta_max / v = {t_ref:.6e}), e = {e:.6f}")
    assert t == pytest.approx(t_ref, rel=2e-3)
    assert e == pytest.approx(1.0, abs=2e-3)


@pytest.mark.parametrize("law", LAWS)
def test_damped_restitution_does_not_depend_on_speed(engine, tmp_path, law):
    h = 0.215
    e_ref, _ = hertz_reference(M_EFF, KN15, 2 * h * math.sqrt(1.5), 0.2)
    found = {}
    for v in (0.05, 0.2, 0.8):
        delta_max = (5 * M_EFF * v**2 / (4 * KN15)) ** 0.4
        t_scale = 2.9432 * delta_max / v
        dt = t_scale / 1500
        e, _ = head_on(engine, tmp_path / f"v{v}", pair_commands(spec(law, h)), dt=dt,
                       v_rel=v, steps=3000)
        found[v] = e
    print(f"{law} power15 h {h}: e = {found} (ODE {e_ref:.6f})")
    for v, e in found.items():
        assert e == pytest.approx(e_ref, rel=3e-3), v
    assert max(found.values()) - min(found.values()) < 3e-3 * e_ref


DELTA0 = 1.0e-5
H = 0.215


def _meff():
    ma, mb = disc_mass(RA), disc_mass(RB)
    return ma * mb / (ma + mb)


def test_spring_tangent_stiffness_and_dashpots(engine, tmp_path):
    """A slides +x over B at u for n steps, B fixed: f_s on A = -(n 1.5 k_s sqrt(delta0) u dt
    + c_s u), below the cap mu k_n delta0^1.5."""
    u, n, dt = 1.0e-3, 5, 1e-7
    lines = pair_commands(spec("spring", H, cutoff=2 * (RA + RB)))
    out = slide(engine, tmp_path, lines, va=(u, 0.0), steps=n)
    k_t = 1.5 * KS15 * math.sqrt(DELTA0)
    cs = 2 * H * math.sqrt(_meff() * k_t)
    fs = -(n * k_t * u * dt + cs * u)            # slip of B relative to A: -u along s = +x
    print(f"power15 spring: f_s on A {out['fxa']:.9e} (formula {fs:.9e}), "
          f"f_n {out['fya']:.9e} (k_n delta^1.5 = {KN15 * DELTA0**1.5:.9e})")
    assert abs(fs) < MU * KN15 * DELTA0**1.5
    assert out["fya"] == pytest.approx(KN15 * DELTA0**1.5, rel=1e-9)
    assert out["fxa"] == pytest.approx(fs, rel=1e-9)
    assert out["tqa"] == pytest.approx(fs * RA, rel=1e-9)


@pytest.mark.parametrize("law", ["distance", "spring_literal"])
def test_memoryless_dashpots_use_the_tangent_stiffness(engine, tmp_path, law):
    u, dt = 1.0e-6, 1e-7
    kw = {"mass": "reduced"} if law == "distance" else {}
    lines = pair_commands(spec(law, H, cutoff=2 * (RA + RB), **kw))
    out = slide(engine, tmp_path, lines, va=(u, 0.0), steps=2)
    meff = _meff()
    cs = 2 * H * math.sqrt(meff * 1.5 * KS15 * math.sqrt(DELTA0))
    vs = -u
    if law == "distance":
        fs = 2.0 / dt * meff * vs + cs * vs
    else:
        step = vs * dt
        fs = KS15 * step * math.sqrt(abs(step)) + cs * vs
    print(f"power15 {law}: f_s on A {out['fxa']:.9e} (formula {fs:.9e})")
    assert abs(fs) < MU * KN15 * DELTA0**1.5
    assert out["fxa"] == pytest.approx(fs, rel=1e-9)
    assert out["fya"] == pytest.approx(KN15 * DELTA0**1.5, rel=1e-9)
