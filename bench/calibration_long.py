"""The long shears that calibrate the critical-state answer (cases/calibration_long.toml):
their plateau means, and the stop rule replayed on them.

    python bench/calibration_long.py RUN_DIR [-o docs/results/calibration]

For every test of RUN_DIR (sheared with shear.stop = "distance" towards 30 mm; a test still
running counts with what it has, and its row says how far it got) it prints and writes

* ``long_shears.csv``: tau over 7.5-15 mm and over 15-30 mm (the long-run mean, fixed
  before the runs) with their 95 % intervals (shearbox.window_mean), both on the nominal
  width W and on the width still in contact, W - delta; the change from the first window
  to the second; and the shipped stop rule replayed look by look (every segment, as a run
  checks it, up to 15 mm): where it would have stopped, its tau_cv there and whether that
  lies within 5 % of the long-run mean;
* ``long_shears.png``: tau against displacement per load, the two windows' means as bars;
* ``long_shears.md``: the same as markdown, with the count of stops within 5 % and its
  Clopper-Pearson interval, and phi through the origin per specimen from the long-run
  means where a specimen has both 100 and 400 kPa.

Only tests that reached a window's end enter that window's figures; nothing is
extrapolated.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from shearbox import analysis, readers, statistics, strength, window

#: the windows, fixed before the runs: the plateau of a 15 mm shear, and the long run
FIRST_MM = (7.5, 15.0)
LONG_MM = (15.0, 30.0)
#: the stop rule is replayed up to the study's hard limit
REPLAY_LIMIT_MM = 15.0
#: how close the stopped tau_cv must come to the long-run mean
TOLERANCE = 0.05


def window_figures(disp_mm: np.ndarray, tau: np.ndarray, span: tuple[float, float]) -> dict:
    """The mean of tau over ``span`` with its interval; NaN where the series ends before."""
    low, high = span
    if disp_mm[-1] < high - 1e-6:
        return {"mean": math.nan, "low": math.nan, "high": math.nan, "n_effective": math.nan}
    inside = (disp_mm >= low) & (disp_mm <= high)
    found = window.window_mean(tau[inside])
    return {"mean": found.mean, "low": found.low, "high": found.high,
            "n_effective": found.n_effective}


def replay(curve: pd.DataFrame, rule: strength.StopRule, segment_mm: float,
           limit_mm: float) -> tuple[float, float]:
    """Where the shipped rule, checked after every segment, first stops the curve (NaN
    where it never does by ``limit_mm``), and its tau_cv there."""
    end = min(float(curve["disp_mm"].iloc[-1]), limit_mm)
    for stop in np.arange(segment_mm, end + 1e-9, segment_mm):
        part = curve[curve["disp_mm"] <= stop + 1e-9]
        if strength.check_stop(part, rule).met:
            found = strength.strength(part, rule)
            tau_cv = found.critical.tau_kpa if found.critical else math.nan
            return float(stop), tau_cv
    return math.nan, math.nan


def figure(outputs: list, path: Path) -> None:
    """tau (moving median) against displacement, one panel per load, with the two windows'
    means as bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shearbox import report

    loads = sorted({float(o.meta["sigma_pa"]) / 1e3 for o in outputs})
    fig, axes = plt.subplots(1, len(loads), figsize=(5.2 * len(loads), 3.8), squeeze=False)
    for ax, load in zip(axes[0], loads):
        for o in outputs:
            if float(o.meta["sigma_pa"]) / 1e3 != load:
                continue
            curve = analysis.shear_curve(o.shear.frame)
            line, = ax.plot(curve["disp_mm"], curve["tau_smooth_kpa"], lw=0.9,
                            label=o.meta["specimen_id"])
            d, tau = curve["disp_mm"].to_numpy(float), curve["tau_kpa"].to_numpy(float)
            for span in (FIRST_MM, LONG_MM):
                w = window_figures(d, tau, span)
                if math.isfinite(w["mean"]):
                    ax.hlines(w["mean"], *span, color=line.get_color(), lw=2.5, alpha=0.6)
        ax.set_title(f"{load:g} kPa")
        ax.set_xlabel("shear displacement (mm)")
        ax.set_ylabel("τ on W (kPa)")
        ax.legend(fontsize=8)
    fig.tight_layout()
    report.save_png(fig, path)
    plt.close(fig)


def one_test(output: readers.TestOutput, segment_mm: float) -> dict:
    meta = output.meta
    curve = analysis.shear_curve(output.shear.frame)
    disp_mm = curve["disp_mm"].to_numpy(float)
    tau = curve["tau_kpa"].to_numpy(float)
    width_mm = float(meta["width_m"]) * 1e3
    # on the width still in contact: the same force over (W - delta)
    tau_contact = tau * width_mm / (width_mm - disp_mm)
    row = {"test": meta["test_id"], "specimen": meta["specimen_id"],
           "sigma_kpa": float(meta["sigma_pa"]) / 1e3, "reached_mm": float(disp_mm[-1])}
    for name, values in (("", tau), ("_contact", tau_contact)):
        for label, span in (("7.5_15", FIRST_MM), ("15_30", LONG_MM)):
            w = window_figures(disp_mm, values, span)
            row[f"tau{name}_{label}_kpa"] = w["mean"]
            row[f"tau{name}_{label}_low_kpa"] = w["low"]
            row[f"tau{name}_{label}_high_kpa"] = w["high"]
            if not name:
                row[f"n_eff_{label}"] = w["n_effective"]
        row[f"change{name}_pct"] = 100 * (row[f"tau{name}_15_30_kpa"] / row[f"tau{name}_7.5_15_kpa"] - 1)
    rule = analysis.stop_rule_of(meta)
    row["stop_mm"], row["tau_cv_stop_kpa"] = replay(curve, rule, segment_mm, REPLAY_LIMIT_MM)
    long_run = row["tau_15_30_kpa"]
    row["stop_within_5pct"] = (abs(row["tau_cv_stop_kpa"] / long_run - 1) <= TOLERANCE
                               if math.isfinite(row["tau_cv_stop_kpa"]) and math.isfinite(long_run)
                               else None)
    return row


def specimen_phis(table: pd.DataFrame) -> pd.DataFrame:
    rows = []
    for specimen, tests in table.groupby("specimen"):
        done = tests[np.isfinite(tests["tau_15_30_kpa"])]
        if set(done["sigma_kpa"]) >= {100.0, 400.0}:
            fit = statistics.fit_through_origin(done["sigma_kpa"], done["tau_15_30_kpa"])
            rows.append({"specimen": specimen, "loads": len(done), "phi_15_30_deg": fit.phi_deg})
    return pd.DataFrame(rows, columns=["specimen", "loads", "phi_15_30_deg"])


def markdown(table: pd.DataFrame, phis: pd.DataFrame, command: str) -> str:
    from shearbox.report import markdown_table

    def f(x, spec=".1f"):
        return "–" if not (isinstance(x, (int, float)) and math.isfinite(x)) else format(x, spec)

    def interval(m, a, b):
        return f"{f(m)} ({f(a)}–{f(b)})" if math.isfinite(m) else "–"

    complete = table[table["reached_mm"] >= LONG_MM[1] - 1e-6]
    lines = [f"`{command}`", "",
             f"{len(complete)} of {len(table)} test(s) sheared to {LONG_MM[1]:g} mm; "
             + ("**partial**: the others are still shearing and count only in the "
                "windows they have reached." if len(complete) < len(table) else "all complete."),
             "", markdown_table(pd.DataFrame({
                 "test": table["test"], "reached (mm)": table["reached_mm"].map(f),
                 "τ 7.5–15 mm (kPa)": [interval(m, a, b) for m, a, b in zip(
                     table["tau_7.5_15_kpa"], table["tau_7.5_15_low_kpa"], table["tau_7.5_15_high_kpa"])],
                 "τ 15–30 mm (kPa)": [interval(m, a, b) for m, a, b in zip(
                     table["tau_15_30_kpa"], table["tau_15_30_low_kpa"], table["tau_15_30_high_kpa"])],
                 "change (%)": table["change_pct"].map(lambda x: f(x, "+.1f")),
                 "change on W − δ (%)": table["change_contact_pct"].map(lambda x: f(x, "+.1f")),
                 "W − δ / W, 15–30 mm (%)": [f(100 * (c / n - 1), "+.1f") for c, n in zip(
                     table["tau_contact_15_30_kpa"], table["tau_15_30_kpa"])],
                 "rule stops at (mm)": table["stop_mm"].map(f),
                 "τ_cv there (kPa)": table["tau_cv_stop_kpa"].map(f)}))]
    judged = table["stop_within_5pct"].dropna()
    replayed = table[table["reached_mm"] >= REPLAY_LIMIT_MM - 1e-6]
    stops = int(np.isfinite(replayed["stop_mm"]).sum())
    lines += ["", f"The shipped rule, replayed every segment up to {REPLAY_LIMIT_MM:g} mm, stops "
              f"{stops} of the {len(replayed)} test(s) that reached {REPLAY_LIMIT_MM:g} mm."]
    if len(judged):
        hits = int(judged.astype(bool).sum())
        ci = stats.binomtest(hits, len(judged)).proportion_ci(0.95, method="exact")
        lines.append(f"Of the stops whose test has a long-run mean, {hits} of {len(judged)} "
                     f"lie within {100 * TOLERANCE:g} % of it (95 % Clopper–Pearson interval "
                     f"{ci.low:.2f}–{ci.high:.2f}).")
    both = table[np.isfinite(table["tau_7.5_15_low_kpa"]) & np.isfinite(table["tau_15_30_kpa"])]
    if len(both):
        covered = int(((both["tau_7.5_15_low_kpa"] <= both["tau_15_30_kpa"])
                       & (both["tau_15_30_kpa"] <= both["tau_7.5_15_high_kpa"])).sum())
        ci = stats.binomtest(covered, len(both)).proportion_ci(0.95, method="exact")
        lines.append(f"The 95 % interval of the 7.5–15 mm mean (shearbox.window_mean) covers "
                     f"the test's 15–30 mm mean in {covered} of {len(both)} test(s) (95 % "
                     f"Clopper–Pearson interval of the coverage {ci.low:.2f}–{ci.high:.2f}).")
    over = table["change_pct"].dropna()
    if len(over):
        lines.append(f"Change of the mean from 7.5–15 mm to 15–30 mm: {len(over)} test(s), "
                     f"{int((over.abs() > 100 * TOLERANCE).sum())} by more than "
                     f"{100 * TOLERANCE:g} %.")
    if len(phis):
        lines += ["", "φ through the origin of the 15–30 mm means, per specimen with 100 and "
                  "400 kPa:", "", markdown_table(phis.assign(
                      phi_15_30_deg=phis["phi_15_30_deg"].map(lambda x: f(x, ".2f"))))]
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("-o", "--output", type=Path, default=None)
    parser.add_argument("--segment-mm", type=float, default=0.5)
    args = parser.parse_args()
    outputs, _ = readers.read_run_folder(args.run_dir)
    outputs = [o for o in outputs if o.shear is not None and len(o.shear.frame) >= 10]
    rows = [one_test(o, args.segment_mm) for o in outputs]
    table = pd.DataFrame(rows).sort_values(["specimen", "sigma_kpa"]).reset_index(drop=True)
    phis = specimen_phis(table)
    command = f"python bench/calibration_long.py {args.run_dir}" + (
        f" -o {args.output}" if args.output else "")
    text = markdown(table, phis, command)
    print(text)
    if args.output:
        args.output.mkdir(parents=True, exist_ok=True)
        table.to_csv(args.output / "long_shears.csv", index=False, float_format="%.6g")
        (args.output / "long_shears.md").write_text(text)
        figure(outputs, args.output / "long_shears.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
