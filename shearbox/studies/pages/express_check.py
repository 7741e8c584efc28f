"""The check of the express protocol's combination (docs/speed_accuracy.md, "The check of
the combination"): the combination and the protocol, sheared on the same fresh specimens,
read as the levers are read (shearbox.studies.pages.levers: the same window, stop rule,
counting and verdict), with the one difference that the number of specimens was fixed
before the runs. The verdict is read only when every planned specimen is in; before that
the page is labelled partial and gives the running figures without a verdict.

Writes per specimen φ_cv under both settings (default rule and flagged included), the
paired Δφ_cv with its 90 % interval (the equivalence test's) and 95 % interval, and each
setting's cost a test.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from shearbox import paths
from shearbox.model.case import load_case, specimen_test_id
from shearbox.output.report import markdown_table
from shearbox.reduction import statistics
from shearbox.storage import runfolder
from shearbox.studies import sweep
from shearbox.studies.pages import levers

#: the two readings of every figure: the default rule's counted tests, and every test
READINGS = (("default rule", False, ""), ("flagged included", True, "_all"))


def the_pair(sweep_file: Path, planned: list[str]) -> tuple[str, str]:
    """The combination and its reference among the sweep's settings (exactly one pair)."""
    pairs = [(name, ref) for name, ref in levers.REFERENCE_OF_COMBINATION.items()
             if name in planned and ref in planned]
    if len(pairs) != 1:
        raise ValueError(f"{sweep_file}: a check needs one combination and its reference "
                         f"({', '.join(f'{n} against {r}' for n, r in levers.REFERENCE_OF_COMBINATION.items())}); "
                         f"its settings are {', '.join(planned)}")
    return pairs[0]


#: per test, the stability diagnostics the page keeps beside the levers' columns
STABILITY_COLUMNS = ["stable", "max_overlap_share"]


def with_stability(run_dir: Path, sweep_file: Path, setting: str,
                   tests: pd.DataFrame) -> pd.DataFrame:
    """The test rows with each test's stability (its diagnostics.json: stable, the largest
    overlap as a share of the smaller diameter), found in the setting's variant folders;
    rows read back from a saved table keep theirs."""
    if all(c in tests for c in STABILITY_COLUMNS) or not len(tests):
        return tests
    variants = levers.settings_of(sweep.load_sweep(sweep_file).variants).get(setting, [])
    found = []
    for _, row in tests.iterrows():
        test = specimen_test_id(row["specimen"], row["law"], row["sigma_kpa"] * 1e3)
        diagnosis = next((d for d in (runfolder.read_diagnostics(
            runfolder.test_folder(Path(run_dir) / v.name, test)) for v in variants)
            if d is not None), None)
        found.append({"stable": bool(diagnosis.stable) if diagnosis else False,
                      "max_overlap_share": diagnosis.max_overlap_share if diagnosis else math.nan})
    return pd.concat([tests.reset_index(drop=True), pd.DataFrame(found)], axis=1)


def specimen_table(combination: pd.DataFrame, reference: pd.DataFrame) -> pd.DataFrame:
    """One row per specimen sheared at both loads under both settings: φ_cv of each (the
    counted tests' and every test's) and their difference."""
    rows = []
    for label, flagged, suffix in READINGS:
        own, ref = (levers.specimen_phis(combination, flagged),
                    levers.specimen_phis(reference, flagged))
        rows.append(pd.DataFrame({f"phi_cv_combination_deg{suffix}": own,
                                  f"phi_cv_protocol_deg{suffix}": ref}))
    table = pd.concat(rows, axis=1)
    table = table[table["phi_cv_combination_deg_all"].notna()
                  & table["phi_cv_protocol_deg_all"].notna()]
    for _, _, suffix in READINGS:
        table[f"delta_phi_cv_deg{suffix}"] = (table[f"phi_cv_combination_deg{suffix}"]
                                              - table[f"phi_cv_protocol_deg{suffix}"])
    table.index.name = "specimen"
    return table.reset_index().sort_values("specimen", key=lambda s: s.map(_seed))


def _seed(specimen: str) -> int:
    """n1500-s12 -> 12, so that specimens sort by seed."""
    return int(specimen.rsplit("-s", 1)[-1]) if "-s" in specimen else 0


def figures(table: pd.DataFrame, planned: int) -> pd.DataFrame:
    """Per reading: the paired specimens, mean Δφ_cv, its 90 % and 95 % intervals, the
    paired SD and the verdict, the last only when all ``planned`` specimens are in."""
    complete = len(table) >= planned
    rows = []
    for label, _, suffix in READINGS:
        # paired_difference drops the specimens a reading has no difference for (NaN)
        d = table[f"delta_phi_cv_deg{suffix}"].to_numpy(float)
        zeros = [0.0] * len(d)
        wide = statistics.paired_difference(d, zeros)
        narrow = statistics.paired_difference(d, zeros, level=levers.EQUIVALENCE_LEVEL)
        verdict = (statistics.verdict(wide, statistics.MARGIN_PROTOCOL_DEG)
                   if complete and wide.n >= 2 else
                   "no verdict: fewer than two pairs" if complete else
                   f"partial: no verdict before {planned} specimens")
        rows.append({"reading": label, "n_specimens": wide.n,
                     "delta_phi_cv_deg": wide.mean,
                     "ci90_low_deg": narrow.low, "ci90_high_deg": narrow.high,
                     "ci_low_deg": wide.low, "ci_high_deg": wide.high,
                     "sd_paired_deg": wide.sd, "verdict": verdict,
                     **check_size(wide.mean, wide.sd)})
    return pd.DataFrame(rows)


#: the power a planned check of equivalence is sized for
CHECK_POWER = 0.8


def check_size(mean: float, sd: float) -> dict[str, float]:
    """The specimens a paired check at this SD needs for its TOST to show the difference
    inside the protocol's margin with CHECK_POWER, if the true difference were zero and
    if it were ``mean``; NaN where none would (a mean at or beyond the margin, or no SD)."""
    def size(true_difference: float) -> float:
        if not (math.isfinite(sd) and math.isfinite(true_difference)):
            return math.nan
        n = statistics.tost_specimens(true_difference, sd, statistics.MARGIN_PROTOCOL_DEG,
                                      power=CHECK_POWER)
        return math.nan if n is None else float(n)
    return {"specimens_for_check_if_zero": size(0.0), "specimens_for_check_if_mean": size(mean)}


#: the study whose loads the check's two-load φ_cv is set against
STUDY_CASE = paths.REPO_DIR / "cases" / "maru2019_cs.toml"


def study_loads_kpa(case_file: Path = STUDY_CASE) -> list[float]:
    return [sigma / 1e3 for sigma in load_case(case_file).model.study.normal_stresses_pa]


#: the settings of the per-specimen table, by the name its columns carry
SIDES = ("combination", "protocol")


def spread(table: pd.DataFrame) -> pd.DataFrame:
    """Per reading: each setting's SD of φ_cv across specimens (its 95 % interval from the
    chi-squared law of a normal sample's variance) and the specimens a mean to
    ±MARGIN_PROTOCOL_DEG (95 %) needs at that SD; then the two settings' correlation across
    specimens (Pearson, 95 % interval by Fisher's z) with the paired SD it implies against
    the SD of the difference of two unpaired specimens. This says what pairing on one
    packed specimen buys: with r near zero, a paired check needs as many specimens as an
    unpaired one, and the wandering is the shear's own, not the pour's."""
    rows = []
    for label, _, suffix in READINGS:
        both = table[[f"phi_cv_{side}_deg{suffix}" for side in SIDES]].dropna()
        row = {"reading": label, "n_paired": len(both)}
        for side in SIDES:
            x = table[f"phi_cv_{side}_deg{suffix}"].dropna().to_numpy(float)
            n = len(x)
            sd = float(x.std(ddof=1)) if n >= 2 else math.nan
            low, high = statistics.sd_interval(sd ** 2 * (n - 1), n - 1)
            row.update({f"n_{side}": n, f"sd_{side}_deg": sd,
                        f"sd_{side}_low_deg": low, f"sd_{side}_high_deg": high,
                        f"specimens_for_margin_{side}": (
                            statistics.specimens_for(sd, statistics.MARGIN_PROTOCOL_DEG)
                            if n >= 2 else math.nan)})
        r = low = high = math.nan
        if len(both) >= 3:
            a, b = (both[f"phi_cv_{side}_deg{suffix}"].to_numpy(float) for side in SIDES)
            r = float(np.corrcoef(a, b)[0, 1])
        if len(both) >= 4 and abs(r) < 1:
            half = stats.norm.ppf(0.975) / math.sqrt(len(both) - 3)
            low, high = math.tanh(math.atanh(r) - half), math.tanh(math.atanh(r) + half)
        row.update({"correlation": r, "correlation_low": low, "correlation_high": high,
                    "sd_unpaired_deg": math.hypot(row["sd_combination_deg"],
                                                  row["sd_protocol_deg"])})
        rows.append(row)
    return pd.DataFrame(rows)


def page(run_dir: Path, sweep_file: Path, command: str
         ) -> tuple[pd.DataFrame, pd.DataFrame, pd.DataFrame, str, pd.DataFrame]:
    """The per-specimen table, the figures, the spread across specimens, the Markdown page
    and the per-test table (``tests.csv``, from which the page is made again without the
    run folders)."""
    settings, planned = levers.collect(Path(run_dir), Path(sweep_file))
    combination, reference = the_pair(sweep_file, planned)
    n_planned = levers.planned_specimens(Path(sweep_file), [combination])[combination]
    empty = pd.DataFrame(columns=levers.TEST_COLUMNS)
    own = with_stability(run_dir, sweep_file, combination,
                         settings.get(combination, ("", empty))[1])
    ref = with_stability(run_dir, sweep_file, reference, settings.get(reference, ("", empty))[1])
    table = specimen_table(own, ref)
    found = figures(table, n_planned)
    text = f"`{command}`\n\n"
    if len(table) < n_planned:
        text += (f"**Partial**: {len(table)} of the {n_planned} planned specimens are sheared "
                 "at both loads under both settings. The verdict is read once, when all are "
                 "in; the figures below are running figures, not the check's result.\n\n")
    text += (f"The combination `{combination}` against the protocol's own shears "
             f"`{reference}`, paired on each specimen: φ_cv through the origin of the 100 and "
             f"400 kPa τ_cv over {levers.WINDOW_MM[0]:g}–{levers.WINDOW_MM[1]:g} mm; a "
             "specimen counts under the default rule when both loads count under both "
             "settings; *the same* when the 90 % paired interval lies inside "
             f"±{statistics.MARGIN_PROTOCOL_DEG:g}°.\n\n")
    shown = found.assign(**{
        "Δφ_cv (°)": [f"{x:+.2f}" if math.isfinite(x) else "–" for x in found["delta_phi_cv_deg"]],
        "90 % interval (°)": [_interval(a, b) for a, b in zip(found["ci90_low_deg"], found["ci90_high_deg"])],
        "95 % interval (°)": [_interval(a, b) for a, b in zip(found["ci_low_deg"], found["ci_high_deg"])],
        "paired SD (°)": [f"{x:.2f}" if math.isfinite(x) else "–" for x in found["sd_paired_deg"]]})
    text += markdown_table(shown[["reading", "n_specimens", "Δφ_cv (°)", "90 % interval (°)",
                                  "95 % interval (°)", "paired SD (°)", "verdict"]]
                           .rename(columns={"n_specimens": "specimens"})) + "\n"
    sizes = "; ".join(
        f"{r['reading']}: {_count(r['specimens_for_check_if_zero'])} if the true difference "
        f"were zero, {_count(r['specimens_for_check_if_mean'])} if it were the measured "
        f"{r['delta_phi_cv_deg']:+.2f}°" for _, r in found.iterrows()
        if math.isfinite(r["sd_paired_deg"]))
    if sizes:
        text += (f"\nWhat a check would need: the specimens at which a paired TOST "
                 f"at the paired SD above shows the difference inside "
                 f"±{statistics.MARGIN_PROTOCOL_DEG:g}° with a chance of {CHECK_POWER:g} "
                 f"(statistics.tost_power): {sizes}.\n")
    cost_rows = []
    for name, tests in ((combination, own), (reference, ref)):
        counted = int(tests["counts"].astype(bool).sum()) if len(tests) else 0
        cost_rows.append({"setting": name, "tests": len(tests), "tests counted": counted,
                          "stable": (f"{int(tests['stable'].astype(bool).sum())} of {len(tests)}"
                                     if len(tests) else "–"),
                          "largest overlap (% of d)": (f"{100 * tests['max_overlap_share'].max():.2f}"
                                                       if len(tests) else "–"),
                          "core s a test": f"{tests['core_s'].mean():.0f}" if len(tests) else "–",
                          "atom-steps a test": (f"{tests['atom_steps'].mean():.3g}"
                                                if len(tests) else "–")})
    text += "\n" + markdown_table(pd.DataFrame(cost_rows)) + "\n"
    spreads = spread(table)
    if len(table):
        text += ("\nWhat pairing buys: each setting's SD of φ_cv across its own specimens "
                 "(95 % interval), the specimens a mean to "
                 f"±{statistics.MARGIN_PROTOCOL_DEG:g}° (95 %) needs at that SD, and the two "
                 "settings' correlation across the paired specimens (95 % interval, "
                 "Fisher's z). Near zero, pairing does not narrow the difference: the paired "
                 "SD is then that of two unpaired specimens, √(SD₁² + SD₂²).\n\n")
        text += markdown_table(pd.DataFrame({
            "reading": spreads["reading"],
            **{f"SD, {side} (°)": [_sd(n, sd, a, b) for n, sd, a, b in zip(
                spreads[f"n_{side}"], spreads[f"sd_{side}_deg"],
                spreads[f"sd_{side}_low_deg"], spreads[f"sd_{side}_high_deg"])]
               for side in SIDES},
            **{f"specimens for ±{statistics.MARGIN_PROTOCOL_DEG:g}°, {side}":
               [f"{x:.0f}" if math.isfinite(x) else "–"
                for x in spreads[f"specimens_for_margin_{side}"]] for side in SIDES},
            "correlation": [f"{r:+.2f} [{a:+.2f}, {b:+.2f}]" if math.isfinite(a)
                            else f"{r:+.2f}" if math.isfinite(r) else "–"
                            for r, a, b in zip(spreads["correlation"],
                                               spreads["correlation_low"],
                                               spreads["correlation_high"])],
            "unpaired SD (°)": [f"{x:.2f}" if math.isfinite(x) else "–"
                                for x in spreads["sd_unpaired_deg"]],
            "paired SD (°)": [f"{x:.2f}" if math.isfinite(x) else "–"
                              for x in found["sd_paired_deg"]]})) + "\n"
        loads = study_loads_kpa()
        two, study = (statistics.proportional_noise_factor(levers.LOADS_KPA),
                      statistics.proportional_noise_factor(loads))
        by = spreads.set_index("reading")
        readings = "; ".join(
            f"{by.at[label, 'sd_protocol_deg']:.2f}° {label} "
            f"({by.at[label, 'n_protocol']} specimens) stands for "
            f"{by.at[label, 'sd_protocol_deg'] / (two / study):.2f}°"
            for label, _, _ in READINGS if math.isfinite(by.at[label, "sd_protocol_deg"]))
        text += ("\nIf every τ_cv wanders independently by the same share of itself, a φ "
                 f"through the origin of {' and '.join(f'{x:g}' for x in levers.LOADS_KPA)} kPa "
                 f"wanders {two / study:.2f} times as far as one through the study's "
                 f"{', '.join(f'{x:g}' for x in loads)} kPa (√(Σσ⁴)/Σσ²: {two:.3f} against "
                 f"{study:.3f}). The protocol's SD across specimens here then stands for a "
                 f"smaller one over the study's loads: {readings}.\n")
    if len(table):
        per = pd.DataFrame({"specimen": table["specimen"]})
        for label, _, suffix in READINGS:
            for column, name in ((f"phi_cv_combination_deg{suffix}", "combination"),
                                 (f"phi_cv_protocol_deg{suffix}", "protocol"),
                                 (f"delta_phi_cv_deg{suffix}", "Δ")):
                per[f"{name}, {label}"] = [f"{x:+.2f}" if name == "Δ" and math.isfinite(x)
                                           else f"{x:.2f}" if math.isfinite(x) else "–"
                                           for x in table[column]]
        text += ("\nPer specimen (φ_cv in degrees; – under the default rule where a test of "
                 "the pair is flagged):\n\n" + markdown_table(per) + "\n")
    frames = [t for t in (own, ref) if len(t)]
    columns = levers.TEST_COLUMNS + STABILITY_COLUMNS
    tests = (pd.concat(frames, ignore_index=True)[columns] if frames
             else pd.DataFrame(columns=columns))
    return table, found, spreads, text, tests


def _count(n: float) -> str:
    return f"{n:.0f}" if math.isfinite(n) else "none"


def _sd(n: int, sd: float, low: float, high: float) -> str:
    return f"{sd:.2f} [{low:.2f}, {high:.2f}] ({n})" if math.isfinite(sd) else "–"


def _interval(low: float, high: float) -> str:
    return f"[{low:+.2f}, {high:+.2f}]" if math.isfinite(low) and math.isfinite(high) else "–"
