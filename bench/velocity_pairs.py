"""What a slower shear changes, measured on the same specimens (issue 5, parts 2 and 4).

    .venv/bin/python bench/velocity_pairs.py runs/maru2019_fast runs/maru2019_seeds runs/maru2019_seeds_v5

The run folders are pooled by `shearbox compare` (shearbox.compare.pool) with the shear
velocity as the compared setting: folders that differ in anything else of their resolved
cases (time step, shear distance, ...) are refused, naming the key. Per specimen and
velocity, phi (eq. 10 through the origin) on tau_f and on tau_cv, by the one
per-specimen rule (shearbox.statistics.specimen_phis: a specimen counts at a velocity
only with a usable test at every load of the study); then for each two neighbouring
velocities the paired difference of phi (same specimen), its t-interval and the paired
t-test (statistics.paired_specimens); and per load tau_f at each velocity with the
inertial number. Prints Markdown (docs/speed_accuracy.md quotes it).

This is `shearbox compare DIR... --compare shear.velocity_m_s` with the per-load table
and phi_cv added; the statistics are the library's.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pandas as pd

from shearbox import compare, statistics
from shearbox.report import markdown_table

KEY = ["law", "n_particles", "seed", "sigma_kpa"]
BY = ("law", "n_particles", "velocity_mm_s")


def _f(x, fmt):
    return "–" if not (isinstance(x, (int, float)) and math.isfinite(x)) else format(x, fmt)


def run_dir_arguments(doc: str) -> argparse.ArgumentParser:
    """The command line of the scripts that pool run folders across velocities."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("run_dirs", type=Path, nargs="+", help="run folders (analysed here)")
    ap.add_argument("--laws", nargs="*", default=None, help="only these laws")
    ap.add_argument("--admit", default="critical_state", choices=statistics.ADMIT,
                    help="which tests count (statistics.usable; 'finished' for the "
                         "fixed-length 3 mm studies)")
    ap.add_argument("--strength", default="tau_f_kpa",
                    choices=("tau_f_kpa", "tau_peak_kpa", "tau_cv_kpa"),
                    help="the strength phi is fitted on (default %(default)s)")
    return ap


def pooled(args: argparse.Namespace) -> pd.DataFrame | None:
    """The tests of ``args.run_dirs`` (only ``args.laws``), or None, said why, when their
    cases differ in more than the shear velocity (shearbox.compare.pool)."""
    try:
        found = compare.pool(args.run_dirs, ["shear.velocity_m_s"], laws=args.laws)
    except compare.CompareError as error:
        print(f"refused: {error}")
        return None
    results = found.results
    results["sigma_kpa"] = results["sigma_kpa"].round(6)
    results["velocity_mm_s"] = results["velocity_mm_s"].round(6)
    if results["velocity_mm_s"].nunique() < 2:
        print("refused: only one shear velocity among the tests")
        return None
    return results


def load_table(results: pd.DataFrame, slow: float, fast: float, admit: str,
               strength: str) -> pd.DataFrame:
    """Per law, size and load: tau at both velocities over the specimens usable at both,
    the mean relative difference and the inertial numbers."""
    ok = results[statistics.usable(results, admit, strength).to_numpy()]
    columns = KEY + [strength, "inertial_number"]
    pairs = ok[ok["velocity_mm_s"] == slow][columns].merge(
        ok[ok["velocity_mm_s"] == fast][columns], on=KEY, suffixes=("_slow", "_fast"))
    rows = []
    for (law, n, sigma), g in pairs.groupby(["law", "n_particles", "sigma_kpa"]):
        rel = 100 * (g[f"{strength}_slow"] / g[f"{strength}_fast"] - 1)
        rows.append({"law": law, "discs": int(n), "σ (kPa)": f"{sigma:g}",
                     f"τ at {slow:g} (kPa)": ", ".join(f"{t:.1f}" for t in g[f"{strength}_slow"]),
                     f"τ at {fast:g} (kPa)": ", ".join(f"{t:.1f}" for t in g[f"{strength}_fast"]),
                     "mean Δτ (%)": f"{rel.mean():+.1f}",
                     f"I at {slow:g}": f"{g['inertial_number_slow'].mean():.1e}",
                     f"I at {fast:g}": f"{g['inertial_number_fast'].mean():.1e}"})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    args = run_dir_arguments(__doc__).parse_args(argv)
    results = pooled(args)
    if results is None:
        return 2
    angles = {}
    for name, column in (("φ", args.strength), ("φ_cv", "tau_cv_kpa")):
        angles[name], left_out = statistics.specimen_phis(
            results, by=BY, value=column, admit=args.admit, loads_by=("law", "n_particles"))
        for line in left_out:
            print(f"left out of {name}: {line}")
    speeds = sorted(results["velocity_mm_s"].unique())
    for slow, fast in zip(speeds, speeds[1:]):
        print(f"\n## {slow:g} against {fast:g} mm/s "
              f"(Δ = value at {slow:g} mm/s − value at {fast:g} mm/s)\n")
        rows, cells = [], {}
        for name, phis in angles.items():
            pairs, table = statistics.paired_specimens(phis, "velocity_mm_s", slow, fast)
            for _, p in pairs.iterrows():
                cell = cells.setdefault((p["law"], p["n_particles"], p["specimen"]), {})
                cell.update({f"{name} at {slow:g} (°)": _f(p["phi_deg_a"], ".2f"),
                             f"{name} at {fast:g} (°)": _f(p["phi_deg_b"], ".2f"),
                             f"Δ{name} (°)": _f(p["dphi_deg"], "+.2f")})
            for _, d in table.iterrows():
                rows.append({"law": d["law"], "discs": int(d["n_particles"]), "angle": name,
                             "specimens": int(d["n"]), "mean Δ (°)": _f(d["mean_deg"], "+.2f"),
                             "SD (°)": _f(d["sd_deg"], ".2f"),
                             "95 % interval (°)": f"{_f(d['low_deg'], '+.2f')} to "
                                                  f"{_f(d['high_deg'], '+.2f')}",
                             "paired t-test p": _f(d["p"], ".3f")})
        if not cells:
            print(f"no specimen is usable at every load at both {slow:g} and {fast:g} mm/s")
            continue
        print(markdown_table(pd.DataFrame([{"law": k[0], "discs": int(k[1]), "specimen": k[2], **v}
                                           for k, v in cells.items()]).fillna("–")))
        print("\n" + markdown_table(pd.DataFrame(rows)))
        print("\n" + markdown_table(load_table(results, slow, fast, args.admit, args.strength)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
