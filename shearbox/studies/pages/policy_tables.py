"""Every headline figure of the study pages under the project's one statistics policy,
from the committed tables alone (no run folder is read).

    PYTHONPATH=. python bench/policy_tables.py > docs/results/maru2019_figures/policy_tables.md

The policy (shearbox.reduction.statistics, docs/analysis.md "Statistics across specimens"):

* a figure is the mean over specimens with its 95 % t-interval (statistics.mean_interval);
  the headline admits only tests in the critical state (``admit = "critical_state"``, the
  default rule); "flagged included" (``admit = "finished"``) is a labelled sensitivity line
  beside it, never the headline;
* a paired difference (the same specimens under two settings) is *resolved* when its 95 %
  interval excludes zero, *the same* only when the two one-sided tests against a margin
  stated in advance pass (statistics.MARGIN_SETTINGS_DEG between laws, engines or wall
  settings; statistics.MARGIN_PROTOCOL_DEG for a protocol against its reference), and
  *not resolved* otherwise (statistics.verdict);
* groups that are not the same specimens (two particle counts) are compared by Welch's
  test and called resolved or not resolved only.

Read: docs/results/<case>/results.csv (φ per specimen is statistics.specimen_phis on them,
checked against maru2019_figures/specimens.csv and sizes.csv), docs/results/velocity_cs/
(results_v15.csv and the compare tables' rate fits) and docs/results/engines/ (phi.csv,
pairs.csv). The paper's Tables 3-4 are shearbox.physics.paper.
"""

from __future__ import annotations

import argparse
import math
import sys
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import stats

from shearbox import paths
from shearbox.physics import paper
from shearbox.reduction import statistics

#: the repository the tables are read from: the one this package runs from
ROOT = paths.REPO_DIR
COMMAND = "PYTHONPATH=. python bench/policy_tables.py > docs/results/maru2019_figures/policy_tables.md"

RULES = (("critical_state", "headline (default rule: critical state at every load)"),
         ("finished", "sensitivity: flagged included (admit finished)"))
HEADLINE, SENSITIVITY = (rule for rule, _ in RULES)


@dataclass(frozen=True)
class Series:
    key: str
    label: str
    files: tuple[str, ...]
    law: str
    check: str | None = None       # its label in maru2019_figures/specimens.csv or sizes.csv


SERIES = (
    Series("spring", "spring, 1500 discs, rough walls, 5 mm/s (the study's protocol)",
           ("maru2019_cs/results.csv",), "spring", "spring [maru2019_cs]"),
    Series("smooth", "spring, 1500 discs, smooth side walls",
           ("maru2019_cs_smooth/results.csv",), "spring", "spring [maru2019_cs_smooth]"),
    Series("v15", "spring, 1500 discs, 15 mm/s",
           ("velocity_cs/results_v15.csv",), "spring"),
    Series("power15", "spring under power15, 1500 discs, the paper's step and 1 mm/s",
           ("maru2019_power15/results.csv",), "spring", "spring [maru2019_power15]"),
    Series("hertz", "Hertz/Mindlin, 1500 discs (Δt 2e-7 s)",
           ("maru2019_cs_hertz/results.csv", "maru2019_cs_hertz_s23/results.csv"),
           "hertz_mindlin", "hertz_mindlin"),
    Series("n2000", "spring, 2000 discs, the paper's box", ("maru2019_cs_n2000/results.csv",),
           "spring", "maru2019_cs_n2000"),
    Series("n3000", "spring, 3000 discs, box scaled by √2", ("maru2019_cs_n3000/results.csv",),
           "spring", "maru2019_cs_n3000"),
    Series("distance", "distance, 1500 discs, 5 mm/s", ("maru2019_cs/results.csv",), "distance"),
    Series("distance_power15", "distance under power15, the paper's step and 1 mm/s",
           ("maru2019_power15/results.csv",), "distance"),
    Series("distance_n2000", "distance, 2000 discs", ("maru2019_cs_n2000/results.csv",),
           "distance"),
)

ENGINE_SERIES = ("spring on lammps", "spring_builtin on lammps", "spring on liggghts",
                 "hertz_mindlin on lammps", "hertz_mindlin on liggghts")


# --------------------------------------------------------------------------- reading


def results_of(results_dir: Path, series: Series) -> pd.DataFrame:
    frames = [pd.read_csv(results_dir / name) for name in series.files]
    frame = pd.concat(frames, ignore_index=True)
    return frame[frame["law"] == series.law].reset_index(drop=True)


def specimen_values(results: pd.DataFrame, admit: str) -> pd.DataFrame:
    """φ_cv and φ_f per specimen (statistics.specimen_phis on τ_cv and on τ_f)."""
    cv, _ = statistics.specimen_phis(results, value="tau_cv_kpa", admit=admit)
    f, _ = statistics.specimen_phis(results, value="tau_f_kpa", admit=admit)
    out = cv.set_index("specimen")[["phi_deg"]].rename(columns={"phi_deg": "phi_cv"})
    return out.join(f.set_index("specimen")[["phi_deg"]].rename(columns={"phi_deg": "phi_f"}),
                    how="outer")


def check_against_committed(results_dir: Path, per: dict) -> list[str]:
    """φ per specimen recomputed from results.csv against the page script's tables."""
    figures = results_dir / "maru2019_figures"
    specimens = pd.read_csv(figures / "specimens.csv")
    sizes = pd.read_csv(figures / "sizes.csv")
    lines = []
    for series in SERIES:
        if series.check is None:
            continue
        for admit, _ in RULES:
            ours = per[series.key][admit]
            if series.check in set(specimens["series"]):
                theirs = specimens[(specimens["series"] == series.check)
                                   & (specimens["admit"] == admit)].set_index("specimen")
                columns = (("phi_cv", "phi_cv_deg"), ("phi_f", "phi_f_deg"))
            else:
                rows = sizes[(sizes["series"] == series.check) & (sizes["admit"] == admit)]
                theirs = rows.assign(specimen=[f"n{n}-s{s}" for n, s in
                                               zip(rows["n_particles"], rows["seed"])]
                                     ).set_index("specimen")
                columns = (("phi_cv", "phi_cv_deg"),)
            same = set(ours.index) == set(theirs.index) and all(
                np.allclose(ours.loc[sorted(theirs.index), a].to_numpy(float),
                            theirs.loc[sorted(theirs.index), b].to_numpy(float), atol=1e-6)
                for a, b in columns)
            if not same:
                raise SystemExit(f"{series.label} ({admit}): φ per specimen from results.csv "
                                 f"differs from the committed {series.check!r} rows")
        lines.append(series.check)
    return lines


# --------------------------------------------------------------------------- formatting


def num(x: float, digits: int = 2, sign: bool = False) -> str:
    if x is None or not math.isfinite(x):
        return "–"
    text = f"{x:+.{digits}f}" if sign else f"{x:.{digits}f}"
    return text.replace("-", "−")


def interval(low: float, high: float, digits: int = 2, sign: bool = False) -> str:
    if not (math.isfinite(low) and math.isfinite(high)):
        return "–"
    return f"{num(low, digits, sign)} to {num(high, digits, sign)}"


def pval(p: float) -> str:
    if p is None or not math.isfinite(p):
        return "–"
    return f"{p:.3f}" if p >= 0.001 else f"{p:.1e}"


def table(header: list[str], rows: list[list[str]]) -> list[str]:
    return (["| " + " | ".join(header) + " |", "| " + " | ".join("---" for _ in header) + " |"]
            + ["| " + " | ".join(row) + " |" for row in rows])


def specimen_list(values: pd.Series) -> str:
    values = values.dropna()
    return ", ".join(f"{s.split('-s')[-1]}: {v:.2f}" for s, v in values.items()) or "none"


# --------------------------------------------------------------------------- comparisons


def paired(a: pd.Series, b: pd.Series, margin: float) -> dict:
    """a − b over the specimens both have, judged by the policy."""
    common = sorted(set(a.dropna().index) & set(b.dropna().index))
    d = statistics.paired_difference(a[common].to_numpy(float), b[common].to_numpy(float))
    return {"d": d, "specimens": common, "tost": statistics.equivalence_p(d, margin),
            "verdict": statistics.verdict(d, margin), "margin": margin}


def paired_cells(result: dict) -> list[str]:
    d = result["d"]
    names = ", ".join(s.split("-s")[-1] for s in result["specimens"]) or "none"
    return [f"{d.n} ({names})", num(d.mean, sign=True), interval(d.low, d.high, sign=True),
            pval(d.p), f"±{result['margin']:g}°", pval(result["tost"]),
            f"**{result['verdict']}**"]


PAIRED_HEADER = ["comparison (a − b)", "rule", "pairs (specimens)", "mean Δφ (°)",
                 "95 % interval (°)", "paired t p", "margin", "TOST p", "verdict"]


def welch_cells(a: pd.Series, b: pd.Series) -> list[str]:
    a, b = a.dropna().to_numpy(float), b.dropna().to_numpy(float)
    if len(a) < 2 or len(b) < 2:
        return [f"{len(a)} against {len(b)}", "–", "–", "–", "**not resolved**"]
    _, p = statistics.welch(a, b)
    ci = stats.ttest_ind(a, b, equal_var=False).confidence_interval(0.95)
    word = "resolved" if (ci.low > 0 or ci.high < 0) else "not resolved"
    return [f"{len(a)} against {len(b)}", num(a.mean() - b.mean(), sign=True),
            interval(ci.low, ci.high, sign=True), pval(p), f"**{word}**"]


def against_constant(values: pd.Series, constant: float) -> list[str]:
    """Our specimens' mean against a printed figure (one-sample t), resolved or not."""
    x = values.dropna().to_numpy(float)
    d = statistics.paired_difference(x, np.full_like(x, constant))
    if d.n == 0:
        return ["–", "–", "–"]
    word = "resolved" if (math.isfinite(d.low) and (d.low > 0 or d.high < 0)) \
        else "not resolved"
    return [num(d.mean, sign=True), interval(d.low, d.high, sign=True), f"**{word}**"]


def rate_fit_cells(row: pd.Series, margin: float) -> list[str]:
    """Δφ (5 − 1 mm/s) from a committed rate fit, with TOST from its estimate, SE and df
    (the fit's interval is estimate ± t(df) SE)."""
    df = int(row["df"])
    se = (row["high"] - row["low"]) / (2 * stats.t.ppf(0.975, df))
    n = df + 1
    d = statistics.PairedDifference(n, float(row["dphi"]), se * math.sqrt(n), float(row["low"]),
                                    float(row["high"]), math.nan, 0.95)
    return [row["model"], str(int(row["specimens"])), num(d.mean, sign=True),
            interval(d.low, d.high, sign=True), f"±{margin:g}°",
            pval(statistics.equivalence_p(d, margin)), f"**{statistics.verdict(d, margin)}**"]


def not_admitted(results: pd.DataFrame, sigma: float, column: str) -> str:
    """The sheared tests at one load of a series that enters no φ: each specimen's value
    (or its state), marked as not admitted."""
    tests = results[(results["sigma_kpa"].astype(float) == sigma)
                    & results["strength_state"].ne("incomplete")]
    if len(tests) == 0:
        return "not run"
    cells = []
    for _, test in tests.sort_values("seed").iterrows():
        value = float(test[column]) if pd.notna(test[column]) else math.nan
        state = str(test["strength_state"]).replace("_", " ")
        shown = f"{value:.1f}, {state}" if math.isfinite(value) and state != \
            "no steady strength" else state
        cells.append(f"specimen {int(test['seed'])}: {shown}")
    return "not admitted (" + "; ".join(cells) + ")"


# --------------------------------------------------------------------------- the output


def build(root: Path = ROOT) -> str:
    results_dir = root / "docs" / "results"
    raw = {s.key: results_of(results_dir, s) for s in SERIES}
    per = {s.key: {admit: specimen_values(raw[s.key], admit) for admit, _ in RULES}
           for s in SERIES}
    checked = check_against_committed(results_dir, per)
    out = [f"Printed by `{COMMAND}`, from the committed tables only.", "",
           "> The tables it reads were made by shearbox 0.1.0 (docs/results/VERSIONS.md).",
           "",
           "The policy (docs/analysis.md, \"Statistics across specimens\"): headlines admit "
           "only tests in the critical state; \"flagged included\" is a sensitivity line. "
           "A difference is **resolved** when its 95 % interval excludes zero, **the same** "
           "only when TOST against the margin stated in advance passes "
           f"(±{statistics.MARGIN_SETTINGS_DEG:g}° between laws, engines or wall settings, "
           f"±{statistics.MARGIN_PROTOCOL_DEG:g}° for a protocol against its reference), "
           "otherwise **not resolved**. φ per specimen is eq. (10) through the origin on "
           "every load (statistics.specimen_phis on each folder's results.csv; it agrees "
           f"with the committed {', '.join(repr(c) for c in checked)} rows of "
           "maru2019_figures/specimens.csv and sizes.csv).", ""]

    # ---- per series
    out += ["## φ per series: mean over specimens and 95 % t-interval", ""]
    rows = []
    for s in SERIES:
        for admit, rule in RULES:
            v = per[s.key][admit]
            if raw[s.key]["strength_state"].eq("incomplete").all():
                rows.append([s.label, rule, "not run", "–", "–", "–", "–", "–"])
                continue
            cv = statistics.mean_interval(v["phi_cv"]) if len(v) else statistics.mean_interval([])
            f = statistics.mean_interval(v["phi_f"]) if len(v) else statistics.mean_interval([])
            if cv.n == 0:
                rows.append([s.label, rule, "0 (no φ)", "–", "–", "–", "–", "–"])
                continue
            rows.append([s.label, rule, str(cv.n), num(cv.mean), interval(cv.low, cv.high),
                         num(f.mean), interval(f.low, f.high),
                         "φ_cv " + specimen_list(v["phi_cv"])])
    out += table(["series", "rule", "specimens", "φ_cv (°)", "95 % interval (°)", "φ_f (°)",
                  "95 % interval (°)", "per specimen (φ_cv)"], rows)
    out += ["", "A dash: one specimen has no t-interval. The distance law's specimens have "
            "no steady strength at some load, so no φ (docs/results/maru2019.md).", ""]

    # ---- paired comparisons on the study's four loads
    out += ["## Paired comparisons (the same specimens, four loads)", ""]
    settings, protocol = statistics.MARGIN_SETTINGS_DEG, statistics.MARGIN_PROTOCOL_DEG
    comparisons = (
        ("Hertz/Mindlin − spring (φ_cv)", "hertz", "spring", "phi_cv", settings),
        ("Hertz/Mindlin − spring (φ_f)", "hertz", "spring", "phi_f", settings),
        ("smooth − rough side walls (φ_cv)", "smooth", "spring", "phi_cv", settings),
        ("smooth − rough side walls (φ_f)", "smooth", "spring", "phi_f", settings),
        ("power15 at the paper's protocol − linear at the study's (φ_cv)", "power15", "spring",
         "phi_cv", settings),
        ("15 mm/s − 5 mm/s (φ_cv)", "v15", "spring", "phi_cv", protocol),
        ("15 mm/s − 5 mm/s (φ_f)", "v15", "spring", "phi_f", protocol),
    )
    rows = []
    for label, a, b, column, margin in comparisons:
        for admit, rule in RULES:
            result = paired(per[a][admit][column], per[b][admit][column], margin)
            rows.append([label, rule] + paired_cells(result))
    out += table(PAIRED_HEADER, rows)
    out += ["", "Margins: two laws, two readings of a law and two wall settings against "
            f"±{settings:g}°; 15 mm/s is a protocol against the study's 5 mm/s, "
            f"±{protocol:g}°. A dash for the interval: one pair, no interval.", ""]

    # ---- velocity, per test
    out += ["### 15 against 5 mm/s per test", "",
            "τ_cv at 15 mm/s against 5 mm/s at the same specimen and load (the headline pairs "
            "only tests both in the critical state; no stated margin in kPa, so only resolved "
            "or not):", ""]
    fast = raw["v15"].assign(_rule_ok=lambda f: f["strength_state"].eq("critical_state")
                             & f["complete"].astype(bool))
    slow = raw["spring"].assign(_rule_ok=lambda f: f["strength_state"].eq("critical_state")
                                & f["complete"].astype(bool))
    both = fast.merge(slow, on=["seed", "sigma_kpa"], suffixes=("_15", "_5"))
    rows = []
    for admit, rule in RULES:
        g = both[both["_rule_ok_15"] & both["_rule_ok_5"]] if admit == HEADLINE else both
        g = g[np.isfinite(g["tau_cv_kpa_15"]) & np.isfinite(g["tau_cv_kpa_5"])]
        relative = 100 * (g["tau_cv_kpa_15"] / g["tau_cv_kpa_5"] - 1)
        d = statistics.paired_difference(relative, np.zeros(len(relative)))
        word = "resolved" if (math.isfinite(d.low) and (d.low > 0 or d.high < 0)) \
            else "not resolved"
        rows.append([rule, str(d.n), f"{int((relative < 0).sum())} of {d.n}",
                     num(d.mean, 1, sign=True), interval(d.low, d.high, 1, sign=True),
                     pval(d.p), f"**{word}**"])
    out += table(["rule", "tests", "lower at 15 mm/s", "mean Δτ_cv (%)", "95 % interval (%)",
                  "t p", "verdict"], rows)
    out += [""]

    # ---- velocity rate fits
    out += ["### 5 mm/s carried down to 1 mm/s (rate fits of the velocity pair)", "",
            "Δφ = φ_cv at 5 − φ_cv at 1 mm/s from `shearbox compare`'s committed rate fits "
            "(docs/results/velocity_cs/*/compare_rate_fits.csv); 5 mm/s is the protocol, "
            "1 mm/s its reference; TOST from each fit's estimate, SE and degrees of freedom.",
            ""]
    rows = []
    for admit, rule in RULES:
        fits = pd.read_csv(results_dir / "velocity_cs" / admit / "compare_rate_fits.csv")
        for _, row in fits.iterrows():
            if not math.isfinite(row["dphi"]):
                continue
            rows.append([rule] + rate_fit_cells(row, protocol))
    out += table(["rule", "g(V)", "specimens", "Δφ (°)", "95 % interval (°)", "margin",
                  "TOST p", "verdict"], rows)
    out += [""]

    # ---- engines
    out += ["## The two engines (specimens 1 and 2, 200 and 400 kPa)", "",
            "φ per specimen through the origin on the two loads, docs/results/engines/phi.csv.",
            ""]
    phi = pd.read_csv(results_dir / "engines" / "phi.csv")
    engine = {(name, admit): phi[(phi["series"] == name) & (phi["admit"] == admit)]
              .set_index("specimen") for name in ENGINE_SERIES for admit, _ in RULES}
    rows = []
    for name in ENGINE_SERIES:
        for admit, rule in RULES:
            v = engine[(name, admit)]
            cv = statistics.mean_interval(v["phi_cv_deg"])
            rows.append([name, rule, str(cv.n), num(cv.mean), interval(cv.low, cv.high),
                         specimen_list(v["phi_cv_deg"])])
    out += table(["series", "rule", "specimens", "φ_cv (°)", "95 % interval (°)",
                  "per specimen"], rows)
    out += [""]
    engine_pairs = (("spring: LIGGGHTS − LAMMPS custom", "spring on liggghts", "spring on lammps"),
                    ("spring: LAMMPS built-in − LAMMPS custom", "spring_builtin on lammps",
                     "spring on lammps"),
                    ("Hertz/Mindlin: LIGGGHTS − LAMMPS", "hertz_mindlin on liggghts",
                     "hertz_mindlin on lammps"),
                    ("on LIGGGHTS: Hertz/Mindlin − spring", "hertz_mindlin on liggghts",
                     "spring on liggghts"),
                    ("on LAMMPS: Hertz/Mindlin − spring (two loads)", "hertz_mindlin on lammps",
                     "spring on lammps"))
    rows = []
    for label, a, b in engine_pairs:
        for admit, rule in RULES:
            result = paired(engine[(a, admit)]["phi_cv_deg"], engine[(b, admit)]["phi_cv_deg"],
                            settings)
            rows.append([label + " (φ_cv)", rule] + paired_cells(result))
    out += table(PAIRED_HEADER, rows)
    out += ["", "Per test, τ_cv against the LAMMPS reference at the same specimen and load "
            "(docs/results/engines/pairs.csv; the headline pairs only tests both in the "
            "critical state; a per-test difference in kPa has no stated margin, so only "
            "resolved or not):", ""]
    pairs = pd.read_csv(results_dir / "engines" / "pairs.csv")
    rows = []
    for (name, reference), group in pairs.groupby(["series", "reference"], sort=False):
        for admit, rule in RULES:
            g = group[group["both_critical_state"].astype(bool)] if admit == HEADLINE else group
            d = statistics.paired_difference(g["tau_cv_kpa"], g["tau_cv_ref_kpa"])
            word = "resolved" if (math.isfinite(d.low) and (d.low > 0 or d.high < 0)) \
                else "not resolved"
            above = int((g["d_tau_cv_kpa"] > 0).sum())
            rows.append([f"{name} − {reference}", rule, str(d.n), f"{above} of {d.n}",
                         num(d.mean, 1, sign=True), interval(d.low, d.high, 1, sign=True),
                         pval(d.p), f"**{word}**"])
    out += table(["series − reference", "rule", "tests", "above", "mean Δτ_cv (kPa)",
                  "95 % interval (kPa)", "paired t p", "verdict"], rows)
    out += [""]

    # ---- sizes
    out += ["## Particle count (different specimens: Welch)", ""]
    rows = []
    for label, a in (("2000 − 1500 discs, the paper's box", "n2000"),
                     ("3000 − 1500 discs, box scaled by √2", "n3000")):
        for admit, rule in RULES:
            rows.append([label + " (φ_cv)", rule]
                        + welch_cells(per[a][admit]["phi_cv"], per["spring"][admit]["phi_cv"]))
    out += table(["comparison", "rule", "specimens", "Δφ (°)", "95 % Welch interval (°)",
                  "Welch p", "verdict"], rows)
    out += [""]

    # ---- the paper
    out += ["## Beside the paper's Tables 3–4", "",
            "The paper gives the peak τ_f per load and φ from it, one specimen per size, both "
            "conversions; it gives no residual or critical-state strength, so our τ_cv and "
            "φ_cv stand beside nothing of the paper's. Ours: the mean over the specimens that "
            "enter φ under the default rule (their number in brackets).", ""]
    tau = paper.tau_peak_table()
    law_of = {"spring": "spring", "distance": "distance"}
    ours_of = {("spring", 1500): "spring", ("spring", 2000): "n2000",
               ("distance", 1500): "distance", ("distance", 2000): "distance_n2000"}
    rows = []
    for (method, n), key in ours_of.items():
        results = raw[key]
        counted = per[key][HEADLINE]
        ran = not results["strength_state"].eq("incomplete").all()
        keep = results.assign(specimen="n" + results["n_particles"].astype(str) + "-s"
                              + results["seed"].astype(str))
        keep = keep[keep["specimen"].isin(counted.index)]
        for sigma in (100.0, 200.0, 300.0, 400.0):
            printed = tau[(tau["paper_method"] == method) & (tau["n_particles"] == n)
                          & (tau["sigma_kpa"] == sigma)]["tau_peak_kpa"].iloc[0]
            at = keep[keep["sigma_kpa"].astype(float) == sigma]
            if not ran:
                ours_f = ours_cv = "not run"
            elif len(at) == 0:
                ours_f, ours_cv = (not_admitted(results, sigma, column)
                                   for column in ("tau_f_kpa", "tau_cv_kpa"))
            else:
                ours_f = f"{at['tau_f_kpa'].mean():.1f} ({len(at)})"
                ours_cv = f"{at['tau_cv_kpa'].mean():.1f} ({len(at)})"
            rows.append([law_of[method], str(n), f"{sigma:g}", f"{printed:.1f}", ours_f,
                         ours_cv])
        printed_phi = paper.phi_table()
        printed_phi = printed_phi[(printed_phi["paper_method"] == method)
                                  & (printed_phi["n_particles"] == n)]["phi_deg"].iloc[0]
        if not ran:
            rows.append([law_of[method], str(n), "φ (°)", f"{printed_phi:.1f}", "not run",
                         "not run"])
        elif len(counted) == 0:
            rows.append([law_of[method], str(n), "φ (°)", f"{printed_phi:.1f}",
                         "no φ (no steady strength)", "no φ (no steady strength)"])
        else:
            cells = []
            for column in ("phi_f", "phi_cv"):
                m = statistics.mean_interval(counted[column])
                cells.append(f"{m.mean:.2f} ({interval(m.low, m.high)}; {m.n})")
            rows.append([law_of[method], str(n), "φ (°)", f"{printed_phi:.1f}"] + cells)
    out += table(["conversion", "discs", "σ (kPa)", "paper τ_f, peak (kPa)",
                  "ours τ_f (kPa)", "ours τ_cv (kPa)"], rows)
    out += ["", "Ours minus the paper's printed φ (one-sample t over our specimens; the "
            "paper's one specimen has no interval of its own, so this understates the "
            "uncertainty of the difference):", ""]
    rows = []
    for n, key in ((1500, "spring"), (2000, "n2000")):
        printed_phi = paper.paper_phi("spring", n)
        for column, name in (("phi_cv", "φ_cv"), ("phi_f", "φ_f")):
            for admit, rule in RULES:
                rows.append([f"spring, {n} discs: our {name} − {printed_phi:g}°", rule]
                            + against_constant(per[key][admit][column], printed_phi))
    out += table(["comparison", "rule", "difference (°)", "95 % interval (°)", "verdict"],
                 rows)
    return "\n".join(out) + "\n"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--root", type=Path, default=ROOT,
                        help="the repository whose docs/results/ tables are read")
    args = parser.parse_args(argv)
    sys.stdout.write(build(args.root))
    return 0
