"""The paper's two conclusions, tested on a multi-seed study (issue 5, part 1).

    .venv/bin/python bench/paper_conclusions.py runs/maru2019_fast runs/maru2019_fast_n2000 runs/maru2019_seeds --laws spring

For each law and particle count of the run folders (pooled; they must share one
protocol): phi (eq. 10, c = 0) of every specimen
(seed), their mean, standard deviation and 95 % t-interval, the paper's printed value and
whether it lies inside the interval; then the size effect (phi at the larger count minus
phi at the smaller) with a Welch t-test on the per-seed angles, and the per-load spread of
tau_f against the paper's Tables 3-4. Prints Markdown (docs/results/maru2019.md quotes it).
Tests flagged incomplete by shearbox analyze are left out, as in phi.csv.
"""

from __future__ import annotations

import argparse
import math
import sys
import warnings
from pathlib import Path

import pandas as pd
from scipy import stats

from shearbox import analysis, paper
from shearbox.report import markdown_table


def per_seed_phi(results: pd.DataFrame) -> pd.DataFrame:
    """One row per (law, n_particles, seed): phi through the origin on its loads. Only
    specimens with a complete test at every load of the study count (a fit on fewer loads
    is another figure); the others are printed as left out."""
    rows = []
    used = results[results["complete"].astype(bool)]
    loads = results.groupby(["law", "n_particles"])["sigma_kpa"].agg(lambda x: set(x.round(6)))
    for (law, n, seed), g in used.groupby(["law", "n_particles", "seed"]):
        if set(g["sigma_kpa"].round(6)) != loads[(law, n)]:
            print(f"left out of phi: {law}, {n} discs, seed {seed}: complete at "
                  f"{len(g)} of {len(loads[(law, n)])} loads")
            continue
        fit = analysis.fit_through_origin(g["sigma_kpa"], g["tau_peak_kpa"])
        rows.append({"law": law, "n_particles": int(n), "seed": int(seed), "n_loads": len(g),
                     "phi_deg": fit.phi_deg, "phi_se_deg": fit.phi_se_deg})
    return pd.DataFrame(rows)


def _f(x, fmt=".1f"):
    return "–" if x is None or not math.isfinite(x) else format(x, fmt)


def summary(seeds: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (law, n), g in seeds.groupby(["law", "n_particles"]):
        mean, sd, low, high = analysis.seed_interval(g["phi_deg"])
        printed = paper.paper_phi(law, n)
        rows.append({
            "law": law, "discs": n, "specimens": len(g),
            "φ per specimen (°)": ", ".join(f"{p:.1f}" for p in g.sort_values("seed")["phi_deg"]),
            "mean (°)": _f(mean), "SD (°)": _f(sd), "95 % interval (°)": f"{_f(low)} to {_f(high)}" if math.isfinite(low) else "–",
            "paper (°)": _f(printed),
            "paper inside": "–" if printed is None or not math.isfinite(low)
            else ("yes" if low <= printed <= high else "**no**"),
        })
    return pd.DataFrame(rows)


def size_effect(seeds: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for law, g in seeds.groupby("law"):
        sizes = sorted(g["n_particles"].unique())
        for small, large in zip(sizes, sizes[1:]):
            a = g[g["n_particles"] == small]["phi_deg"].to_numpy()
            b = g[g["n_particles"] == large]["phi_deg"].to_numpy()
            if len(a) < 2 or len(b) < 2:
                continue
            test = stats.ttest_ind(b, a, equal_var=False)
            p_small, p_large = paper.paper_phi(law, small), paper.paper_phi(law, large)
            rows.append({"law": law, "sizes": f"{small} → {large}",
                         "Δφ here (°)": f"{b.mean() - a.mean():+.1f}",
                         "Welch t": f"{test.statistic:.2f}", "p (two-sided)": f"{test.pvalue:.3f}",
                         "Δφ paper (°)": "–" if p_small is None else f"{p_large - p_small:+.1f}"})
    return pd.DataFrame(rows)


def load_spread(results: pd.DataFrame) -> pd.DataFrame:
    rows = []
    used = results[results["complete"].astype(bool)]
    for (law, n, sigma), g in used.groupby(["law", "n_particles", "sigma_kpa"]):
        printed = paper.paper_tau_peak(law, n, sigma)
        rows.append({"law": law, "discs": int(n), "σ (kPa)": f"{sigma:g}",
                     "τ_f per specimen (kPa)": ", ".join(
                         f"{t:.1f}" for t in g.sort_values("seed")["tau_peak_kpa"]),
                     "mean ± SD (kPa)": f"{g['tau_peak_kpa'].mean():.1f} ± "
                                        f"{g['tau_peak_kpa'].std(ddof=1):.1f}" if len(g) > 1
                     else f"{g['tau_peak_kpa'].mean():.1f}",
                     "peak at (mm)": ", ".join(
                         f"{d:.2f}" + ("*" if d >= end - 0.1 else "")
                         for d, end in g.sort_values("seed")[["disp_at_peak_mm",
                                                              "shear_distance_mm"]].to_numpy()),
                     "paper (kPa)": _f(printed)})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dirs", type=Path, nargs="+",
                    help="run folders (analysed here); their tests are pooled")
    ap.add_argument("--laws", nargs="*", default=None, help="only these laws")
    args = ap.parse_args(argv)
    frames = []
    for run_dir in args.run_dirs:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            frames.append(analysis.analyze_run(run_dir).results.assign(run=run_dir.name))
    results = pd.concat(frames, ignore_index=True)
    if args.laws:
        results = results[results["law"].isin(args.laws)]
    twice = results["test_id"][results["test_id"].duplicated()]
    if len(twice):
        print(f"refused: tests in more than one folder: {', '.join(sorted(set(twice)))}")
        return 2
    # pooled specimens must share one protocol, or their spread is not a seed spread
    protocol = ["velocity_mm_s", "dt_ratio", "shear_distance_mm"]
    for (law, n), g in results.groupby(["law", "n_particles"]):
        if len(g[protocol].round(6).drop_duplicates()) > 1:
            print(f"refused: {law}, {n} discs: the pooled tests differ in "
                  f"{', '.join(c for c in protocol if g[c].round(6).nunique() > 1)}")
            return 2
    seeds = per_seed_phi(results)
    if not len(seeds):
        print("no complete tests yet")
        return 1
    excluded = results[~results["complete"].astype(bool)]
    names = ", ".join(str(d) for d in args.run_dirs)
    print(f"## φ per specimen ({names})\n")
    print(markdown_table(summary(seeds)))
    effect = size_effect(seeds)
    if len(effect):
        print("\n## Size effect (per-seed φ, Welch t-test)\n")
        print(markdown_table(effect))
    print("\n## τ_f per load\n")
    print(markdown_table(load_spread(results)))
    print("\n\\* the peak lies within 0.1 mm of the end of the shear: that τ_f is a lower bound")
    if len(excluded):
        print("\nleft out (incomplete): " + ", ".join(excluded["test_id"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
