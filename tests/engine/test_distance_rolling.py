"""The distance conversion resists pure rolling; its xi term vanishes at twice the rolling spin.

The set-up, the analytic map of eq. (7)-(8) under velocity Verlet, its fixed point and
the runs are shearbox.studies.pages.distance_rolling's, which bench/distance_rolling.py prints as
the tables of docs/distance_law.md; here each is checked against the runs.

Figures: ``.venv/bin/python -m pytest tests/engine/test_distance_rolling.py -q -s``
prints each comparison.
"""

from __future__ import annotations

import numpy as np
import pytest

from shearbox.studies.pages.distance_rolling import (CAP, DT, SETUPS, SPRING_LAWS, V, below_cap_steps,
                                             coefficients, fixed_point, kinetic_energy,
                                             predicted, rolling, spring_run, twice_rolling)
from shearbox.studies.pages.two_discs import M_A

pytestmark = pytest.mark.lammps

IDS = [s.label for s in SETUPS]


# ------------------------------------------------------------------ (1) pure rolling
@pytest.mark.parametrize("xi", [2.0, 0.5])
@pytest.mark.parametrize("setup", SETUPS, ids=IDS)
def test_distance_law_resists_pure_rolling(engine, tmp_path, setup, xi):
    """Rolling, zero slip: f_s = -xi M V / (2 dt) at step 0, then the analytic map while
    below the cap. The force brakes the translation and spins the disc up."""
    g, cs = coefficients(setup, xi)
    steps = 4
    out = rolling(engine, tmp_path, setup, xi, steps)
    pred = predicted(g, cs, V, -V, steps)
    f0 = -xi * setup.big_m * V / (2 * DT)
    n_below = below_cap_steps(pred)
    print(f"\n{setup.label:25s} xi {xi:g}: rolling f_s(0) eq. (7) {f0:+.6e} N, measured "
          f"{out['fs'][0]:+.6e} N (rel {out['fs'][0] / f0 - 1:+.1e}); steps below the cap "
          f"{n_below}: " + ", ".join(f"{m:+.4f}/{p:+.4f}" for m, p in
                                     zip(out["fs"][:n_below], pred["fs"][:n_below])) + " N")
    assert abs(f0) < CAP
    assert out["fs"][0] == pytest.approx(f0, rel=1e-9)
    assert f0 < 0.0  # against the rolling direction (+x)
    # its torque f_s a is clockwise, like the spin: it brakes the translation and spins
    # the disc up (at xi = 2 the next step overshoots: the map's multiplier is about -3)
    assert n_below >= 2
    np.testing.assert_allclose(out["fs"][:n_below], pred["fs"][:n_below], rtol=1e-6,
                               atol=1e-9 * abs(f0))
    np.testing.assert_allclose(out["vx"][:n_below], pred["vx"][:n_below], rtol=1e-9)
    np.testing.assert_allclose(out["aw"][:n_below], pred["aw"][:n_below], rtol=1e-9)


@pytest.mark.parametrize("setup", SETUPS, ids=IDS)
def test_rolling_ends_in_force_free_sliding(engine, tmp_path, setup):
    """xi = 0.5 (the map converges): a rolling disc ends sliding at the fixed point, f_s = 0,
    spin about twice the rolling rate, kinetic energy up by about 12 %."""
    xi, steps = 0.5, 200
    g, cs = coefficients(setup, xi)
    out = rolling(engine, tmp_path, setup, xi, steps)
    pred = predicted(g, cs, V, -V, steps)
    fp = fixed_point(g, cs, V, -V)
    e0, e_end = kinetic_energy(V, -V), kinetic_energy(out["vx"][-1], out["aw"][-1])
    e_fp = kinetic_energy(fp["vx"], fp["aw"])
    print(f"\n{setup.label:25s} xi 0.5: after {steps} steps v_x/V {out['vx'][-1] / V:.6f} "
          f"(fixed point {fp['vx'] / V:.6f}), a w/V {out['aw'][-1] / V:.6f} ({fp['aw'] / V:.6f}), "
          f"slip/V {(out['vx'][-1] + out['aw'][-1]) / V:.6f} ({fp['S'] / V:.6f}), "
          f"f_s {out['fs'][-1]:+.1e} N (f_s(0) {out['fs'][0]:+.3f} N), "
          f"KE/KE0 {e_end / e0:.6f} ({e_fp / e0:.6f}; 1.125 without the dashpot)")
    assert np.max(np.abs(out["fs"])) < CAP
    # the whole trajectory is eq. (7) under velocity Verlet
    np.testing.assert_allclose(out["fs"], pred["fs"], rtol=0, atol=1e-6 * abs(out["fs"][0]))
    # the two conserved sums
    np.testing.assert_allclose(out["vx"] - 0.5 * out["aw"], 1.5 * V, rtol=1e-9)
    slip, x = out["vx"] + out["aw"], out["vx"] + 0.5 * out["aw"]
    np.testing.assert_allclose(slip - 1.5 * x, -0.75 * V, rtol=1e-9)
    # the end state: sliding without friction at the fixed point
    assert abs(out["fs"][-1]) < 1e-9 * abs(out["fs"][0])
    assert out["vx"][-1] == pytest.approx(fp["vx"], rel=1e-6)
    assert out["aw"][-1] == pytest.approx(fp["aw"], rel=1e-6)
    assert out["aw"][-1] / out["vx"][-1] == pytest.approx(-2.0, rel=0.05)
    assert e_end / e0 == pytest.approx(e_fp / e0, rel=1e-6)
    assert e_end > 1.1 * e0


# ------------------------------------------------ (2) twice the rolling spin: dashpot only
@pytest.mark.parametrize("xi", [2.0, 0.5])
@pytest.mark.parametrize("setup", SETUPS, ids=IDS)
def test_twice_rolling_spin_leaves_only_the_dashpot(engine, tmp_path, setup, xi):
    """v_x = V, a w = -2V: vt + vth/2 = 0, so f_s(0) = c_s vs = c_s V (forward: the contact
    point slips backwards); then the analytic map while below the cap."""
    g, cs = coefficients(setup, xi)
    steps = 4
    out = twice_rolling(engine, tmp_path, setup, xi, steps)
    pred = predicted(g, cs, V, -2 * V, steps)
    f0 = cs * V  # c_s vs, vs = vt + vth = -V + 2V
    n_below = below_cap_steps(pred)
    print(f"\n{setup.label:25s} xi {xi:g}: twice-rolling spin f_s(0) c_s vs {f0:+.6e} N "
          f"(c_s {cs:.4f} N s/m, m_eff/m_A {setup.m_eff / M_A:.4f}), measured "
          f"{out['fs'][0]:+.6e} N (rel {out['fs'][0] / f0 - 1:+.1e}); a pure slide at V would "
          f"give {-(g + cs) * V:+.3f} N")
    assert out["fs"][0] == pytest.approx(f0, rel=1e-9)
    assert n_below >= 2
    np.testing.assert_allclose(out["fs"][:n_below], pred["fs"][:n_below], rtol=1e-6,
                               atol=1e-6 * abs(f0))


@pytest.mark.parametrize("setup", SETUPS, ids=IDS)
def test_twice_rolling_spin_without_dashpot_feels_nothing(engine, tmp_path, setup):
    """h_s = 0: the xi term is all there is, and it vanishes: the disc slides on at V with
    its spin, with no tangential force beyond round-off. At xi = 0.5 that state is stable;
    at the paper's xi = 2 it is an unstable equilibrium: round-off in X is multiplied by
    1 - 2 xi M / m_A (about -3) every step until the force reaches the cap."""
    g, _ = coefficients(setup, 2.0)
    scale = g * V  # the force the same disc would feel sliding at V without spin, xi = 2
    stable = twice_rolling(engine, tmp_path / "xi0.5", setup, 0.5, 300, hs=0.0)
    unstable = twice_rolling(engine, tmp_path / "xi2", setup, 2.0, 80, hs=0.0)
    fs = unstable["fs"]
    growing = np.nonzero((np.abs(fs[:-1]) > 1e-9) & (np.abs(fs[1:]) < 0.1 * CAP))[0]
    ratios = fs[growing + 1] / fs[growing]
    multiplier = 1.0 - 2.0 * 2.0 * setup.big_m / M_A
    first_cap = int(np.nonzero(np.abs(fs) > 0.999 * CAP)[0][0])
    print(f"\n{setup.label:25s} h_s 0, twice-rolling spin: xi 0.5 max |f_s| over 300 steps "
          f"{np.max(np.abs(stable['fs'])):.1e} N; xi 2 max |f_s| over the first 20 steps "
          f"{np.max(np.abs(fs[:21])):.1e} N, then x{np.mean(ratios):+.4f} a step "
          f"(1 - 2 xi M/m_A = {multiplier:+.4f}), at the cap from step {first_cap} "
          f"(a pure slide at V, xi 2: {scale:.3f} N)")
    assert np.max(np.abs(stable["fs"])) < 1e-12 * scale
    np.testing.assert_allclose(stable["vx"], V, rtol=1e-9)
    np.testing.assert_allclose(stable["aw"], -2 * V, rtol=1e-9)
    assert np.max(np.abs(fs[:21])) < 1e-9 * scale
    np.testing.assert_allclose(unstable["vx"][:21], V, rtol=1e-9)
    assert len(ratios) >= 5
    np.testing.assert_allclose(ratios, multiplier, rtol=1e-3)
    assert first_cap < 80


# ------------------------------------------------- (3) the spring law lets the disc roll
@pytest.mark.parametrize("law", SPRING_LAWS)
def test_spring_law_does_not_resist_rolling(engine, tmp_path, law):
    """An incremental spring with a Coulomb cap (history spring plus dashpot, both on the
    slip): no slip, no force. The disc rolls on at V and -V/a; any tangential force is
    round-off."""
    steps = 500
    out, ft = spring_run(engine, tmp_path, law, steps)
    g, _ = coefficients(SETUPS[0], 2.0)
    ref = g * V / 2  # what the distance law (xi = 2) gives the same rolling disc
    print(f"\n{law}: rolling, max |f_s| over {steps} steps {np.max(np.abs(ft)):.1e} N "
          f"(distance law, xi 2: {ref:.3f} N); v_x/V - 1 at the end {out['vx'][-1] / V - 1:+.1e}, "
          f"a w/V + 1 {out['aw'][-1] / V + 1:+.1e}")
    assert np.max(np.abs(ft)) < 1e-9 * ref
    # speed along the track (the load is central: A moves on a circle about B's centre)
    r = np.hypot(out["x"], out["y"])
    v_track = (out["vx"] * out["y"] - out["vy"] * out["x"]) / r
    np.testing.assert_allclose(v_track, V, rtol=1e-9)
    np.testing.assert_allclose(out["aw"], -V, rtol=1e-9)
