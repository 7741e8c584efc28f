"""Which interval of a critical-state window's mean means its 95 %? Coverage of every
estimator tried, on synthetic windows with known answers (shearbox.reduction.calibration).

Prints what the synthetic windows are fitted to (the committed results.csv windows and
tau series), the coverage table and its summary, the chosen estimator's valid range and
the trend criterion's pass rates, and writes them to OUT (docs/results/calibration by
default): coverage.csv (every estimator, every cell; for the chosen one also the share of
windows it calls valid and their coverage), trend.csv.

    python bench/estimator_coverage.py [--replicates 1000] [--slow-replicates 150] [--out DIR]
    python bench/estimator_coverage.py --tables-only      # print the tables of OUT again
"""

from __future__ import annotations

import argparse
import glob
import sys
import time
from pathlib import Path

import pandas as pd

from shearbox.reduction import calibration, window

OUT = Path("docs/results/calibration")
#: the tau series to which the ARMA(1,1) is fitted: the former quick case's golden series
#: (300 discs in a 6 cm box, spring, 100 kPa), kept where the golden file of today's quick
#: case no longer holds it
SERIES = Path("docs/results/calibration/tau_series_quick300.csv")


def markdown(frame: pd.DataFrame, digits: int = 3) -> str:
    """A pipe table (pandas' to_markdown needs tabulate, which the project does not use)."""
    def cell(value):
        if isinstance(value, float):
            return f"{value:.{digits}g}" if value == value else ""
        return str(value)

    lines = ["| " + " | ".join(frame.columns) + " |",
             "| " + " | ".join("---" for _ in frame.columns) + " |"]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in frame.itertuples(index=False)]
    return "\n".join(lines) + "\n"


def wide(table: pd.DataFrame, value: str) -> pd.DataFrame:
    """Cells down, estimators across."""
    order = list(dict.fromkeys(table["estimator"]))
    out = table.pivot_table(index=["model", "n", "n_over_tau", "drift"], columns="estimator",
                            values=value, sort=False)[order]
    return out.reset_index()


def published(pattern: str) -> None:
    """What the synthetic windows are fitted to: the committed critical-state windows
    (results.csv: scatter, length in samples, n_eff by the estimator that made them) and
    the one committed tau series (its last half, an ARMA(1,1) by maximum likelihood)."""
    frames = [pd.read_csv(path) for path in sorted(glob.glob(pattern, recursive=True))]
    found = calibration.published_windows(pd.concat(frames, ignore_index=True))
    change = found["change"].abs()
    print(f"published critical-state windows ({pattern}): {len(found)}")
    print(f"  samples in the window: least {found['n'].min():.0f}, quartiles "
          f"{found['n'].quantile(0.25):.0f} / {found['n'].median():.0f} / "
          f"{found['n'].quantile(0.75):.0f}, most {found['n'].max():.0f}")
    print(f"  n_eff as published (emcee): median {found['n_effective'].median():.1f}, least "
          f"{found['n_effective'].min():.1f}, {int((found['n_effective'] < 50).sum())} below 50")
    print(f"  scatter SD/mean: median {found['scatter'].median():.3f} "
          f"(calibration.NOISE_CV = {calibration.NOISE_CV:g})")
    print(f"  |change across the window| / mean: median {change.median():.3f}, "
          f"{int((change > 0.05).sum())} above 5 %, {int((change > 0.10).sum())} above 10 %")
    series = pd.read_csv(SERIES)
    disp = series["disp_m"].to_numpy(float)
    tau = series["tau_pa"].to_numpy(float)[disp >= disp.max() / 2]
    phi, theta, share = calibration.fitted_white_share(tau)
    print(f"committed tau series {SERIES} (last half, {len(tau)} samples): ARMA(1,1) phi "
          f"{phi:.3f}, theta {theta:.3f}: white share {share:.3f} "
          f"(calibration.ARMA_WHITE_SHARE = {calibration.ARMA_WHITE_SHARE:g})")


def headline(table: pd.DataFrame) -> pd.DataFrame:
    """Per estimator: its replicates a cell, the worst coverage at n/tau_int 5, the worst
    and best over the lengths that occur (n/tau_int 8-50), the median width over the
    ideal one there, and the least n/tau_int from which coverage stays >= 90 %."""
    rows = []
    for name, part in table.groupby("estimator", sort=False):
        short, occurring = part[part["n_over_tau"] < 8], part[part["n_over_tau"] >= 8]
        rows.append({"estimator": name, "replicates": int(part["replicates"].iloc[0]),
                     "worst at n/tau 5": float(short["coverage"].min()),
                     "worst at 8-50": float(occurring["coverage"].min()),
                     "best at 8-50": float(occurring["coverage"].max()),
                     "width / ideal": float(occurring["width_ratio"].median()),
                     ">= 90 % from n/tau": calibration.valid_range(table, name)})
    return pd.DataFrame(rows)


def flagged(table: pd.DataFrame) -> pd.DataFrame:
    """The chosen estimator per n/tau_int (worst and best over models, lengths, drifts):
    its coverage, the share of windows whose estimated n_eff makes them valid, and the
    coverage among those."""
    part = table[table["estimator"] == calibration.CHOSEN]
    return part.groupby("n_over_tau", as_index=False).agg(
        coverage_min=("coverage", "min"), valid_share_min=("valid_share", "min"),
        valid_share_max=("valid_share", "max"),
        coverage_if_valid_min=("coverage_if_valid", "min"))


def trend_headline(trend: pd.DataFrame) -> pd.DataFrame:
    """The trend criterion's estimator and the one it replaces, per scatter and drift."""
    keep = [calibration.TREND_CHOSEN, *calibration.TREND_SLOW]
    summary = calibration.trend_summary(trend)
    return summary[summary["estimator"].isin(keep)].reset_index(drop=True)


def report(out: Path) -> None:
    """Print the tables docs/analysis.md quotes, from the CSV files in ``out``."""
    table = pd.read_csv(out / "coverage.csv")
    trend = pd.read_csv(out / "trend.csv")
    pd.set_option("display.width", 250)
    pd.set_option("display.max_columns", 40)
    pd.set_option("display.max_rows", 500)
    print()
    print(wide(table, "coverage").round(3).to_string(index=False))
    print()
    print(calibration.summary(table).round(3).to_string(index=False))
    print()
    print(markdown(headline(table), 3))
    lowest = calibration.valid_range(table, calibration.CHOSEN)
    print(f"chosen: {calibration.CHOSEN}; coverage >= 90 % in every cell from n/tau_int = "
          f"{lowest:g} (window.VALID_N_EFFECTIVE = {window.VALID_N_EFFECTIVE:g}); the windows "
          f"it calls valid (estimated n_eff >= {window.VALID_N_EFFECTIVE:g}):\n")
    print(markdown(flagged(table), 3))
    print(f"trend: two-sided 90 % interval of the change inside +-5 % of the mean "
          f"({calibration.TREND_CHOSEN}), against the rule it replaces "
          f"(|change| <= max(5 %, 2 SE)), per scatter SD/mean and true drift:\n")
    print(markdown(trend_headline(trend), 3))
    counts = table.groupby("estimator", sort=False)["replicates"].first()
    print(f"replicates a cell: {counts.max()} ({counts.min()} for "
          f"{', '.join(counts[counts < counts.max()].index)}); trend: "
          f"{trend['replicates'].max()} ({trend['replicates'].min()} for "
          f"{', '.join(calibration.TREND_SLOW)})")


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--replicates", type=int, default=1000)
    parser.add_argument("--slow-replicates", type=int, default=150,
                        help="replicates per cell for the estimators that run row by row "
                             "slowly (calibration.SLOW, calibration.TREND_SLOW)")
    parser.add_argument("--trend-replicates", type=int, default=1000)
    parser.add_argument("--seed", type=int, default=calibration.SEED)
    parser.add_argument("--out", type=Path, default=OUT)
    parser.add_argument("--published", default="docs/results/**/results.csv",
                        help="the results.csv tables the windows are fitted to (a glob)")
    parser.add_argument("--tables-only", action="store_true",
                        help="print the tables from the CSV files already in OUT")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    log = (lambda _: None) if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    published(args.published)
    if not args.tables_only:
        start = time.perf_counter()
        table = calibration.coverage_table(
            calibration.cells(), replicates=args.replicates, seed=args.seed,
            replicates_of={name: args.slow_replicates for name in calibration.SLOW},
            progress=log)
        trend = calibration.trend_table(calibration.trend_cells(),
                                        replicates=args.trend_replicates,
                                        slow_replicates=args.slow_replicates,
                                        seed=args.seed + 1, progress=log)
        args.out.mkdir(parents=True, exist_ok=True)
        table.to_csv(args.out / "coverage.csv", index=False, float_format="%.4g")
        trend.to_csv(args.out / "trend.csv", index=False, float_format="%.4g")
        print(f"simulated in {time.perf_counter() - start:.0f} s, seed {args.seed}; tables in "
              f"{args.out}")
    report(args.out)
    return 0

