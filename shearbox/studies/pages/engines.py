"""The cross-engine check of docs/engines.md: the same packed specimens sheared by
LAMMPS and LIGGGHTS, the spring law (LAMMPS's custom gran/distance and built-in pair
granular, LIGGGHTS's hooke/stiffness) and Hertz/Mindlin, side by side.

    python bench/engines_page.py runs/maru2019_cs runs/maru2019_cs_builtin \
        runs/maru2019_cs_liggghts runs/maru2019_cs_hertz runs/maru2019_cs_hertz_s23 \
        runs/maru2019_cs_hertz_liggghts -o docs/results/engines

Each folder is analysed afresh (shearbox.reduction.analysis, the rules of docs/analysis.md); its
engine is its own case's. Only the tests of the check are kept (``--seeds``, ``--loads``,
the laws the engines share). Writes

* ``tau_displacement.png``: τ (moving median) against shear displacement, one panel per
  specimen and load, one line per engine and law, the critical-state window as a bar at τ_cv;
* ``tests.csv``: one row per test (strength, the window, the compacted and final state, and
  over one stretch of shear that every test reaches, ``--stretch-mm``: the mean kinetic
  energy and the standard deviation of τ, how agitated the specimen is);
* ``pairs.csv``: per specimen and load, each engine or variant against its LAMMPS reference
  (the custom spring for the spring laws, pair granular's Hertz/Mindlin), Δτ_cv with the
  two windows' errors combined, Δ of the compacted area fraction and coordination, the
  agitation ratios, and how far the two τ curves track each other (:func:`tracking_mm`);
* ``phi.csv``: φ_cv and φ_f per series and specimen, through the origin on the check's
  loads (shearbox.reduction.statistics.specimen_phis: only with a usable test at each load),

and ``tables.md`` (the three tables as markdown, also printed), which docs/engines.md
quotes. Nothing here is a new rule.
"""

from __future__ import annotations

import argparse
import math
import warnings
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from shearbox.storage import readers, runfolder  # noqa: E402
from shearbox.reduction import analysis, statistics, strength
from shearbox.output import report
from shearbox.run import study
# the study page's selection and φ per specimen (one rule: shearbox.reduction.statistics.specimen_phis)
from shearbox.studies.pages.maru2019 import sheared_only, specimen_phis  # noqa: E402

#: each series against its reference on LAMMPS (the laws differ in how they are built, not in
#: what they model: docs/engines.md)
REFERENCE = {
    ("spring", "liggghts"): ("spring", "lammps"),
    ("spring_builtin", "lammps"): ("spring", "lammps"),
    ("hertz_mindlin", "liggghts"): ("hertz_mindlin", "lammps"),
}
LAWS = ("spring", "spring_builtin", "hertz_mindlin")
STYLE = {   # (colour, line style) per series: one colour per law family, engines by style
    ("spring", "lammps"): ("tab:red", "-"),
    ("spring_builtin", "lammps"): ("tab:orange", "-."),
    ("spring", "liggghts"): ("tab:red", "--"),
    ("hertz_mindlin", "lammps"): ("tab:blue", "-"),
    ("hertz_mindlin", "liggghts"): ("tab:blue", "--"),
}


def series_name(law: str, engine: str) -> str:
    return f"{law} on {engine}"


def load(folders: list[Path], seeds: set[int], loads: set[float]):
    """The check's tests of every folder (analysed afresh) and their curves."""
    frames, curves = [], {}
    for folder in folders:
        if not (folder / runfolder.CASE_FILE).is_file():
            print(f"(skipped {folder}: not built yet)")
            continue
        engine = study.load_run_folder(folder).model.engine.name
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            result = analysis.analyze_run(folder)
        results = result.results.copy()
        results = results[results["seed"].isin(seeds) & results["sigma_kpa"].round(6).isin(loads)
                          & results["law"].isin(LAWS)]
        results["engine"] = engine
        results["run"] = folder.name
        frames.append(results)
        curves.update({(folder.name, t): result.curves[t] for t in results["test_id"]
                       if t in result.curves})
    every = pd.concat(frames, ignore_index=True)
    every["series"] = [series_name(law, engine) for law, engine in zip(every["law"], every["engine"])]
    if every.duplicated(["series", "seed", "sigma_kpa"]).any():
        raise SystemExit("two folders hold the same test of one series: name each once")
    return every, curves


def agitation(results: pd.DataFrame, folders: dict[str, Path], stretch: tuple[float, float]) -> pd.DataFrame:
    """Mean kinetic energy (µJ) and the standard deviation of τ (kPa) of each test over the
    same stretch of shear displacement (from its shear.csv; NaN if it did not reach it)."""
    low, high = stretch
    ke, tau_sd = [], []
    for _, test in results.iterrows():
        test_dir = runfolder.test_folder(folders[test["run"]], test["test_id"])
        series = readers.read_series(runfolder.series_path(test_dir, "shear")).frame
        disp_mm = (series["disp_m"] - series["disp_m"].iloc[0]).abs() * 1e3
        part = series[(disp_mm >= low) & (disp_mm <= high)]
        reached = len(part) > 0 and disp_mm.max() >= high
        ke.append(part["ke_j"].mean() * 1e6 if reached else float("nan"))
        tau_sd.append(part["tau_pa"].std() / 1e3 if reached else float("nan"))
    return results.assign(ke_mean_uj=ke, tau_sd_kpa=tau_sd)


def tau_figure(results: pd.DataFrame, curves: dict, partial: str = "") -> plt.Figure:
    seeds = sorted(results["seed"].unique())
    loads = sorted(results["sigma_kpa"].unique())
    figure, axes = plt.subplots(len(seeds), len(loads), figsize=(5.5 * len(loads), 3.6 * len(seeds)),
                                squeeze=False)
    for row, seed in enumerate(seeds):
        for col, sigma in enumerate(loads):
            ax = axes[row][col]
            part = results[(results["seed"] == seed) & (results["sigma_kpa"] == sigma)]
            for _, test in part.sort_values("series").iterrows():
                colour, style = STYLE[(test["law"], test["engine"])]
                curve = curves[(test["run"], test["test_id"])]
                state = test["strength_state"]
                label = test["series"] + ("" if state == strength.CRITICAL_STATE else f" ({state})")
                ax.plot(curve["disp_mm"], curve["tau_smooth_kpa"], style, color=colour, lw=0.9,
                        label=label)
                if math.isfinite(test["tau_cv_kpa"]):
                    ax.plot([test["cv_start_mm"], test["cv_end_mm"]], [test["tau_cv_kpa"]] * 2,
                            color=colour, lw=4, alpha=0.4, solid_capstyle="butt")
            ax.set_title(f"specimen {seed}, σ = {sigma:g} kPa", fontsize=9)
            ax.set_xlabel("shear displacement [mm]")
            ax.set_ylabel("τ [kPa]")
            ax.legend(fontsize=6, loc="lower right")
    figure.suptitle(partial + "The same packed specimens on LAMMPS and LIGGGHTS: τ (moving "
                    "median 0.25 mm) to the stop rule; bars: critical-state window at τ_cv", fontsize=9)
    figure.tight_layout()
    return figure


#: two τ curves of one specimen "track" each other until they first differ by more than
#: this share of σ (moving medians: 0.1 σ is about a third of the critical-state τ)
TRACKING_SHARE = 0.1


def tracking_mm(curve, ref_curve, sigma_kpa: float) -> float:
    """The shear displacement up to which two smoothed τ curves of the same specimen stay
    within TRACKING_SHARE σ of each other (the end of the shorter one if they never part)."""
    end = min(curve["disp_mm"].max(), ref_curve["disp_mm"].max())
    grid = ref_curve["disp_mm"].to_numpy(float)
    grid = grid[grid <= end]
    apart = np.abs(np.interp(grid, curve["disp_mm"], curve["tau_smooth_kpa"])
                   - np.interp(grid, ref_curve["disp_mm"], ref_curve["tau_smooth_kpa"]))
    parted = np.nonzero(apart > TRACKING_SHARE * sigma_kpa)[0]
    return float(grid[parted[0]]) if len(parted) else float(end)


def pairs(results: pd.DataFrame, curves: dict) -> pd.DataFrame:
    """Each series against its LAMMPS reference on the same specimen and load."""
    keyed = results.set_index(["law", "engine", "seed", "sigma_kpa"])
    rows = []
    for (law, engine), (ref_law, ref_engine) in REFERENCE.items():
        for (l, e, seed, sigma), test in keyed.iterrows():
            if (l, e) != (law, engine) or (ref_law, ref_engine, seed, sigma) not in keyed.index:
                continue
            ref = keyed.loc[(ref_law, ref_engine, seed, sigma)]
            both = {strength.CRITICAL_STATE} == {test["strength_state"], ref["strength_state"]}
            difference = test["tau_cv_kpa"] - ref["tau_cv_kpa"]
            error = math.hypot(test["tau_cv_se_kpa"], ref["tau_cv_se_kpa"])
            rows.append({
                "series": series_name(law, engine), "reference": series_name(ref_law, ref_engine),
                "seed": seed, "sigma_kpa": sigma, "both_critical_state": both,
                "tau_cv_kpa": test["tau_cv_kpa"], "tau_cv_ref_kpa": ref["tau_cv_kpa"],
                "d_tau_cv_kpa": difference, "d_tau_cv_se_kpa": error,
                "z": difference / error if error > 0 else float("nan"),
                "d_area_fraction_compacted": test["area_fraction_compacted"] - ref["area_fraction_compacted"],
                "d_coordination_compacted": test["coordination_compacted"] - ref["coordination_compacted"],
                "ke_ratio": test["ke_mean_uj"] / ref["ke_mean_uj"],
                "tau_sd_ratio": test["tau_sd_kpa"] / ref["tau_sd_kpa"],
                "tracking_mm": tracking_mm(curves[(test["run"], test["test_id"])],
                                           curves[(ref["run"], ref["test_id"])], sigma),
            })
    return pd.DataFrame(rows)


def pair_summary(paired: pd.DataFrame) -> pd.DataFrame:
    """Each series against its reference over all its paired tests (flagged ones
    included): the mean difference of τ_cv with its t interval and the paired t-test's p
    (shearbox.reduction.statistics.paired_difference), the mean relative difference, and how many
    of the tests lie above the reference. Tests of one specimen are not independent
    repeats of the engine's effect, so p is a guide, not a verdict."""
    rows = []
    for (series, reference), part in paired.groupby(["series", "reference"], sort=True):
        part = part[np.isfinite(part["tau_cv_kpa"]) & np.isfinite(part["tau_cv_ref_kpa"])]
        if part.empty:
            continue
        found = statistics.paired_difference(part["tau_cv_kpa"], part["tau_cv_ref_kpa"])
        relative = 100 * (part["tau_cv_kpa"] / part["tau_cv_ref_kpa"] - 1)
        rows.append({"series": series, "reference": reference, "n_tests": found.n,
                     "n_above": int((part["d_tau_cv_kpa"] > 0).sum()),
                     "d_tau_cv_mean_kpa": found.mean, "d_low_kpa": found.low,
                     "d_high_kpa": found.high, "p": found.p,
                     "d_relative_mean_pct": float(relative.mean())})
    return pd.DataFrame(rows)


def phis(every: pd.DataFrame, loads: set[float]) -> pd.DataFrame:
    """φ_cv and φ_f per series and specimen on the check's loads, under either admission."""
    return pd.concat([specimen_phis(every, admit, loads)[0]
                      for admit in ("critical_state", "finished")], ignore_index=True)


#: cells that one decimal would erase (the engines' compacted states differ in the third)
DIGITS = {"area_fraction_compacted": 4, "d_area_fraction_compacted": 4,
          "coordination_compacted": 2, "coordination_end": 2, "d_coordination_compacted": 2,
          "sliding_fraction_end": 3, "dh_final_mm": 2, "z": 2, "ke_ratio": 2, "tau_sd_ratio": 2,
          "p": 3}


def markdown(frame: pd.DataFrame) -> str:
    cells = pd.DataFrame({column: [report.format_value(v, DIGITS.get(column, 1))
                                   for v in frame[column]] for column in frame.columns})
    return report.markdown_table(cells)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("folders", nargs="+", type=Path)
    parser.add_argument("--seeds", nargs="+", type=int, default=[1, 2])
    parser.add_argument("--loads", nargs="+", type=float, default=[200.0, 400.0], help="kPa")
    parser.add_argument("--stretch-mm", nargs=2, type=float, default=[3.0, 6.5],
                        help="the stretch of shear the agitation is measured over")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args(argv)
    loads = {round(s, 6) for s in args.loads}
    every, curves = load(args.folders, set(args.seeds), loads)
    results = agitation(sheared_only(every), {f.name: f for f in args.folders}, tuple(args.stretch_mm))
    args.output.mkdir(parents=True, exist_ok=True)
    finished = results["complete"].fillna(False).astype(bool)
    partial = (f"PARTIAL ({int(finished.sum())} of {len(every)} tests finished). "
               if finished.sum() < len(every) else "")
    figure = tau_figure(results, curves, partial)
    report.save_png(figure, args.output / "tau_displacement.png", dpi=130)
    plt.close(figure)
    columns = ["series", "seed", "sigma_kpa", "strength_state", "disp_reached_mm", "tau_f_kpa",
               "distinct_peak", "tau_cv_kpa", "tau_cv_se_kpa", "cv_start_mm", "cv_end_mm",
               "area_fraction_compacted", "coordination_compacted", "coordination_end",
               "sliding_fraction_end", "dh_final_mm", "ke_mean_uj", "tau_sd_kpa"]
    tests = results[columns].sort_values(["seed", "sigma_kpa", "series"])
    tests.to_csv(args.output / "tests.csv", index=False)
    paired = pairs(results, curves)
    paired.to_csv(args.output / "pairs.csv", index=False)
    phi = phis(every, loads)
    phi.to_csv(args.output / "phi.csv", index=False)
    unfinished = sorted(set(every["test_id"] + " [" + every["run"] + "]")
                        - set(results.loc[finished, "test_id"] + " [" + results.loc[finished, "run"] + "]"))
    out = [f"# The cross-engine check: tables{' (PARTIAL)' if partial else ''}", "",
           "Written by `python bench/engines_page.py " + " ".join(str(f) for f in args.folders)
           + f" -o {args.output}` (docs/engines.md).", "",
           f"## Tests ({int(finished.sum())} of {len(every)} finished; not yet: "
           f"{', '.join(unfinished) or 'none'})", "", markdown(tests), "",
           "## Against the LAMMPS reference (same specimen and load)", "",
           markdown(paired) if len(paired) else "(no pair yet)", "",
           "Over each series' paired tests (flagged included; 95 % t interval of the mean "
           "difference, paired t-test):", "",
           markdown(pair_summary(paired)) if len(paired) else "(no pair yet)", "",
           "## φ per specimen, through the origin on the check's loads", "",
           markdown(phi) if len(phi) else "(none yet)", ""]
    for (series, admit), part in phi.groupby(["series", "admit"]):
        out.append(f"- {series} ({admit}): φ_cv {part['phi_cv_deg'].mean():.2f}° over "
                   f"{len(part)} specimen(s)")
    text = "\n".join(out) + "\n"
    (args.output / "tables.md").write_text(text)
    print(text)
    print(f"wrote {args.output}/tau_displacement.png, tables.md, tests.csv, pairs.csv, phi.csv")
    return 0
