"""The spring law on gran/distance against the built-in one, on paired specimens.

Reads a run folder of cases/spring_vs_builtin.toml (each specimen sheared with both laws
at each load), pairs the tests by specimen and load, and prints per pair the largest
smoothed tau and the mean tau of the last half of the shear for both laws, their paired
differences with a t-interval, and phi (c = 0) per specimen for both. Optionally draws the
tau curves side by side.

    python bench/spring_pairs.py runs/spring_vs_builtin [--figure docs/figures/spring_pairs.png]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox import analysis, statistics

A, B = "spring", "spring_builtin"


def paired(results: pd.DataFrame, column: str, admit: str = "finished") -> pd.DataFrame:
    """One row per specimen and load usable under both laws (statistics.usable), a column
    per law."""
    done = results[statistics.usable(results, admit, column).to_numpy()]
    wide = done.pivot_table(index=["specimen_id", "sigma_kpa"], columns="law", values=column)
    return wide.dropna(subset=[A, B]) if {A, B} <= set(wide.columns) else wide.iloc[0:0]


def interval(diff: np.ndarray, level: float = 0.95) -> str:
    """The paired differences' mean and t-interval (statistics.paired_difference)."""
    d = statistics.paired_difference(np.asarray(diff, float), np.zeros(len(diff)), level)
    if d.n < 2:
        return "n/a"
    return f"{d.mean:+.2f} (95 %: {d.low:+.2f} to {d.high:+.2f}, n = {d.n})"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--figure", type=Path)
    args = parser.parse_args()
    result = analysis.analyze_run(args.run_dir)
    results = result.results
    for column, label in (("tau_peak_kpa", "largest smoothed tau (kPa)"),
                          ("tau_cv_kpa", "mean tau over the last half (kPa)")):
        wide = paired(results, column)
        print(f"\n{label}: {A} against {B}")
        print(wide.to_string(float_format=lambda v: f"{v:.1f}"))
        diff = (wide[A] - wide[B]).to_numpy()
        rel = ((wide[A] - wide[B]) / wide[B]).to_numpy() * 100
        print(f"  {A} - {B}: {interval(diff)} kPa; relative {interval(rel)} %")
    print("\nphi (c = 0) per specimen, degrees (statistics.specimen_phis: a specimen with "
          "a usable test at every load)")
    for name, column in (("phi_peak", "tau_peak_kpa"), ("phi_last_half", "tau_cv_kpa")):
        phis, left_out = statistics.specimen_phis(results, value=column, admit="finished")
        for line in left_out:
            print(f"  left out of {name}: {line}")
        pairs, _ = statistics.paired_specimens(phis, "law", A, B, by=("n_particles",))
        print(f"  {name}:")
        print(pairs.rename(columns={"phi_deg_a": A, "phi_deg_b": B})[
            ["specimen", A, B]].to_string(index=False, float_format=lambda v: f"{v:.2f}"))
        print(f"  {name}: {A} - {B} = {interval(pairs['dphi_deg'].to_numpy())} deg")
    if args.figure:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        loads = sorted(results["sigma_kpa"].unique())
        specimens = sorted(results["specimen_id"].unique())
        figure, axes = plt.subplots(len(loads), len(specimens), figsize=(3.2 * len(specimens), 2.6 * len(loads)),
                                    sharex=True, squeeze=False)
        for row, sigma in enumerate(loads):
            for col, specimen in enumerate(specimens):
                ax = axes[row][col]
                for law, colour in ((A, "C0"), (B, "C3")):
                    hit = results[(results["law"] == law) & (results["sigma_kpa"] == sigma)
                                  & (results["specimen_id"] == specimen)]
                    if len(hit):
                        curve = result.curves[hit["test_id"].iloc[0]]
                        ax.plot(curve["disp_mm"], curve["tau_smooth_kpa"], color=colour, lw=1.2, label=law)
                ax.set_title(f"{specimen}, {sigma:g} kPa", fontsize=9)
                ax.grid(alpha=0.3)
                if col == 0:
                    ax.set_ylabel("τ (kPa, moving median)")
                if row == len(loads) - 1:
                    ax.set_xlabel("displacement (mm)")
        axes[0][0].legend(fontsize=8)
        figure.tight_layout()
        figure.savefig(args.figure, dpi=100)
        print(f"\nwrote {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
