"""The paper's two conclusions, tested on a multi-seed study (issue 5, part 1).

    .venv/bin/python bench/paper_conclusions.py runs/maru2019_seeds

For each law and particle count of the run folder: phi (eq. 10, c = 0) of every specimen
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
    """One row per (law, n_particles, seed): phi through the origin on its loads."""
    rows = []
    used = results[results["complete"].astype(bool)]
    for (law, n, seed), g in used.groupby(["law", "n_particles", "seed"]):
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
                     "peak at (mm)": ", ".join(f"{d:.2f}" for d in g.sort_values("seed")["disp_at_peak_mm"]),
                     "paper (kPa)": _f(printed)})
    return pd.DataFrame(rows)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run_dir", type=Path)
    args = ap.parse_args(argv)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        run = analysis.analyze_run(args.run_dir)
    seeds = per_seed_phi(run.results)
    if not len(seeds):
        print(f"{args.run_dir}: no complete tests yet")
        return 1
    excluded = run.results[~run.results["complete"].astype(bool)]
    print(f"## φ per specimen ({args.run_dir})\n")
    print(markdown_table(summary(seeds)))
    effect = size_effect(seeds)
    if len(effect):
        print("\n## Size effect (per-seed φ, Welch t-test)\n")
        print(markdown_table(effect))
    print("\n## τ_f per load\n")
    print(markdown_table(load_spread(run.results)))
    if len(excluded):
        print("\nleft out (incomplete): " + ", ".join(excluded["test_id"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
