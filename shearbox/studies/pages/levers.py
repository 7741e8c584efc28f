"""The levers' table on the critical-state test (docs/speed_accuracy.md, "The levers"):
Delta phi_cv of every setting of a lever sweep against its base, paired on the same packed
specimens.

Per test, tau_cv is the window mean (shearbox.window_mean) over 7.5-15 mm, the window fixed
in the plan; per specimen, phi_cv is fitted through the origin of its 100 and 400 kPa
tau_cv; per setting, Delta phi_cv is the paired difference against the base over the
specimens both have (statistics.paired_difference, 95 %), worded by statistics.verdict
against the protocol margin of 0.5 degree. A setting's cost per test is the measured core
seconds (compaction and shear, one rank each, on a machine that may be shared) and the
atom-steps (atoms x steps, independent of the machine).

A sweep variant that differs from another only in ``study.seeds`` is more specimens of the
same setting: its tests are pooled under the first variant's name, so that specimens can be
added to a screened setting without rebuilding the folders it ran in."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from shearbox import paths
from shearbox.io import rawfiles
from shearbox.model import cost
from shearbox.storage import readers, runfolder
from shearbox.reduction import analysis, statistics, window
from shearbox.output.report import markdown_table
from shearbox.studies import sweep

#: the window of tau_cv, the same for every setting (fixed in the plan)
WINDOW_MM = (7.5, 15.0)
LOADS_KPA = (100.0, 400.0)
BASE_SETTING = "v15"
#: the protocol's own shears (the calibration's, cut at 15 mm) enter under this name
PROTOCOL_SETTING = "protocol"
#: the lever a variant belongs to, from the first key it overrides in this order
LEVER_OF_KEY = (("contact.kn_n_per_m", "contact stiffness"),
                ("shear.velocity_m_s", "shear velocity"),
                ("time.dt_s", "time-step ratio"),
                ("shear.damping_ratio", "damping ratio"),
                ("shear.tangential_damping_ratio", "tangential dashpot"),
                ("box.plate_mass_kg", "plate mass"))
#: the override that adds specimens without changing the setting
SPECIMENS_KEY = "study.seeds"


def lever_of(variant: sweep.Variant) -> str:
    for key, lever in LEVER_OF_KEY:
        if key in variant.overrides:
            return lever
    return "base"


def settings_of(variants: list[sweep.Variant]) -> dict[str, list[sweep.Variant]]:
    """Setting name -> the variants that shear it: variants whose overrides, study.seeds
    aside, are equal are one setting, named after the first of them in the sweep file."""
    settings: dict[str, list[sweep.Variant]] = {}
    names: dict[tuple, str] = {}
    for variant in variants:
        key = tuple(sorted((k, repr(v)) for k, v in variant.overrides.items()
                           if k != SPECIMENS_KEY))
        name = names.setdefault(key, variant.name)
        settings.setdefault(name, []).append(variant)
    return settings


def test_rows(run_dir: Path, setting: str) -> pd.DataFrame:
    """One row per test of RUN_DIR that reached the window's end: tau_cv over the window,
    and its cost to 15 mm."""
    outputs, _ = readers.read_run_folder(run_dir)
    rows = []
    for o in outputs:
        if o.shear is None or len(o.shear.frame) < 10:
            continue
        curve = analysis.shear_curve(o.shear.frame)
        d, tau = curve["disp_mm"].to_numpy(float), curve["tau_kpa"].to_numpy(float)
        # reached the window's end within the analysis' completion tolerance (1 %): the
        # last record of a step that does not divide the length falls just short of it
        if d[-1] < WINDOW_MM[1] * (1 - analysis.Settings().completion_tolerance):
            continue
        inside = (d >= WINDOW_MM[0]) & (d <= WINDOW_MM[1])
        found = window.window_mean(tau[inside])
        meta = o.meta
        dt, velocity = float(meta["dt_s"]), float(meta["velocity_m_s"])
        steps = o.status.steps if o.status else {}
        wall = o.status.wall_s if o.status else {}
        reached_m = steps.get("shear", 0) * dt * velocity
        # a protocol shear longer than 15 mm is charged for its first 15 mm only
        shear_share = min(1.0, WINDOW_MM[1] * 1e-3 / reached_m) if reached_m else math.nan
        core_s = wall.get("compact", 0.0) + wall.get("shear", 0.0) * shear_share
        compacted = o.atoms(rawfiles.COMPACTED_DATA)
        atoms = len(compacted) if compacted is not None else None
        shear_steps = WINDOW_MM[1] * 1e-3 / (velocity * dt)
        rows.append({"setting": setting, "specimen": meta["specimen_id"],
                     "sigma_kpa": float(meta["sigma_pa"]) / 1e3, "tau_cv_kpa": found.mean,
                     "tau_cv_valid": found.valid, "core_s": core_s,
                     "atom_steps": (atoms * (steps.get("compact", 0) + shear_steps)
                                    if atoms else math.nan)})
    return pd.DataFrame(rows, columns=["setting", "specimen", "sigma_kpa", "tau_cv_kpa",
                                       "tau_cv_valid", "core_s", "atom_steps"])


def specimen_phis(tests: pd.DataFrame) -> pd.Series:
    """phi_cv through the origin per specimen with both loads."""
    phis = {}
    for specimen, rows in tests.groupby("specimen"):
        rows = rows[rows["sigma_kpa"].isin(LOADS_KPA)]
        if set(rows["sigma_kpa"]) >= set(LOADS_KPA):
            phis[specimen] = statistics.fit_through_origin(rows["sigma_kpa"],
                                                           rows["tau_cv_kpa"]).phi_deg
    return pd.Series(phis, dtype=float)


def lever_table(settings: dict[str, tuple[str, pd.DataFrame]], base: str = BASE_SETTING) -> pd.DataFrame:
    """One row per setting (name -> (lever, test rows)): Delta phi_cv against ``base`` on
    the specimens both have, with its 95 % paired interval and verdict, and the cost."""
    base_phis = specimen_phis(settings[base][1])
    rows = []
    for name, (lever, tests) in settings.items():
        phis = specimen_phis(tests)
        both = sorted(set(phis.index) & set(base_phis.index))
        diff = statistics.paired_difference(phis[both].to_numpy(), base_phis[both].to_numpy())
        rows.append({
            "lever": lever, "setting": name, "n_specimens": diff.n,
            "specimens": " ".join(both), "phi_cv_deg": float(phis[both].mean()) if both else math.nan,
            "delta_phi_cv_deg": diff.mean if name != base else 0.0,
            "ci_low_deg": diff.low if name != base else math.nan,
            "ci_high_deg": diff.high if name != base else math.nan,
            "sd_paired_deg": diff.sd if name != base else math.nan,
            "verdict": (statistics.verdict(diff, statistics.MARGIN_PROTOCOL_DEG)
                        if name != base else "base"),
            "tests": len(tests), "windows_valid": int(tests["tau_cv_valid"].sum()),
            "core_s_per_test": float(tests["core_s"].mean()) if len(tests) else math.nan,
            "atom_steps_per_test": float(tests["atom_steps"].mean()) if len(tests) else math.nan})
    return pd.DataFrame(rows)


def collect(run_dir: Path, sweep_file: Path, protocol: Path | None = None
            ) -> tuple[dict[str, tuple[str, pd.DataFrame]], list[str]]:
    """The test rows of every setting of the sweep found under RUN_DIR (its variants'
    folders pooled by setting), and the protocol's shears; with the settings planned."""
    parsed = sweep.load_sweep(sweep_file)
    settings: dict[str, tuple[str, pd.DataFrame]] = {}
    planned = settings_of(parsed.variants)
    for name, variants in planned.items():
        found = [test_rows(run_dir / v.name, name) for v in variants
                 if runfolder.tests_dir(run_dir / v.name).is_dir()]
        found = [rows for rows in found if len(rows)]
        if found:
            settings[name] = (lever_of(variants[0]), pd.concat(found, ignore_index=True))
    if protocol is not None:
        settings[PROTOCOL_SETTING] = ("shear velocity", test_rows(protocol, PROTOCOL_SETTING))
    return settings, list(planned)


#: the stability figures of the sweep's table (shearbox.reduction.diagnostics, per variant)
STABILITY_COLUMNS = ("max_overlap_share", "chatter_share", "energy_ratio", "stable")


def stability_of(run_dir: Path, sweep_file: Path) -> pd.DataFrame:
    """Per setting, the worst of its variants' stability figures in the sweep's own table
    (RUN_DIR/sweep.csv, written by every `shearbox sweep`): the largest overlap (a share of
    the smaller diameter), tangential chatter and kinetic-energy ratio, and whether every
    variant is stable. Empty where the sweep has not written its table."""
    table_path = Path(run_dir) / sweep.SWEEP_TABLE
    if not table_path.is_file():
        return pd.DataFrame(columns=["setting", *STABILITY_COLUMNS])
    table = pd.read_csv(table_path)
    owner = {v.name: name for name, variants in
             settings_of(sweep.load_sweep(sweep_file).variants).items() for v in variants}
    table = table[table["variant"].isin(owner)].assign(setting=lambda t: t["variant"].map(owner))
    return table.groupby("setting", sort=False).agg(
        max_overlap_share=("max_overlap_share", "max"), chatter_share=("chatter_share", "max"),
        energy_ratio=("energy_ratio", "max"), stable=("stable", "all")).reset_index()


def markdown(table: pd.DataFrame, command: str, planned: list[str]) -> str:
    def f(x, spec=".2f"):
        return "–" if not (isinstance(x, (int, float)) and math.isfinite(x)) else format(x, spec)

    missing = [name for name in planned if name not in set(table["setting"])]
    lines = [f"`{command}`", ""]
    if missing:
        lines += [f"**Partial**: not run yet: {', '.join(missing)}.", ""]
    lines += [markdown_table(pd.DataFrame({
        "lever": table["lever"], "setting": table["setting"],
        "specimens": table["n_specimens"], "φ_cv (°)": table["phi_cv_deg"].map(f),
        "Δφ_cv (°) [95 %]": [f"{f(m, '+.2f')} [{f(a, '+.2f')}, {f(b, '+.2f')}]"
                             if math.isfinite(a) else f(m, "+.2f")
                             for m, a, b in zip(table["delta_phi_cv_deg"], table["ci_low_deg"],
                                                table["ci_high_deg"])],
        "verdict (±0.5°)": table["verdict"],
        "valid windows": [f"{v} of {t}" for v, t in zip(table["windows_valid"], table["tests"])],
        "largest overlap (% of d)": (table["max_overlap_share"] * 100).map(f),
        "stable": table["stable"].map(lambda x: "–" if pd.isna(x) else ("yes" if x else "no")),
        "core s a test": table["core_s_per_test"].map(lambda x: f(x, ".0f")),
        "atom-steps a test": table["atom_steps_per_test"].map(lambda x: f(x, ".3g"))}))]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- the chart

#: the paper's study with its reference, one specimen each: sizes x laws x loads, and the
#: steps each law needs against the spring law's (Hertz/Mindlin is stable only to about
#: half the spring law's step ratio; the distance law keeps the study's step)
PAPER_SIZES = (1500, 2000)
PAPER_LAW_STEPS = {"spring": 1.0, "distance": 1.0, "hertz_mindlin": 2.0}
PAPER_LOADS = 4


def shipped_sweep() -> Path:
    """The shipped sweep of the levers."""
    return paths.REPO_DIR / "sweeps" / "levers_cs.toml"


def study_factor(case) -> float:
    """The shears of the paper's whole study in units of one 1500-disc spring test: a test
    costs in proportion to its atoms (cost.box_atoms, walls and plate included) and its
    steps. The pours, the same under every setting, are left out."""
    one = cost.box_atoms(case, PAPER_SIZES[0])
    return PAPER_LOADS * sum(PAPER_LAW_STEPS.values()) * sum(
        cost.box_atoms(case, n) / one for n in PAPER_SIZES)


def pareto_front(table: pd.DataFrame) -> list[str]:
    """The settings no other setting beats on both cost and |Delta phi_cv|: from the
    cheapest up, each that is closer to the base than every cheaper one."""
    front, best = [], math.inf
    for _, row in table.sort_values("study_core_hours").iterrows():
        distance = abs(row["delta_phi_cv_deg"])
        if distance < best:
            front.append(row["setting"])
            best = distance
    return front


def pooled_paired_sd(table: pd.DataFrame) -> tuple[float, int]:
    """The SD of the paired differences pooled over every setting against the base
    (weighted by degrees of freedom), and those degrees of freedom."""
    rows = table[(table["setting"] != BASE_SETTING) & (table["n_specimens"] >= 2)]
    dof = (rows["n_specimens"] - 1).to_numpy(float)
    if not dof.sum():
        return math.nan, 0
    return float(math.sqrt((dof * rows["sd_paired_deg"].to_numpy(float) ** 2).sum() / dof.sum())), int(dof.sum())


def chart(table: pd.DataFrame, path: Path) -> Path:
    """Cost of the paper's whole study (core-hours, log axis) against Delta phi_cv with its
    95 % interval, each setting labelled, the Pareto front joined and the +-0.5 degree
    margin shaded."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7.0, 4.2))
    margin = statistics.MARGIN_PROTOCOL_DEG
    ax.axhspan(-margin, margin, color="0.9", zorder=0, label=f"±{margin:g}° margin")
    ax.axhline(0.0, color="0.5", lw=0.8)
    # labels of settings that cost about the same would overlap: stagger them
    offsets = ((12, 30), (12, -34), (12, 52), (12, -56), (12, 74), (12, -78))
    for place, (_, row) in enumerate(table.sort_values("study_core_hours").iterrows()):
        x, y = row["study_core_hours"], row["delta_phi_cv_deg"]
        if not math.isfinite(x):
            continue
        low, high = row["ci_low_deg"], row["ci_high_deg"]
        if math.isfinite(low):
            ax.errorbar(x, y, yerr=[[y - max(low, -10)], [min(high, 10) - y]], fmt="o",
                        color="C0", capsize=3, lw=1)
        else:
            ax.plot(x, y, "s", color="k")
        ax.annotate(f"{row['setting']} (n={row['n_specimens']})", (x, y),
                    textcoords="offset points", xytext=offsets[place % len(offsets)], fontsize=8,
                    arrowprops={"arrowstyle": "-", "lw": 0.5, "color": "0.4"})
    front = table.set_index("setting").loc[pareto_front(table)].sort_values("study_core_hours")
    ax.plot(front["study_core_hours"], front["delta_phi_cv_deg"], "--", color="C3", lw=1,
            label="Pareto front (|Δφ_cv| against cost)")
    ax.set_xscale("log")
    ax.set_ylim(-4, 4)
    ax.set_xlabel("shears of the paper's whole study (core-hours, log)")
    ax.set_ylabel("Δφ_cv against the base (°), 95 % interval")
    ax.legend(fontsize=8, loc="lower right")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


# --------------------------------------------------------------------------- the page

#: the half-width the combination's interval is sized for: half the 0.5 degree margin,
#: leaving the other half for a true difference (fixed in the plan)
COMBINATION_HALF_WIDTH_DEG = 0.25


def page(run_dir: Path, sweep_file: Path, protocol: Path | None, command: str
         ) -> tuple[pd.DataFrame, str]:
    """The levers' table (with the whole study's cost and the Pareto front) and its
    Markdown page."""
    settings, planned = collect(Path(run_dir), Path(sweep_file), protocol)
    if BASE_SETTING not in settings:
        raise FileNotFoundError(f"{Path(run_dir) / BASE_SETTING}: the base's tests are not there yet")
    table = lever_table(settings, BASE_SETTING)
    table = table.merge(stability_of(run_dir, sweep_file), on="setting", how="left")
    parsed = sweep.load_sweep(sweep_file)
    factor = study_factor(sweep.variant_case(parsed.base, parsed.variants[0]))
    table["study_core_hours"] = table["core_s_per_test"] * factor / 3600
    front = set(pareto_front(table))
    table["pareto"] = table["setting"].isin(front)
    sd, dof = pooled_paired_sd(table)
    text = markdown(table, command, planned)
    n = statistics.specimens_for(sd, COMBINATION_HALF_WIDTH_DEG) if math.isfinite(sd) else None
    text += (f"\nThe whole study's cost is the cost of a test times {factor:.1f}: the paper's "
             f"{len(PAPER_SIZES)} sizes x {len(PAPER_LAW_STEPS)} laws x {PAPER_LOADS} loads, "
             "each test in proportion to its atoms and steps (Hertz/Mindlin at half the step), "
             "the pours left out. On the Pareto front (cheaper than every setting closer to "
             f"the base): {', '.join(s for s in table.sort_values('study_core_hours')['setting'] if s in front)}.\n")
    if n is not None:
        text += (f"\nThe SD of the paired differences, pooled over every setting against the "
                 f"base: {sd:.2f}° ({dof} degrees of freedom). A combination measured against "
                 f"the protocol to ±{COMBINATION_HALF_WIDTH_DEG:g}° (95 %) needs n = {n} "
                 "specimens at that SD.")
        protocol = table[table["setting"] == PROTOCOL_SETTING]
        if len(protocol):
            hours = n * len(LOADS_KPA) * float(protocol["core_s_per_test"].iloc[0]) / 3600
            text += (f" Its protocol side alone is {n} x {len(LOADS_KPA)} tests at "
                     f"{float(protocol['core_s_per_test'].iloc[0]):.0f} core s: "
                     f"{hours:.0f} core-hours, the combination's own tests and the pours on top.")
        text += "\n"
    return table, text
