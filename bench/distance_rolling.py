"""The distance law and rolling, measured against eq. (7) (docs/distance_law.md).

    nice -n 5 .venv/bin/python bench/distance_rolling.py

Runs the tiny lmp_shearbox cases of shearbox.studies.pages.distance_rolling (one disc with
free rotation on a fixed disc of radius 1 m, under a central load of 1000 N; about ten
seconds in all) and prints the analytic and measured figures as Markdown tables.
"""

from __future__ import annotations

import tempfile
from pathlib import Path

import numpy as np

from shearbox.engines.lammps import LAMMPS
from shearbox.studies.pages import distance_rolling as tdr


def first_steps(engine: Path, work: Path) -> None:
    print(f"## The first steps (V = {tdr.V:g} m/s, dt = {tdr.DT:g} s, m_A = {tdr.M_A:.5e} kg, "
          f"cap mu F_N = {tdr.CAP:g} N)\n")
    print("| motion | setup | xi | G = xi M/dt (N s/m) | c_s (N s/m) | f_s(0) eq. (7) (N) "
          "| f_s(0) measured (N) | rel | steps 1-3 eq. (7) map (N) | steps 1-3 measured (N) |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for motion, aw0, formula in [("rolling", -tdr.V, "-G V/2"), ("twice-rolling spin", -2 * tdr.V, "c_s V")]:
        for k, setup in enumerate(tdr.SETUPS):
            for xi in (2.0, 0.5):
                g, cs = tdr.coefficients(setup, xi)
                out = tdr.run_disc(engine, work / f"{motion[:4]}{k}{xi}", tdr.distance_spec(setup, xi),
                                   setup.mass_b, tdr.V, aw0, 3)
                pred = tdr.predicted(g, cs, tdr.V, aw0, 3)
                f0 = -g * tdr.V / 2 if aw0 == -tdr.V else cs * tdr.V
                fmt = lambda a: ", ".join(f"{x:+.4f}" for x in a)  # noqa: E731
                print(f"| {motion} | {setup.label} | {xi:g} | {g:.2f} | {cs:.3f} | {f0:+.6e} ({formula}) "
                      f"| {out['fs'][0]:+.6e} | {out['fs'][0] / f0 - 1:+.1e} | {fmt(pred['fs'][1:])} "
                      f"| {fmt(out['fs'][1:])} |")


def end_state(engine: Path, work: Path) -> None:
    print("\n## A rolling disc at xi = 0.5 after 200 steps (the map converges)\n")
    print("| setup | v_x/V: fixed point | measured | a w/V: fixed point | measured "
          "| slip/V: fixed point | measured | f_s at the end (N) | KE/KE_0: fixed point | measured |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    for k, setup in enumerate(tdr.SETUPS):
        g, cs = tdr.coefficients(setup, 0.5)
        out = tdr.rolling(engine, work / f"end{k}", setup, 0.5, 200)
        fp = tdr.fixed_point(g, cs, tdr.V, -tdr.V)
        v, w = out["vx"][-1], out["aw"][-1]
        e0 = tdr.kinetic_energy(tdr.V, -tdr.V)
        print(f"| {setup.label} | {fp['vx'] / tdr.V:.6f} | {v / tdr.V:.6f} | {fp['aw'] / tdr.V:.6f} "
              f"| {w / tdr.V:.6f} | {fp['S'] / tdr.V:.6f} | {(v + w) / tdr.V:.6f} | {out['fs'][-1]:+.1e} "
              f"| {tdr.kinetic_energy(fp['vx'], fp['aw']) / e0:.6f} | {tdr.kinetic_energy(v, w) / e0:.6f} |")


def no_dashpot(engine: Path, work: Path) -> None:
    print("\n## Twice-rolling spin with h_s = 0 (the xi term alone)\n")
    print("| setup | xi = 0.5: max abs f_s, 300 steps (N) | xi = 2: max abs f_s, steps 0-20 (N) "
          "| xi = 2: growth a step, measured | 1 - 2 xi M/m_A | xi = 2: first step at the cap "
          "| pure slide at V, xi = 2 (N) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    for k, setup in enumerate(tdr.SETUPS):
        stable = tdr.twice_rolling(engine, work / f"s{k}", setup, 0.5, 300, hs=0.0)
        fs = tdr.twice_rolling(engine, work / f"u{k}", setup, 2.0, 80, hs=0.0)["fs"]
        grow = np.nonzero((np.abs(fs[:-1]) > 1e-9) & (np.abs(fs[1:]) < 0.1 * tdr.CAP))[0]
        ratio = float(np.median(fs[grow + 1] / fs[grow]))
        first_cap = int(np.nonzero(np.abs(fs) > 0.999 * tdr.CAP)[0][0])
        g, _ = tdr.coefficients(setup, 2.0)
        print(f"| {setup.label} | {np.max(np.abs(stable['fs'])):.1e} | {np.max(np.abs(fs[:21])):.1e} "
              f"| {ratio:+.4f} | {1 - 4 * setup.big_m / tdr.M_A:+.4f} | {first_cap} | {g * tdr.V:.3f} |")


def spring(engine: Path, work: Path) -> None:
    print("\n## The incremental spring laws, rolling, 500 steps\n")
    g, _ = tdr.coefficients(tdr.SETUPS[0], 2.0)
    print("| law | max abs f_s (N) | distance law, xi = 2, f_s(0) (N) | a w/V + 1 at the end |")
    print("| --- | --- | --- | --- |")
    for law in tdr.SPRING_LAWS:
        out, ft = tdr.spring_run(engine, work / law, law, 500)
        print(f"| {law} | {np.max(np.abs(ft)):.1e} | {-g * tdr.V / 2:+.3f} "
              f"| {out['aw'][-1] / tdr.V + 1:+.1e} |")


def main() -> None:
    engine = LAMMPS.executable()
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp)
        first_steps(engine, work)
        end_state(engine, work)
        no_dashpot(engine, work)
        spring(engine, work)


if __name__ == "__main__":
    main()
