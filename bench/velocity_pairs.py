"""What a slower shear changes, measured on the same specimens (issue 5, parts 2 and 4).

    .venv/bin/python bench/velocity_pairs.py runs/maru2019_fast runs/maru2019_seeds runs/maru2019_seeds_v5

The run folders are pooled and their tests grouped by shear velocity; everything else of
the protocol (Delta t ratio, shear distance) must be the same in all of them, or the
script refuses. A test at one velocity is paired with the test of the same specimen
(size, seed), law and load at another, so the specimen-to-specimen spread cancels out of
the difference. Printed (Markdown, docs/speed_accuracy.md quotes it):

* per specimen and velocity: phi (eq. 10 through the origin, peak strengths) and phi_res
  (the same on the residual strengths, mean over the last 20 % of the shear), over every
  load the specimen completed at both velocities;
* the paired difference of phi and phi_res between the velocities: mean, SD, 95 %
  t-interval and the paired t-test;
* per load: tau_f at each velocity, its mean relative difference and the inertial number.

Tests flagged incomplete by shearbox analyze are left out with their pairs.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from shearbox import analysis
from shearbox.report import markdown_table

KEY = ["law", "n_particles", "seed", "sigma_kpa"]


def load(run_dirs: list[Path]) -> pd.DataFrame:
    frames = []
    for run_dir in run_dirs:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            frames.append(analysis.analyze_run(run_dir).results.assign(run=run_dir.name))
    results = pd.concat(frames, ignore_index=True)
    results["sigma_kpa"] = results["sigma_kpa"].round(6)
    results["velocity_mm_s"] = results["velocity_mm_s"].round(6)
    return results


def check_protocols(results: pd.DataFrame) -> str | None:
    """Why these folders cannot be paired (None when they can)."""
    for column in ("dt_ratio", "shear_distance_mm"):
        values = results[column].round(6).unique()
        if len(values) > 1:
            return f"the tests differ in {column} ({', '.join(map(str, sorted(values)))}), not only in velocity"
    twice = results[results.duplicated(KEY + ["velocity_mm_s"], keep=False)]
    if len(twice):
        return ("the same test appears twice at one velocity: "
                + ", ".join(sorted(set(twice["test_id"] + " in " + twice["run"]))))
    if results["velocity_mm_s"].nunique() < 2:
        return "only one shear velocity among the tests"
    return None


def paired(results: pd.DataFrame, slow: float, fast: float) -> pd.DataFrame:
    """One row per (law, size, seed, load) complete at both velocities."""
    done = results[results["complete"].astype(bool)]
    columns = KEY + ["tau_peak_kpa", "tau_residual_kpa", "inertial_number"]
    a = done[done["velocity_mm_s"] == slow][columns]
    b = done[done["velocity_mm_s"] == fast][columns]
    return a.merge(b, on=KEY, suffixes=("_slow", "_fast"))


def per_specimen(pairs: pd.DataFrame, loads: dict | None = None) -> pd.DataFrame:
    """phi and phi_res of each specimen at both velocities. ``loads``: the loads of each
    (law, n_particles); a specimen paired at fewer of them is left out (a fit over fewer
    loads is another figure)."""
    rows = []
    for (law, n, seed), g in pairs.groupby(["law", "n_particles", "seed"]):
        if loads is not None and set(g["sigma_kpa"]) != loads[(law, n)]:
            print(f"left out: {law}, {n} discs, seed {seed}: paired at {len(g)} of "
                  f"{len(loads[(law, n)])} loads\n")
            continue
        row = {"law": law, "discs": int(n), "seed": int(seed), "loads": len(g)}
        for speed in ("slow", "fast"):
            row[f"phi_{speed}"] = analysis.fit_through_origin(
                g["sigma_kpa"], g[f"tau_peak_kpa_{speed}"]).phi_deg
            row[f"phi_res_{speed}"] = analysis.fit_through_origin(
                g["sigma_kpa"], g[f"tau_residual_kpa_{speed}"]).phi_deg
        row["dphi"] = row["phi_slow"] - row["phi_fast"]
        row["dphi_res"] = row["phi_res_slow"] - row["phi_res_fast"]
        rows.append(row)
    return pd.DataFrame(rows)


def difference(values: np.ndarray) -> dict:
    """Mean, SD, 95 % t-interval and the paired t-test's p of a set of differences."""
    n = len(values)
    mean = float(np.mean(values)) if n else math.nan
    if n < 2:
        return {"n": n, "mean": mean, "sd": math.nan, "low": math.nan, "high": math.nan,
                "p": math.nan}
    sd = float(np.std(values, ddof=1))
    half = stats.t.ppf(0.975, n - 1) * sd / math.sqrt(n)
    p = float(stats.ttest_1samp(values, 0.0).pvalue) if sd > 0 else math.nan
    return {"n": n, "mean": mean, "sd": sd, "low": mean - half, "high": mean + half, "p": p}


def _f(x, fmt):
    return "–" if not (isinstance(x, (int, float)) and math.isfinite(x)) else format(x, fmt)


def run_dir_arguments(doc: str) -> argparse.ArgumentParser:
    """The command line of the scripts that pool run folders across velocities."""
    ap = argparse.ArgumentParser(description=doc.splitlines()[0])
    ap.add_argument("run_dirs", type=Path, nargs="+", help="run folders (analysed here)")
    ap.add_argument("--laws", nargs="*", default=None, help="only these laws")
    return ap


def pooled(args: argparse.Namespace) -> pd.DataFrame | None:
    """The tests of ``args.run_dirs`` (only ``args.laws``), or None, said why, when their
    protocols differ in more than the velocity."""
    results = load(args.run_dirs)
    if args.laws:
        results = results[results["law"].isin(args.laws)]
    why = check_protocols(results)
    if why:
        print(f"refused: {why}")
        return None
    return results


def main(argv=None) -> int:
    args = run_dir_arguments(__doc__).parse_args(argv)
    results = pooled(args)
    if results is None:
        return 2
    speeds = sorted(results["velocity_mm_s"].unique())
    for slow, fast in zip(speeds, speeds[1:]):
        pairs = paired(results, slow, fast)
        if not len(pairs):
            print(f"no test is complete at both {slow:g} and {fast:g} mm/s")
            continue
        print(f"## {slow:g} against {fast:g} mm/s "
              f"(Δ = value at {slow:g} mm/s − value at {fast:g} mm/s)\n")
        loads = results.groupby(["law", "n_particles"])["sigma_kpa"].agg(set).to_dict()
        specimens = per_specimen(pairs, loads)
        if not len(specimens):
            continue
        table = specimens.assign(**{
            f"φ at {slow:g} (°)": specimens["phi_slow"].map(lambda x: _f(x, ".2f")),
            f"φ at {fast:g} (°)": specimens["phi_fast"].map(lambda x: _f(x, ".2f")),
            "Δφ (°)": specimens["dphi"].map(lambda x: _f(x, "+.2f")),
            f"φ_res at {slow:g} (°)": specimens["phi_res_slow"].map(lambda x: _f(x, ".2f")),
            f"φ_res at {fast:g} (°)": specimens["phi_res_fast"].map(lambda x: _f(x, ".2f")),
            "Δφ_res (°)": specimens["dphi_res"].map(lambda x: _f(x, "+.2f")),
        }).drop(columns=["phi_slow", "phi_fast", "phi_res_slow", "phi_res_fast", "dphi",
                         "dphi_res"])
        print(markdown_table(table))
        rows = []
        for name, column in (("φ", "dphi"), ("φ_res", "dphi_res")):
            d = difference(specimens[column].dropna().to_numpy())
            rows.append({"angle": name, "specimens": d["n"], "mean Δ (°)": _f(d["mean"], "+.2f"),
                         "SD (°)": _f(d["sd"], ".2f"),
                         "95 % interval (°)": f"{_f(d['low'], '+.2f')} to {_f(d['high'], '+.2f')}",
                         "paired t-test p": _f(d["p"], ".3f")})
        print("\n" + markdown_table(pd.DataFrame(rows)))
        rows = []
        for (law, n, sigma), g in pairs.groupby(["law", "n_particles", "sigma_kpa"]):
            rel = 100 * (g["tau_peak_kpa_slow"] / g["tau_peak_kpa_fast"] - 1)
            rows.append({"law": law, "discs": int(n), "σ (kPa)": f"{sigma:g}",
                         f"τ_f at {slow:g} (kPa)": ", ".join(f"{t:.1f}" for t in g["tau_peak_kpa_slow"]),
                         f"τ_f at {fast:g} (kPa)": ", ".join(f"{t:.1f}" for t in g["tau_peak_kpa_fast"]),
                         "mean Δτ_f (%)": f"{rel.mean():+.1f}",
                         f"I at {slow:g}": f"{g['inertial_number_slow'].mean():.1e}",
                         f"I at {fast:g}": f"{g['inertial_number_fast'].mean():.1e}"})
        print("\n" + markdown_table(pd.DataFrame(rows)) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
