"""The paper's two conclusions, tested on a multi-seed study (issue 5, part 1).

    .venv/bin/python bench/paper_conclusions.py runs/maru2019_fast runs/maru2019_fast_n2000 runs/maru2019_seeds --laws spring

For each law and particle count of the run folders (pooled; they must share one
protocol): phi (eq. 10, c = 0) of every specimen
(seed), their mean, standard deviation and 95 % t-interval, the paper's printed value and
whether it lies inside the interval; then the size effect (phi at the larger count minus
phi at the smaller) with a Welch t-test on the per-seed angles, and the per-load spread of
tau_f against the paper's Tables 3-4. Prints Markdown (docs/results/maru2019_3mm.md quotes it).
Which tests and specimens count is shearbox.statistics' one rule, as in phi.csv
(``--admit finished --strength tau_peak_kpa`` for the fixed-length 3 mm studies the
document quotes); folders whose cases differ in more than their specimens are refused
(shearbox.compare.pool).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pandas as pd

from shearbox import compare, paper, statistics
from shearbox.report import markdown_table


def per_seed_phi(results: pd.DataFrame, strength: str = "tau_f_kpa",
                 admit: str = "critical_state") -> pd.DataFrame:
    """One row per (law, n_particles, specimen): phi through the origin on its loads, by
    the one per-specimen rule (shearbox.statistics.specimen_phis: a specimen counts only
    with a usable test at every load of its law and size); the others are printed as
    left out."""
    phis, left_out = statistics.specimen_phis(results, value=strength, admit=admit)
    for line in left_out:
        print(f"left out of phi: {line}")
    return phis


def _f(x, fmt=".1f"):
    return "–" if x is None or not math.isfinite(x) else format(x, fmt)


def summary(seeds: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for (law, n), g in seeds.groupby(["law", "n_particles"]):
        found = statistics.mean_interval(g["phi_deg"])
        mean, sd, low, high = found.mean, found.sd, found.low, found.high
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
            t_value, p_value = statistics.welch(b, a)
            p_small, p_large = paper.paper_phi(law, small), paper.paper_phi(law, large)
            rows.append({"law": law, "sizes": f"{small} → {large}",
                         "Δφ here (°)": f"{b.mean() - a.mean():+.1f}",
                         "Welch t": f"{t_value:.2f}", "p (two-sided)": f"{p_value:.3f}",
                         "Δφ paper (°)": "–" if p_small is None else f"{p_large - p_small:+.1f}"})
    return pd.DataFrame(rows)


def load_spread(results: pd.DataFrame, strength: str = "tau_f_kpa",
                admit: str = "critical_state") -> pd.DataFrame:
    rows = []
    used = results[statistics.usable(results, admit, strength).to_numpy()]
    for (law, n, sigma), g in used.groupby(["law", "n_particles", "sigma_kpa"]):
        printed = paper.paper_tau_peak(law, n, sigma)
        rows.append({"law": law, "discs": int(n), "σ (kPa)": f"{sigma:g}",
                     "τ_f per specimen (kPa)": ", ".join(
                         f"{t:.1f}" for t in g.sort_values("seed")[strength]),
                     "mean ± SD (kPa)": f"{g[strength].mean():.1f} ± "
                                        f"{g[strength].std(ddof=1):.1f}" if len(g) > 1
                     else f"{g[strength].mean():.1f}",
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
    ap.add_argument("--admit", default="critical_state", choices=statistics.ADMIT,
                    help="which tests count (statistics.usable; 'finished' for the "
                         "fixed-length 3 mm studies)")
    ap.add_argument("--strength", default="tau_f_kpa",
                    choices=("tau_f_kpa", "tau_peak_kpa", "tau_cv_kpa"),
                    help="the strength phi is fitted on (default %(default)s; the 3 mm "
                         "studies of docs/results/maru2019_3mm.md used tau_peak_kpa)")
    args = ap.parse_args(argv)
    # pooled specimens must share one protocol, or their spread is not a seed spread:
    # shearbox.compare refuses folders whose cases differ in more than their specimens
    try:
        results = compare.pool(args.run_dirs, [], laws=args.laws).results
    except compare.CompareError as error:
        print(f"refused: {error}")
        return 2
    seeds = per_seed_phi(results, args.strength, args.admit)
    if not len(seeds):
        print("no specimen with a usable test at every load yet")
        return 1
    excluded = results[~statistics.usable(results, args.admit, args.strength).to_numpy()]
    names = ", ".join(str(d) for d in args.run_dirs)
    print(f"## φ per specimen ({names})\n")
    print(markdown_table(summary(seeds)))
    effect = size_effect(seeds)
    if len(effect):
        print("\n## Size effect (per-seed φ, Welch t-test)\n")
        print(markdown_table(effect))
    print("\n## τ_f per load\n")
    print(markdown_table(load_spread(results, args.strength, args.admit)))
    print("\n\\* the peak lies within 0.1 mm of the end of the shear: that τ_f is a lower bound")
    if len(excluded):
        print("\nleft out (not usable): " + ", ".join(excluded["test_id"]))
    return 0


if __name__ == "__main__":
    sys.exit(main())
