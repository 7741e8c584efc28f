"""No static friction in the distance conversion: a loaded contact creeps at a set speed.

The set-up, the cases and the formulas (v = F / G below the cap, the two-step cycle at the
paper's xi = 2, the spring law's bound F / k_s) are shearbox.studies.pages.distance_creep's, which
bench/distance_creep.py prints as the tables of docs/distance_law.md; here each is checked
against the runs.

Figures: ``.venv/bin/python -m pytest tests/engine/test_distance_creep.py -q -s`` prints one
line per case.
"""

from __future__ import annotations

import numpy as np
import pytest

from shearbox.studies.pages.distance_creep import (CREEP_CASES, CYCLE_CASES, F_PUSH, SPRING_CASES, Case,
                                           creep_speed, creep_speed_without_dashpot,
                                           cycle_speed, drag, law_masses, mean_speed,
                                           measure_creep, run_case)
from shearbox.studies.pages.two_discs import FN, KS, M_A, MU

pytestmark = pytest.mark.lammps

TOL = 1e-3  # the geometric error (tilt of the normal) is below 2e-4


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
