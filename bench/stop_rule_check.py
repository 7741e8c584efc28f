"""Does the stop rule stop at the answer? Replays the rule on long shears.

For every test of the given run folders (sheared to their hard limit with
``shear.stop = "distance"``, e.g. 12 mm), the rule of a case file's ``[shear]`` table
(default: today's defaults) is checked after every segment, as a run would check it. The
script prints where the rule would have stopped, tau_f and tau_cv there, and the same
figures from the whole long shear, and per specimen and law phi_f and phi_cv (c = 0) both
ways: if the rule stops at the answer, the two agree within their errors.

    python bench/stop_rule_check.py RUN_DIR [RUN_DIR ...] [--case CASE.toml]
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox import analysis, readers, statistics, strength
from shearbox.case import ShearTable, load_case


def replay(curve: pd.DataFrame, rule: strength.StopRule, segment_mm: float) -> tuple[float, strength.Strength]:
    """Where the rule stops a curve (its end if never) and the strength there."""
    end = float(curve["disp_mm"].iloc[-1])
    for stop in np.arange(segment_mm, end + 1e-9, segment_mm):
        part = curve[curve["disp_mm"] <= stop + 1e-9]
        if strength.check_stop(part, rule).met:
            return float(stop), strength.strength(part, rule)
    return end, strength.strength(curve, rule)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", type=Path)
    parser.add_argument("--case", type=Path, help="take the rule from this case's [shear] table")
    args = parser.parse_args()
    shear = load_case(args.case).model.shear if args.case else ShearTable()
    rows = []
    for run_dir in args.run_dirs:
        outputs, _ = readers.read_run_folder(run_dir)
        for output in outputs:
            if output.shear is None or len(output.shear.frame) < 10:
                continue
            rule = strength.StopRule.from_shear_table(shear, float(output.meta["d50_m"]))
            curve = analysis.shear_curve(output.shear.frame)
            stop_mm, at_stop = replay(curve, rule, shear.segment_m * 1e3)
            whole = strength.strength(curve, rule)
            rows.append({
                "test": output.meta["test_id"], "specimen": output.meta["specimen_id"],
                "law": output.meta["law"], "sigma_kpa": float(output.meta["sigma_pa"]) / 1e3,
                "reached_mm": float(curve["disp_mm"].iloc[-1]), "stop_mm": stop_mm,
                "state_at_stop": at_stop.state, "tau_f_stop": at_stop.tau_f_kpa,
                "peak_stop": at_stop.distinct_peak,
                "tau_cv_stop": at_stop.critical.tau_kpa if at_stop.critical else math.nan,
                "tau_cv_se_stop": at_stop.critical.tau_se_kpa if at_stop.critical else math.nan,
                "state_whole": whole.state, "tau_f_whole": whole.tau_f_kpa,
                "tau_cv_whole": whole.critical.tau_kpa if whole.critical else math.nan,
                "tau_cv_se_whole": whole.critical.tau_se_kpa if whole.critical else math.nan,
            })
    table = pd.DataFrame(rows)
    if table.empty:
        print("no sheared tests found")
        return 1
    pd.set_option("display.width", 200)
    print("rule:", {k: getattr(shear, k) for k in ("min_distance_m", "post_peak_m", "window_fraction",
                                                    "window_m", "tau_trend", "tau_se_fraction",
                                                    "height_trend_d50")})
    print(table.to_string(index=False, float_format=lambda v: f"{v:.2f}"))
    print()
    for (specimen, law), group in table.groupby(["specimen", "law"]):
        line = [f"{specimen} {law}:"]
        for name, column in (("phi_f", "tau_f"), ("phi_cv", "tau_cv")):
            both = []
            for when in ("stop", "whole"):
                ok = group[np.isfinite(group[f"{column}_{when}"])]
                fit = statistics.fit_through_origin(ok["sigma_kpa"], ok[f"{column}_{when}"])
                both.append(f"{fit.phi_deg:.2f} ± {fit.phi_se_deg:.2f}")
            line.append(f"{name} at stop {both[0]}, over the whole shear {both[1]};")
        print(" ".join(line))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
