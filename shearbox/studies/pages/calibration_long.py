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
* ``stop_rules.csv``: the shipped rule and the two variants the synthetic study left
  (``RULES``, fixed by that study before these shears were read) replayed look by look
  to 15 and to 30 mm: per rule and horizon the stops, the false stops (tau_cv more than
  5 % from the long-run mean) with their Clopper-Pearson interval, the mean length at the
  stop and the shear time saved against shearing every test to the horizon;
* ``shear_length.csv``: the variance budget as a function of shear length L: per L the
  critical-state window [L/2, L] (the shipped window_fraction), phi through the origin per
  specimen from its 100 and 400 kPa tests, the within-test error of that phi (the two
  windows' standard errors carried through the fit), the spread across specimens, and
  from them the specimens and core hours for phi_cv to +-0.5 degree (95 %);
* ``long_shears.png``: tau against displacement per load, the two windows' means as bars;
* ``long_shears.md``: the same as markdown, with the count of stops within 5 % and its
  Clopper-Pearson interval, and phi through the origin per specimen from the long-run
  means where a specimen has both 100 and 400 kPa.

Only tests that reached a window's end enter that window's figures; nothing is
extrapolated.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from shearbox.storage import readers
from shearbox.reduction import analysis, statistics, strength, window
from shearbox.studies.pages import performance
from shearbox.studies.pages.stop_rule_simulation import clopper_pearson

#: the windows, fixed before the runs: the plateau of a 15 mm shear, and the long run
FIRST_MM = (7.5, 15.0)
LONG_MM = (15.0, 30.0)
#: the stop rule is replayed up to the study's hard limit
REPLAY_LIMIT_MM = 15.0
#: how close the stopped tau_cv must come to the long-run mean
TOLERANCE = 0.05
#: the horizons at which the replayed rules are judged: the study's hard limit and the
#: long shears' own
HORIZONS_MM = (15.0, 30.0)
#: the shear lengths of the variance budget (the window is the last half of each)
LENGTHS_MM = (7.5, 10.0, 15.0, 20.0, 30.0)
#: the precision the budget is for: phi_cv to +-0.5 degree at 95 %
TARGET_DEG = 0.5


@dataclasses.dataclass(frozen=True)
class Rule:
    """A stop rule to replay: the [shear] settings it changes from the test's own, and the
    number of consecutive looks at which it must be met."""

    name: str
    changes: dict
    consecutive: int = 1

    def of(self, shipped: strength.StopRule) -> strength.StopRule:
        return dataclasses.replace(shipped, **self.changes)


#: the shipped rule and the two variants the synthetic study (docs/analysis.md, "The stop
#: rule on synthetic shears") found best at the full-size noise: its reachable tolerances,
#: and those from 12 mm with two consecutive looks
RULES = (
    Rule("shipped", {}),
    Rule("reachable tolerances", {"tau_trend": 0.3, "tau_se_fraction": 0.04}),
    Rule("reachable, 12 mm, two consecutive looks",
         {"tau_trend": 0.3, "tau_se_fraction": 0.04, "min_distance_m": 0.012}, 2),
)


def window_figures(disp_mm: np.ndarray, tau: np.ndarray, span: tuple[float, float]) -> dict:
    """The mean of tau over ``span`` with its interval; NaN where the series ends before."""
    low, high = span
    if disp_mm[-1] < high - 1e-6:
        return {"mean": math.nan, "low": math.nan, "high": math.nan, "n_effective": math.nan}
    inside = (disp_mm >= low) & (disp_mm <= high)
    found = window.window_mean(tau[inside])
    return {"mean": found.mean, "low": found.low, "high": found.high,
            "n_effective": found.n_effective}


def replayed_rules(outputs: list, table: pd.DataFrame, segment_mm: float) -> pd.DataFrame:
    """Every rule of RULES replayed on every test that reached a horizon, judged against
    the test's 15-30 mm mean; one row per rule and horizon."""
    long_run = dict(zip(table["test"], table["tau_15_30_kpa"]))
    stops = {}
    for output in outputs:
        curve = analysis.shear_curve(output.shear.frame)
        shipped = analysis.stop_rule_of(output.meta)
        for rule in RULES:
            stops[rule.name, output.meta["test_id"]] = strength.replay_stop_rule(
                curve, rule.of(shipped), segment_mm, max(HORIZONS_MM), rule.consecutive)
    reached = dict(zip(table["test"], table["reached_mm"]))
    rows = []
    for rule in RULES:
        for horizon in HORIZONS_MM:
            tests = [t for t in reached if reached[t] >= horizon - 1e-6
                     and math.isfinite(long_run[t])]
            stopped = [(t, *stops[rule.name, t]) for t in tests
                       if stops[rule.name, t][0] <= horizon + 1e-9]
            false = [t for t, _, tau_cv in stopped
                     if not abs(tau_cv / long_run[t] - 1) <= TOLERANCE]
            low, high = clopper_pearson(len(false), len(stopped))
            sheared = sum(at for _, at, _ in stopped) + horizon * (len(tests) - len(stopped))
            rows.append({"rule": rule.name, "horizon_mm": horizon, "tests": len(tests),
                         "stops": len(stopped), "false_stops": len(false),
                         "false_rate": len(false) / len(stopped) if stopped else math.nan,
                         "false_rate_low": low, "false_rate_high": high,
                         "mean_stop_mm": (float(np.mean([at for _, at, _ in stopped]))
                                          if stopped else math.nan),
                         "shear_saved_pct": (100 * (1 - sheared / (horizon * len(tests)))
                                             if tests else math.nan)})
    return pd.DataFrame(rows)


def shear_length_budget(outputs: list, core_s_per_mm: float) -> pd.DataFrame:
    """phi through the origin of the window [L/2, L] per specimen (100 and 400 kPa), its
    within-test standard error (the windows' standard errors through the fit) and the
    spread across specimens, per shear length L; the specimens n with
    t(0.975, n - 1) SD / sqrt(n) <= TARGET_DEG at the measured SD, and their core hours
    (two tests a specimen, L mm each)."""
    by_specimen: dict[str, dict[float, readers.TestOutput]] = {}
    for o in outputs:
        by_specimen.setdefault(o.meta["specimen_id"], {})[float(o.meta["sigma_pa"]) / 1e3] = o
    rows = []
    for length in LENGTHS_MM:
        phis, errors = [], []
        for tests in by_specimen.values():
            if not {100.0, 400.0} <= set(tests):
                continue
            sigma, mean, se = [], [], []
            for load in (100.0, 400.0):
                curve = analysis.shear_curve(tests[load].shear.frame)
                d, tau = curve["disp_mm"].to_numpy(float), curve["tau_kpa"].to_numpy(float)
                if d[-1] < length - 1e-6:
                    break
                found = window.window_mean(tau[(d >= length / 2) & (d <= length)])
                sigma.append(load)
                mean.append(found.mean)
                se.append(found.standard_error)
            if len(sigma) < 2:
                continue
            sigma, mean, se = np.array(sigma), np.array(mean), np.array(se)
            slope = float(sigma @ mean) / float(sigma @ sigma)
            slope_se = math.sqrt(float((sigma ** 2) @ (se ** 2))) / float(sigma @ sigma)
            phis.append(math.degrees(math.atan(slope)))
            errors.append(math.degrees(slope_se / (1 + slope ** 2)))
        n = len(phis)
        sd = float(np.std(phis, ddof=1)) if n >= 2 else math.nan
        needed = statistics.specimens_for(sd, TARGET_DEG) if math.isfinite(sd) else None
        rows.append({"shear_mm": length, "window_mm": f"{length / 2:g}-{length:g}",
                     "specimens": n, "phi_mean_deg": float(np.mean(phis)) if n else math.nan,
                     "phi_sd_deg": sd,
                     "within_test_sd_deg": (math.sqrt(float(np.mean(np.square(errors))))
                                            if n else math.nan),
                     "specimens_for_target": needed,
                     "core_h_for_target": (needed * 2 * length * core_s_per_mm / 3600
                                           if needed else math.nan)})
    return pd.DataFrame(rows)


def figure(outputs: list, path: Path) -> None:
    """tau (moving median) against displacement, one panel per load, with the two windows'
    means as bars."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    # with matplotlib, here only: output.report brings it (output.plots)
    from shearbox.output import report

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
    row["stop_mm"], row["tau_cv_stop_kpa"] = strength.replay_stop_rule(curve, rule, segment_mm,
                                                                   REPLAY_LIMIT_MM)
    long_run = row["tau_15_30_kpa"]
    row["stop_within_5pct"] = (abs(row["tau_cv_stop_kpa"] / long_run - 1) <= TOLERANCE
                               if math.isfinite(row["tau_cv_stop_kpa"]) and math.isfinite(long_run)
                               else None)
    return row


def specimen_phis(table: pd.DataFrame) -> pd.DataFrame:
    """phi through the origin of the 15-30 mm means per specimen: from 100 and 400 kPa (as
    for every specimen), and from all its loads where it has more."""
    rows = []
    for specimen, tests in table.groupby("specimen"):
        done = tests[np.isfinite(tests["tau_15_30_kpa"])]
        ends = done[done["sigma_kpa"].isin([100.0, 400.0])]
        if set(ends["sigma_kpa"]) >= {100.0, 400.0}:
            fit = statistics.fit_through_origin(ends["sigma_kpa"], ends["tau_15_30_kpa"])
            every = statistics.fit_through_origin(done["sigma_kpa"], done["tau_15_30_kpa"])
            rows.append({"specimen": specimen, "phi_15_30_deg": fit.phi_deg, "loads": len(done),
                         "phi_15_30_all_loads_deg": every.phi_deg if len(done) > 2 else math.nan})
    return pd.DataFrame(rows, columns=["specimen", "phi_15_30_deg", "loads",
                                       "phi_15_30_all_loads_deg"])


def markdown(table: pd.DataFrame, phis: pd.DataFrame, rules: pd.DataFrame,
             lengths: pd.DataFrame, rate: float, command: str) -> str:
    # lazy: output.report brings matplotlib (output.plots), which the tables do not need
    from shearbox.output.report import markdown_table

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
        lines += ["", "φ through the origin of the 15–30 mm means, per specimen: from its 100 and "
                  "400 kPa tests, and from all its loads where it has more:", "",
                  markdown_table(pd.DataFrame({
                      "specimen": phis["specimen"],
                      "φ, 100 and 400 kPa (°)": phis["phi_15_30_deg"].map(lambda x: f(x, ".2f")),
                      "loads": phis["loads"],
                      "φ, all loads (°)": phis["phi_15_30_all_loads_deg"].map(lambda x: f(x, ".2f"))}))]
        if len(phis) >= 2:
            spread = statistics.mean_interval(phis["phi_15_30_deg"])
            lines.append(f"\nOver the {spread.n} specimens: φ = {spread.mean:.2f}° (95 % t "
                         f"interval {spread.low:.2f}–{spread.high:.2f}°, SD {spread.sd:.2f}°).")
    lines += ["", "The rules replayed look by look (every segment), judged against each test's "
              "15–30 mm mean; a false stop is a τ_cv more than "
              f"{100 * TOLERANCE:g} % from it; *shear saved* against shearing every test to "
              "the horizon:", "", markdown_table(pd.DataFrame({
                  "rule": rules["rule"], "horizon (mm)": rules["horizon_mm"].map(lambda x: f(x, "g")),
                  "stops": [f"{s} of {t}" for s, t in zip(rules["stops"], rules["tests"])],
                  "false stops [95 % CP]": [
                      f"{k} of {s}" + (f" ({100 * r:.0f} % [{100 * a:.0f}, {100 * b:.0f} %])" if s else "")
                      for k, s, r, a, b in zip(rules["false_stops"], rules["stops"], rules["false_rate"],
                                               rules["false_rate_low"], rules["false_rate_high"])],
                  "mean stop (mm)": rules["mean_stop_mm"].map(f),
                  "shear saved (%)": rules["shear_saved_pct"].map(lambda x: f(x, ".0f"))}))]
    lines += ["", "φ of the window [L/2, L] per specimen (100 and 400 kPa through the origin) "
              "against the shear length L: its mean and SD across specimens, the within-test "
              "SD (the windows' standard errors through the fit), and the specimens and core "
              f"hours (two tests a specimen, L mm each, at {f(rate, '.0f')} core-s per mm "
              f"measured here) for φ_cv to ±{TARGET_DEG:g}° (95 %) at that SD:", "",
              markdown_table(pd.DataFrame({
                  "L (mm)": lengths["shear_mm"].map(lambda x: f(x, "g")),
                  "window (mm)": lengths["window_mm"], "specimens": lengths["specimens"],
                  "φ mean (°)": lengths["phi_mean_deg"].map(lambda x: f(x, ".2f")),
                  "SD across specimens (°)": lengths["phi_sd_deg"].map(lambda x: f(x, ".2f")),
                  "within-test SD (°)": lengths["within_test_sd_deg"].map(lambda x: f(x, ".2f")),
                  "specimens for ±0.5°": lengths["specimens_for_target"].map(
                      lambda x: "–" if pd.isna(x) else str(int(x))),
                  "core hours": lengths["core_h_for_target"].map(f)}))]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("-o", "--output", type=Path, default=None)
    parser.add_argument("--segment-mm", type=float, default=0.5)
    args = parser.parse_args(argv)
    outputs, _ = readers.read_run_folder(args.run_dir)
    outputs = [o for o in outputs if o.shear is not None and len(o.shear.frame) >= 10]
    rows = [one_test(o, args.segment_mm) for o in outputs]
    table = pd.DataFrame(rows).sort_values(["specimen", "sigma_kpa"]).reset_index(drop=True)
    phis = specimen_phis(table)
    rules = replayed_rules(outputs, table, args.segment_mm)
    rate = performance.core_s_per_mm(outputs)
    lengths = shear_length_budget(outputs, rate)
    command = f"python bench/calibration_long.py {args.run_dir}" + (
        f" -o {args.output}" if args.output else "")
    text = markdown(table, phis, rules, lengths, rate, command)
    print(text)
    if args.output:
        args.output.mkdir(parents=True, exist_ok=True)
        table.to_csv(args.output / "long_shears.csv", index=False, float_format="%.6g")
        rules.to_csv(args.output / "stop_rules.csv", index=False, float_format="%.6g")
        lengths.to_csv(args.output / "shear_length.csv", index=False, float_format="%.6g")
        (args.output / "long_shears.md").write_text(text)
        figure(outputs, args.output / "long_shears.png")
    return 0

