"""The distance law's creep, measured and scaled up (docs/distance_law.md).

    nice -n 5 .venv/bin/python bench/distance_creep.py

Part 1 runs the tiny lmp_shearbox cases of shearbox.studies.pages.distance_creep (one disc on a
fixed one, pushed along the contact below the Coulomb cap; a few seconds in all) and prints
the analytic and measured figures as Markdown tables. Part 2 is arithmetic only: the
tangential force the distance law gives a contact slipping at the shear velocity V,
against its Coulomb cap, at the paper's and at the project's (V, dt).
"""

from __future__ import annotations

import math
import tempfile
from pathlib import Path

from shearbox.engines.lammps import LAMMPS
from shearbox.studies.pages import distance_creep as tdc
from shearbox.studies.pages.two_discs import KN, KS, MU


def part1(engine: Path, work: Path) -> None:
    print("## Creep of one loaded contact (F = 0.4 mu F_N = "
          f"{tdc.F_PUSH:g} N, F_N = {tdc.FN:g} N, m_A = {tdc.M_A:.4e} kg)\n")
    print("| law options | xi | dt (s) | M / m_A | c_s (N s/m) | F dt/(xi M) (m/s) "
          "| F/G (m/s) | measured (m/s) | measured / (F/G) - 1 |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for k, case in enumerate(tdc.CREEP_CASES):
        m = tdc.measure_creep(engine, work / f"creep{k}", case)
        g, cs = tdc.drag(case)
        v = tdc.creep_speed(case)
        print(f"| {case.label} | {case.xi:g} | {case.dt:.0e} | "
              f"{tdc.law_masses(case)[0] / tdc.M_A:.3f} | {cs:.2f} | "
              f"{tdc.creep_speed_without_dashpot(case):.5e} | {v:.5e} | {m['v']:.5e} | "
              f"{m['v'] / v - 1:+.1e} |")
    print("\nWith `walls` the code's dashpot mass is m_eff = m_A/2; custom_pair/README.md says "
          "m_A. F/G with c_s from m_A, against the same runs:\n")
    print("| xi | dt (s) | F/G, m_eff = m_A/2 (m/s) | F/G, m_eff = m_A (m/s) | measured / the latter - 1 |")
    print("| --- | --- | --- | --- | --- |")
    for k, case in enumerate(tdc.CREEP_CASES):
        if case.label != "walls, neighbor":
            continue
        m = tdc.measure_creep(engine, work / f"readme{k}", case)
        g_readme = case.xi * tdc.M_A / case.dt + 2 * tdc.H * math.sqrt(tdc.M_A * KS)
        print(f"| {case.xi:g} | {case.dt:.0e} | {tdc.creep_speed(case):.5e} | "
              f"{tdc.F_PUSH / g_readme:.5e} | {m['v'] * g_readme / tdc.F_PUSH - 1:+.1e} |")
    print("\nThe paper's xi = 2 (walls, neighbour mass; the fixed point is unstable, the "
          "disc cycles between the cap and the linear branch):\n")
    print("| dt (s) | F/G (m/s) | cycle formula (m/s) | measured, last 1000 steps (m/s) "
          "| measured / formula - 1 | steps at the cap | f_s on the other steps (N) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for k, case in enumerate(tdc.CYCLE_CASES):
        out = tdc.run_case(engine, work / f"cycle{k}", case)
        n = case.steps
        v = tdc.mean_speed(out, case.dt, n - 1000, n)
        fs = out["fs"][n - 1000:]
        cap = MU * tdc.FN
        at_cap = (abs(abs(fs) - cap) < 1e-3 * cap).mean()
        off = fs[abs(abs(fs) - cap) >= 1e-3 * cap]
        print(f"| {case.dt:.0e} | {tdc.creep_speed(case):.5e} | {tdc.cycle_speed(case):.5e} | "
              f"{v:.5e} | {v / tdc.cycle_speed(case) - 1:+.1e} | {at_cap:.0%} | "
              f"{off.min():+.1f} to {off.max():+.1f} |")
    print("\nThe spring law (pair granular hooke + linear_history), same disc and push:\n")
    print("| dt (s) | F/k_s (m) | x at half the run (m) | x at the end (m) | end / (F/k_s) - 1 "
          "| speed at the end (m/s) | run (s) | xi = 2 distance law over the run (m) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for k, case in enumerate(tdc.SPRING_CASES):
        out = tdc.run_case(engine, work / f"spring{k}", case)
        n = case.steps
        bound = tdc.F_PUSH / KS
        t = n * case.dt
        xi2 = tdc.cycle_speed(tdc.Case("walls, neighbor", xi=2.0, dt=case.dt)) * t
        print(f"| {case.dt:.0e} | {bound:.4e} | {out['x'][n // 2]:.4e} | {out['x'][-1]:.4e} | "
              f"{out['x'][-1] / bound - 1:+.1e} | {out['vx'][-1]:.1e} | {t:.0e} | {xi2:.3e} |")


def part2() -> None:
    rho, thick, d = 2650.0, 0.01, 3e-3  # quartz, 1 cm thick, a 3 mm disc
    m = rho * thick * math.pi * (d / 2) ** 2
    h, xi = 0.215, 2.0
    cs = 2 * h * math.sqrt(0.5 * m * KS)  # two equal discs: m_eff = m / 2
    print(f"\n## A contact of the shear box slipping at V (3 mm disc, m = {m:.4e} kg, "
          f"xi = {xi:g}, M = m, c_s = {cs:.1f} N s/m, k_s = {KS:.2g} N/m, mu = {MU})\n")
    print("f_n = sigma d t (d = 3 mm, t = 1 cm); f_s = (xi m / dt + c_s) V for a pure "
          "translational slip at V; v_cap = mu f_n / (xi m / dt + c_s) is the slip speed at "
          "which the law reaches the cap; v_half the creep speed of a contact loaded to half "
          "its cap.\n")
    print("| protocol | V (m/s) | dt (s) | sigma (kPa) | f_n (N) | mu f_n (N) | f_s at V (N) "
          "| f_s / (mu f_n) | v_cap (mm/s) | v_half (mm/s) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, v, dt in [("paper", 1e-3, 1e-6), ("project", 15e-3, 4e-7)]:
        g = xi * m / dt + cs
        for sigma in (100e3, 400e3):
            fn = sigma * d * thick
            cap = MU * fn
            fs = g * v
            print(f"| {name} | {v:g} | {dt:.0e} | {sigma / 1e3:.0f} | {fn:.2f} | {cap:.3f} | "
                  f"{fs:.3f} | {fs / cap:.2f} | {cap / g * 1e3:.2f} | {0.5 * cap / g * 1e3:.2f} |")
    print(f"\nxi V / dt, project / paper: {(15e-3 / 4e-7) / (1e-3 / 1e-6):.1f}")
    print(f"\n(the distance term's share of G: paper {xi * m / 1e-6 / (xi * m / 1e-6 + cs):.4f}, "
          f"project {xi * m / 4e-7 / (xi * m / 4e-7 + cs):.4f}; k_n = {KN:.0e} N/m)")


def main() -> None:
    engine = LAMMPS.executable()
    with tempfile.TemporaryDirectory(prefix="distance_creep_") as work:
        part1(engine, Path(work))
    part2()


if __name__ == "__main__":
    main()
