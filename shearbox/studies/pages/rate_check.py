"""The rate law's extrapolation checked by a direct run (docs/speed_accuracy.md, "The
direct check at 1 mm/s, on soft grains"): on one setting sheared at several velocities on
the same specimens, the rate law fitted over the velocities the reference uses is
extrapolated from the protocol's 5 mm/s to 1 mm/s and set against 1 mm/s sheared.

Each reading is the levers' (shearbox.studies.pages.levers): phi_cv through the origin of a
specimen's 100 and 400 kPa tau_cv over the 7.5-15 mm window, under the study's default rule
and with the flagged tests included (the sensitivity line).

- *extrapolated*: statistics.rate_fits over FIT_VELOCITIES_MM_S (one intercept per
  specimen; g = V, sqrt V, ln V), its phi(5) - phi(1) and 95 % interval;
- *direct*: phi_cv at 5 mm/s minus phi_cv at 1 mm/s, paired on the specimens sheared at
  both (95 % interval, worded by statistics.verdict against the protocol's 0.5 degree, so
  "the same" is its 90 % interval inside the margin);
- *all velocities*: the rate law over every velocity sheared;
- *departure* (added after the partial reading of four specimens, before the other four
  were read, because the outcome's rule ignores the direct reading's own spread):
  statistics.rate_departure, phi measured at 1 mm/s minus the law's phi there, fitted
  with the law over the fitted velocities, with its 95 % interval; "resolved" when that
  excludes zero, "the same" when its 90 % interval lies inside the protocol's 0.5 degree;
- *slope change*: where the same rates were sheared at another stiffness (the levers'
  full-stiffness tests), whether the slope differs between the two
  (statistics.rate_slope_change, on the specimens both sheared at every fitted velocity).

The rule fixed before the runs: the extrapolation of a form g is *borne out* when the
direct reading lies inside its 95 % interval, and *contradicted* when it lies outside."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox.output import plots
from shearbox.output.report import markdown_table
from shearbox.reduction import statistics
from shearbox.studies.pages import levers

#: the velocities of the reference's rate law (the levers' box: 2.5, 5 and 15 mm/s)
FIT_VELOCITIES_MM_S = (2.5, 5.0, 15.0)
PROTOCOL_MM_S = levers.RATE_PROTOCOL_MM_S
CHECK_MM_S = levers.RATE_TARGET_MM_S
#: the levers' own settings at those velocities in the levers' box, at full stiffness (the
#: protocol's shears, from the calibration's longer box, are not among them)
FULL_STIFFNESS_SETTINGS = ("v15", "v5", "v2p5")
RULES = (("default rule", False), ("flagged included", True))
BORNE_OUT, CONTRADICTED, NO_READING = "borne out", "contradicted", "no reading"


def fitted(phis: pd.DataFrame, velocities: tuple[float, ...] | None) -> pd.DataFrame:
    """The rate law (levers.fit_rate_law) over the given velocities (every one where None)."""
    if velocities is not None:
        phis = phis[phis["velocity_mm_s"].isin(velocities)]
    return levers.fit_rate_law(phis)


def at_both(phis: pd.DataFrame) -> tuple[pd.Series, pd.Series]:
    """phi_cv per specimen at the protocol's velocity and at the checked one."""
    return tuple(phis[phis["velocity_mm_s"] == v].set_index("specimen")["phi_deg"]
                 for v in (PROTOCOL_MM_S, CHECK_MM_S))


def direct(phis: pd.DataFrame, level: float = 0.95) -> statistics.PairedDifference | None:
    """phi(5) - phi(1) paired on the specimens sheared at both; None where one is missing."""
    protocol, checked = at_both(phis)
    if protocol.empty or checked.empty:
        return None
    return levers.paired_on_common(protocol, checked, level=level)


def outcome(diff: statistics.PairedDifference | None, low: float, high: float) -> str:
    """The plan's rule: the direct mean inside the extrapolation's 95 % interval."""
    if diff is None or diff.n < 1 or not (math.isfinite(low) and math.isfinite(high)):
        return NO_READING
    return BORNE_OUT if low <= diff.mean <= high else CONTRADICTED


def _by_model(fits: pd.DataFrame) -> dict[str, pd.Series]:
    return {r["model"]: r for _, r in fits.iterrows()} if len(fits) else {}


def _field(found, key: str, empty=math.nan):
    """One figure of a fit row or a paired difference; ``empty`` where there is none."""
    if found is None:
        return empty
    return getattr(found, key) if isinstance(found, statistics.PairedDifference) else found[key]


def check_table(settings: dict[str, tuple[str, pd.DataFrame]]) -> pd.DataFrame:
    """One row per rule and form g: the extrapolated phi(5) - phi(1), the direct one, the
    outcome, and the fit over every velocity."""
    rows = []
    for label, flagged in RULES:
        phis = levers.velocity_phis(settings, flagged)
        diff, d90 = direct(phis), direct(phis, level=0.90)
        extrapolated = _by_model(fitted(phis, FIT_VELOCITIES_MM_S))
        every = _by_model(fitted(phis, None))
        departure = _by_model(statistics.rate_departure(
            phis[phis["velocity_mm_s"].isin((*FIT_VELOCITIES_MM_S, CHECK_MM_S))], CHECK_MM_S))
        for model in [m.name for m in statistics.RATE_MODELS]:
            fit, whole, apart = extrapolated.get(model), every.get(model), departure.get(model)
            low, high = float(_field(fit, "low")), float(_field(fit, "high"))
            rows.append({
                "tests": label, "model": model,
                "fit_specimens": int(_field(fit, "specimens", 0)),
                "fit_phis": int(_field(fit, "phis", 0)),
                "extrapolated_dphi_deg": float(_field(fit, "dphi")),
                "extrapolated_low_deg": low, "extrapolated_high_deg": high,
                "extrapolated_slope_p": float(_field(fit, "slope_p")),
                "direct_n": _field(diff, "n", 0),
                "direct_dphi_deg": _field(diff, "mean"),
                "direct_low_deg": _field(diff, "low"),
                "direct_high_deg": _field(diff, "high"),
                "direct_sd_deg": _field(diff, "sd"),
                "direct_low90_deg": _field(d90, "low"),
                "direct_high90_deg": _field(d90, "high"),
                "direct_verdict": (statistics.verdict(diff, statistics.MARGIN_PROTOCOL_DEG)
                                   if diff is not None and diff.n >= 2 else NO_READING),
                "outcome": outcome(diff, low, high),
                **{f"departure_{key}": float(_field(apart, column)) for key, column in
                   (("deg", "departure"), ("low_deg", "low"), ("high_deg", "high"),
                    ("low90_deg", "low90"), ("high90_deg", "high90"), ("p", "p"),
                    ("tost_p", "tost_p"))},
                "departure_verdict": _field(apart, "verdict", NO_READING),
                "all_velocities": " ".join(f"{v:g}" for v in sorted(phis["velocity_mm_s"].unique())),
                **{f"all_{key}": float(_field(whole, column)) for key, column in
                   (("dphi_deg", "dphi"), ("low_deg", "low"), ("high_deg", "high"),
                    ("slope_p", "slope_p"), ("lack_of_fit_p", "lack_of_fit_p"))},
            })
    return pd.DataFrame(rows)


def full_stiffness_settings(tests_csv: Path) -> dict[str, tuple[str, pd.DataFrame]]:
    """The levers' spring settings at the fitted velocities, from the levers' table of
    tests (bench/levers.py's tests.csv), as levers.collect gives settings."""
    table = pd.read_csv(tests_csv, dtype={"specimen": str})
    found = {}
    for name in FULL_STIFFNESS_SETTINGS:
        rows = table[table["setting"] == name].reset_index(drop=True)
        if len(rows):
            found[name] = ("base" if name == levers.BASE_SETTING else "shear velocity", rows)
    return found


#: this sweep's 15 mm/s is the levers' k x 0.03 itself: its tests on the levers' specimens
#: must come out as the levers' (every figure the page reads but the run times)
REPRODUCES = ("v15", "k0p03")
REPRODUCED_COLUMNS = ("tau_cv_kpa", "tau_cv_valid", "state", "counts", "stop_mm",
                      "tau_cv_study_kpa", "atom_steps", "atom_steps_to_stop")


def reproduction(settings: dict[str, tuple[str, pd.DataFrame]], tests_csv: Path) -> pd.DataFrame:
    """Per test that both tables hold: whether this sweep's REPRODUCES[0] gives the levers'
    REPRODUCES[1] row in every REPRODUCED_COLUMNS (NaN equal to NaN), and the columns that
    differ."""
    own_name, their_name = REPRODUCES
    if own_name not in settings:
        return pd.DataFrame(columns=["specimen", "sigma_kpa", "identical", "differs_in"])
    table = pd.read_csv(tests_csv, dtype={"specimen": str})
    theirs = table[table["setting"] == their_name]
    own = settings[own_name][1]
    both = own.merge(theirs, on=["specimen", "sigma_kpa"], suffixes=("", "_levers"))
    rows = []
    for _, r in both.iterrows():
        differs = [c for c in REPRODUCED_COLUMNS
                   if not (r[c] == r[f"{c}_levers"] or (pd.isna(r[c]) and pd.isna(r[f"{c}_levers"])))]
        rows.append({"specimen": r["specimen"], "sigma_kpa": r["sigma_kpa"],
                     "identical": not differs, "differs_in": " ".join(differs)})
    return pd.DataFrame(rows, columns=["specimen", "sigma_kpa", "identical", "differs_in"])


def reproduction_markdown(table: pd.DataFrame) -> str:
    own_name, their_name = REPRODUCES
    if table.empty:
        return f"The reproduction: no test of {own_name} is among the levers' {their_name} yet.\n"
    same = int(table["identical"].sum())
    lines = [f"The reproduction: {same} of {len(table)} tests of {own_name} on the levers' "
             f"specimens give the levers' {their_name} row in "
             + ", ".join(REPRODUCED_COLUMNS) + " (the run times aside)."]
    lines += [f"- `{r['specimen']}` at {r['sigma_kpa']:g} kPa differs in {r['differs_in']}"
              for _, r in table[~table["identical"]].iterrows()]
    return "\n".join(lines) + "\n"


def _at_every_fitted_velocity(phis: pd.DataFrame) -> pd.DataFrame:
    phis = phis[phis["velocity_mm_s"].isin(FIT_VELOCITIES_MM_S)]
    seen = phis.groupby("specimen")["velocity_mm_s"].transform("nunique")
    return phis[seen == len(FIT_VELOCITIES_MM_S)]


def slope_change_table(settings: dict[str, tuple[str, pd.DataFrame]],
                       full: dict[str, tuple[str, pd.DataFrame]]) -> pd.DataFrame:
    """Per rule and form g: this setting's rate slope minus the full stiffness's, fitted
    over both on the specimens both sheared at every fitted velocity."""
    frames = []
    for label, flagged in RULES:
        soft = _at_every_fitted_velocity(levers.velocity_phis(settings, flagged))
        stiff = _at_every_fitted_velocity(levers.velocity_phis(full, flagged))
        both = sorted(set(soft["specimen"]) & set(stiff["specimen"]))
        fits = statistics.rate_slope_change(stiff[stiff["specimen"].isin(both)],
                                            soft[soft["specimen"].isin(both)])
        if len(fits):
            frames.append(fits.assign(tests=label, specimen_ids=" ".join(both)))
    columns = ["tests", "model", "specimens", "phis", "slope", "slope_change", "low", "high",
               "p", "df", "specimen_ids"]
    return pd.concat(frames, ignore_index=True)[columns] if frames else pd.DataFrame(columns=columns)


def slope_change_markdown(table: pd.DataFrame) -> str:
    if table.empty:
        return ("The slope's change with the stiffness: no specimen sheared at every fitted "
                "velocity at both stiffnesses under either rule yet.\n")
    rows = [{"tests": r["tests"], "g(V)": r["model"], "specimens": r["specimens"],
             "full stiffness's slope b (° per unit of g)": f"{r['slope']:+.3g}",
             "k × 0.03's slope minus it, d [95 %]": f"{r['slope_change']:+.3g} [{r['low']:+.3g}, {r['high']:+.3g}]",
             "verdict": "resolved" if (r["low"] > 0 or r["high"] < 0) else "not resolved",
             "p": f"{r['p']:.2g}"} for _, r in table.iterrows()]
    return ("The slope's change with the stiffness (statistics.rate_slope_change: φ = one "
            "intercept per specimen and stiffness + b g(V) + d g(V) × soft, over "
            + " ".join(f"{v:g}" for v in FIT_VELOCITIES_MM_S) + " mm/s):\n\n"
            + markdown_table(pd.DataFrame(rows)) + "\n")


def _interval(value: float, low: float, high: float) -> str:
    if not math.isfinite(value):
        return "–"
    if not (math.isfinite(low) and math.isfinite(high)):
        return f"{value:+.2f} (no interval)"
    return f"{value:+.2f} [{low:+.2f}, {high:+.2f}]"


def markdown(table: pd.DataFrame, command: str, partial: list[str]) -> str:
    lines = [f"`{command}`", ""]
    if partial:
        lines += ["**Partial**: " + "; ".join(partial) + ".", ""]
    for label, _ in RULES:
        rows = table[table["tests"] == label]
        first = rows.iloc[0]
        head = ("Under the default rule (the headline)" if label == "default rule"
                else "Sensitivity, flagged tests included")
        lines += [f"**{head}.** The direct reading, φ({PROTOCOL_MM_S:g}) − φ({CHECK_MM_S:g}) "
                  f"paired on {first['direct_n']} specimen(s): "
                  + _interval(first["direct_dphi_deg"], first["direct_low_deg"],
                              first["direct_high_deg"])
                  + (f" (90 %: [{first['direct_low90_deg']:+.2f}, {first['direct_high90_deg']:+.2f}])"
                     if math.isfinite(first["direct_low90_deg"]) else "")
                  + (f", paired SD {first['direct_sd_deg']:.2f}°"
                     if math.isfinite(first["direct_sd_deg"]) else "")
                  + f", {first['direct_verdict']}.", ""]
        shown = pd.DataFrame([{
            "g(V)": r["model"],
            f"extrapolated over {' '.join(f'{v:g}' for v in FIT_VELOCITIES_MM_S)} mm/s (°) [95 %]":
                _interval(r["extrapolated_dphi_deg"], r["extrapolated_low_deg"],
                          r["extrapolated_high_deg"]),
            "specimens, φ values": f"{r['fit_specimens']}, {r['fit_phis']}",
            "outcome": r["outcome"],
            f"φ({CHECK_MM_S:g}) sheared minus the law's (°) [95 %; 90 %]":
                _interval(r["departure_deg"], r["departure_low_deg"], r["departure_high_deg"])
                + (f"; [{r['departure_low90_deg']:+.2f}, {r['departure_high90_deg']:+.2f}]"
                   if math.isfinite(r["departure_low90_deg"]) else ""),
            "departure": r["departure_verdict"],
            f"over every velocity ({r['all_velocities']} mm/s) (°) [95 %]":
                _interval(r["all_dphi_deg"], r["all_low_deg"], r["all_high_deg"]),
            "slope p": "–" if not math.isfinite(r["all_slope_p"]) else f"{r['all_slope_p']:.2g}",
            "lack of fit p": ("–" if not math.isfinite(r["all_lack_of_fit_p"])
                              else f"{r['all_lack_of_fit_p']:.2g}"),
        } for _, r in rows.iterrows()])
        lines += [markdown_table(shown), ""]
    lines += ["An extrapolation is *borne out* when the direct reading lies inside its 95 % "
              "interval and *contradicted* when it lies outside (the rule fixed before the "
              "runs); the direct reading is *resolved* only when its 95 % interval excludes "
              "zero, and 5 mm/s *the same* as 1 mm/s only when its 90 % interval lies inside "
              f"±{statistics.MARGIN_PROTOCOL_DEG:g}°. The departure (added after the "
              "partial reading of four specimens, before the rest were read, because the "
              "outcome's rule ignores the direct reading's own spread) is φ sheared at "
              f"{CHECK_MM_S:g} mm/s minus the law's φ there, from one fit of the law with a "
              f"free {CHECK_MM_S:g} mm/s level over "
              + " ".join(f"{v:g}" for v in (CHECK_MM_S, *FIT_VELOCITIES_MM_S))
              + " mm/s (statistics.rate_departure): *resolved* when its 95 % interval "
              "excludes zero (the extrapolation contradicted), *the same* when its 90 % "
              f"interval lies inside ±{statistics.MARGIN_PROTOCOL_DEG:g}° (the "
              "extrapolation holds to that margin).", ""]
    return "\n".join(lines)


def cost_table(settings: dict[str, tuple[str, pd.DataFrame]]) -> pd.DataFrame:
    """Per velocity: tests, mean core seconds and atom-steps a test (compaction and shear)."""
    rows = []
    for name, velocity in sorted(levers.spring_velocities(settings).items(), key=lambda kv: -kv[1]):
        tests = settings[name][1]
        rows.append({"setting": name, "velocity_mm_s": velocity, "tests": len(tests),
                     "core_s_per_test": float(tests["core_s"].mean()),
                     "atom_steps_per_test": float(tests["atom_steps"].mean())})
    return pd.DataFrame(rows, columns=["setting", "velocity_mm_s", "tests", "core_s_per_test",
                                       "atom_steps_per_test"])


def cost_markdown(settings: dict[str, tuple[str, pd.DataFrame]]) -> str:
    """The cost per velocity, and core s = a + b x atom-steps fitted over every test: what
    a test costs besides its steps (a), and a step of one atom (b). The tests ran two at a
    time on a machine that may be shared, so the figures are the runs' own."""
    table = cost_table(settings)
    if table.empty:
        return ""
    frames = [settings[name][1] for name in table["setting"]]
    every = pd.concat(frames, ignore_index=True)
    lines = ["The cost (two tests at a time on the machine, as run):", "",
             markdown_table(pd.DataFrame([{
                 "setting": r["setting"], "V (mm/s)": f"{r['velocity_mm_s']:g}",
                 "tests": r["tests"], "core s a test": f"{r['core_s_per_test']:.0f}",
                 "atom-steps a test": f"{r['atom_steps_per_test']:.3g}"}
                 for _, r in table.iterrows()])), ""]
    if every["atom_steps"].nunique() >= 2:
        slope, intercept = np.polyfit(every["atom_steps"].to_numpy(float),
                                      every["core_s"].to_numpy(float), 1)
        lines += [f"Fitted over its {len(every)} tests, core s = {intercept:.0f} + "
                  f"{slope * 1e9:.1f} ns x atom-steps; in all {every['core_s'].sum():.0f} core s "
                  f"({every['core_s'].sum() / 3600:.2f} core-hours).", ""]
    return "\n".join(lines)


def partial_notes(settings: dict[str, tuple[str, pd.DataFrame]], planned: dict[str, int]
                  ) -> list[str]:
    """What has not run yet: per planned setting, the specimens sheared at both loads
    against those planned."""
    notes = []
    for name, count in planned.items():
        tests = settings.get(name, ("", pd.DataFrame()))[1]
        done = len(levers.specimen_phis(tests, flagged_included=True)) if len(tests) else 0
        if done < count:
            notes.append(f"{name} has {done} of its {count} specimens sheared at both loads")
    return notes


def figure(settings: dict[str, tuple[str, pd.DataFrame]], path: Path,
           full: dict[str, tuple[str, pd.DataFrame]] | None = None,
           labels: tuple[str, str] = ("k × 0.03", "full stiffness")) -> Path:
    """phi_cv against V (log axis) for each stiffness: every specimen flagged included
    (open) and counted (filled), and the mean per velocity, flagged included, with its
    95 % interval (the means a little apart, so that their bars do not hide each other)."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), dpi=plots.DPI)
    ax = fig.add_subplot()
    groups = [(labels[0], settings, "C0", 1.0)]
    if full:
        groups.append((labels[1], full, "C1", 1.04))
    for label, found, colour, shift in groups:
        every = levers.velocity_phis(found, True)
        counted = levers.velocity_phis(found, False)
        ax.scatter(every["velocity_mm_s"], every["phi_deg"], facecolors="none",
                   edgecolors=colour, alpha=0.6, label=f"{label}: specimen, flagged included")
        ax.scatter(counted["velocity_mm_s"], counted["phi_deg"], color=colour, alpha=0.6,
                   label=f"{label}: specimen, counted")
        means = []
        for velocity, rows in every.groupby("velocity_mm_s"):
            interval = statistics.mean_interval(rows["phi_deg"].to_numpy(float))
            means.append((velocity, interval.mean, interval.low, interval.high))
        if means:
            v, m, lo, hi = map(np.array, zip(*means))
            ax.errorbar(v * shift, m, yerr=[m - np.where(np.isfinite(lo), lo, m),
                                            np.where(np.isfinite(hi), hi, m) - m],
                        fmt="s-", color=colour, capsize=3,
                        label=f"{label}: mean, flagged included [95 %]")
    ax.set_xscale("log")
    ax.set_xlabel("shear velocity V (mm/s)")
    ax.set_ylabel("φ_cv (°), through the origin of 100 and 400 kPa")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path)
    return path


def page(run_dir: Path, sweep_file: Path, command: str, full_stiffness: Path | None = None
         ) -> tuple[pd.DataFrame, pd.DataFrame, str, dict[str, tuple[str, pd.DataFrame]]]:
    """The check's table, the slope's change with the stiffness (empty without
    ``full_stiffness``, the levers' tests.csv), the text and the settings it read."""
    settings, planned = levers.collect(Path(run_dir), Path(sweep_file))
    table = check_table(settings)
    counts = levers.planned_specimens(Path(sweep_file), planned)
    text = markdown(table, command, partial_notes(settings, counts)) + "\n" + cost_markdown(settings)
    change = pd.DataFrame()
    if full_stiffness is not None:
        change = slope_change_table(settings, full_stiffness_settings(full_stiffness))
        text += "\n" + slope_change_markdown(change)
        text += "\n" + reproduction_markdown(reproduction(settings, full_stiffness))
    return table, change, text, settings
