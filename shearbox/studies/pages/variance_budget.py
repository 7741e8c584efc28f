"""The variance budget of phi_cv: how much of its spread is the specimen and how much the
test, and how many specimens give phi_cv to +-0.5 degree (95 %).

    python bench/variance_budget.py [--cost-from RUN_DIR] [-o docs/results/calibration]

Reads only committed tables: the per-specimen phi_cv of the three-specimen series
(docs/results/maru2019_figures/sizes.csv: maru2019_cs, _n2000, _n3000;
docs/results/maru2019_figures/specimens.csv: the smooth-wall series;
docs/results/velocity_cs/critical_state/compare_specimens.csv: the 15 mm/s series). Per
series the sample variance of phi_cv across specimens, pooled over the series
(sum (n_i - 1) s_i^2 / sum (n_i - 1)) with its chi-square interval; the within-test part
is the mean squared fit error of a specimen's phi (its four tests' own noise), the rest is
the specimens'. Under the default rule (tests whose stop rule found the critical state)
and, as a labelled sensitivity line, with the flagged tests included.

From the pooled SD: the least number of specimens n with t(0.975, n - 1) s / sqrt(n)
<= 0.5 degree, at the pooled SD and at its upper 95 % bound; with ``--cost-from`` (a run
folder of full-size tests) the measured core-seconds per mm of shear turn that into core
hours for four loads per specimen at shear lengths of 7.5, 15 and 30 mm.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

from shearbox import paths
from shearbox.storage import readers
from shearbox.reduction import statistics
from shearbox.studies.pages import performance

REPO = paths.REPO_DIR
FIGURES = REPO / "docs" / "results" / "maru2019_figures"
TARGET_DEG = 0.5
LOADS = 4


def series_table() -> pd.DataFrame:
    """One row per series, admit rule and specimen: phi_cv and its fit error."""
    sizes = pd.read_csv(FIGURES / "sizes.csv")
    rows = [sizes.rename(columns={"phi_cv_se_deg": "se"})[["series", "admit", "seed", "phi_cv_deg", "se"]]]
    spec = pd.read_csv(FIGURES / "specimens.csv")
    smooth = spec[spec["series"] == "spring [maru2019_cs_smooth]"]
    rows.append(pd.DataFrame({"series": "maru2019_cs_smooth", "admit": smooth["admit"],
                              "seed": smooth["seed"], "phi_cv_deg": smooth["phi_cv_deg"],
                              "se": smooth["phi_cv_se_deg"]}))
    fast = pd.read_csv(REPO / "docs/results/velocity_cs/critical_state/compare_specimens.csv")
    fast = fast[fast["setting"] == "shear.velocity_m_s=0.015"]
    rows.append(pd.DataFrame({"series": "maru2019_cs at 15 mm/s", "admit": "critical_state",
                              "seed": fast["seed"], "phi_cv_deg": fast["phi_deg"],
                              "se": fast["phi_se_deg"]}))
    finished = REPO / "docs/results/velocity_cs/finished/compare_specimens.csv"
    if finished.exists():
        slow = pd.read_csv(finished)
        slow = slow[slow["setting"] == "shear.velocity_m_s=0.015"]
        rows.append(pd.DataFrame({"series": "maru2019_cs at 15 mm/s", "admit": "finished",
                                  "seed": slow["seed"], "phi_cv_deg": slow["phi_deg"],
                                  "se": slow["phi_se_deg"]}))
    return pd.concat(rows, ignore_index=True)


def pooled(table: pd.DataFrame) -> dict:
    groups = [g for _, g in table.groupby("series") if len(g) >= 2]
    df = sum(len(g) - 1 for g in groups)
    ss = sum(((g["phi_cv_deg"] - g["phi_cv_deg"].mean()) ** 2).sum() for g in groups)
    var = ss / df
    sd_low, sd_high = statistics.sd_interval(ss, df)
    within = float((pd.concat(groups)["se"] ** 2).mean())
    return {"series": len(groups), "df": df, "sd": math.sqrt(var), "sd_low": sd_low,
            "sd_high": sd_high, "within_sd": math.sqrt(within),
            "between_sd": math.sqrt(max(var - within, 0.0))}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--cost-from", type=Path, default=None, metavar="RUN_DIR")
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args(argv)
    table = series_table()
    command = "python bench/variance_budget.py" + (
        f" --cost-from {args.cost_from}" if args.cost_from else "") + (
        f" -o {args.output}" if args.output else "")
    lines = [f"`{command}`", "", "Made from tables made by shearbox 0.1.0 "
             "(docs/results/VERSIONS.md).", ""]
    rate = (performance.core_s_per_mm(readers.read_run_folder(args.cost_from)[0])
            if args.cost_from else math.nan)
    out_rows = []
    for admit, label in (("critical_state", "default rule"),
                         ("finished", "sensitivity: flagged tests included")):
        part = table[table["admit"] == admit]
        p = pooled(part)
        n_mid = statistics.specimens_for(p["sd"], TARGET_DEG)
        n_high = statistics.specimens_for(p["sd_high"], TARGET_DEG)
        out_rows.append({"rule": admit, **p, "specimens_for_0.5deg": n_mid,
                         "specimens_for_0.5deg_at_upper_sd": n_high})
        per_series = ", ".join(f"{name} {len(g)}" for name, g in part.groupby("series"))
        lines += [f"**{label}** ({per_series} specimens): pooled SD of φ_cv across specimens "
                  f"{p['sd']:.2f}° (95 % interval {p['sd_low']:.2f}–{p['sd_high']:.2f}°, "
                  f"{p['df']} degrees of freedom over {p['series']} series); within-test part "
                  f"(root mean squared fit error of a specimen's φ) {p['within_sd']:.2f}°, "
                  f"specimen part {p['between_sd']:.2f}°. Specimens for ±{TARGET_DEG}° (95 %): "
                  f"{n_mid} at the pooled SD, {n_high} at its upper bound.", ""]
        if math.isfinite(rate):
            costs = ", ".join(f"{length:g} mm: {n_mid * LOADS * length * rate / 3600:.1f}"
                              for length in (7.5, 15.0, 30.0))
            lines += [f"  At {rate:.0f} core-s per mm of shear (measured on {args.cost_from}), "
                      f"{n_mid} specimens × {LOADS} loads cost, in core-hours, {costs} (shear "
                      "only; a shorter test is cheaper only if its φ_cv is as good, which the "
                      "long shears decide).", ""]
    text = "\n".join(lines)
    print(text)
    if args.output:
        args.output.mkdir(parents=True, exist_ok=True)
        pd.DataFrame(out_rows).to_csv(args.output / "variance_budget.csv", index=False,
                                      float_format="%.4g")
        (args.output / "variance_budget.md").write_text(text)
    return 0

