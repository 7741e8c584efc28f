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

import dataclasses
import math
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox import paths
from shearbox.io import rawfiles
from shearbox.model import cost
from shearbox.model.case import ShearTable, case_from_dict, load_case
from shearbox.storage import readers, runfolder
from shearbox.reduction import analysis, diagnostics, statistics, strength, window
from shearbox.output import plots
from shearbox.output.report import markdown_table
from shearbox.physics import travel
from shearbox.run import deck
from shearbox.studies import sweep
from shearbox.studies.pages import lever_settings

#: the window of tau_cv, the same for every setting (fixed in the plan)
WINDOW_MM = (7.5, 15.0)
LOADS_KPA = (100.0, 400.0)
BASE_SETTING = "v15"
#: each law's settings are paired against that law's own base (Hertz/Mindlin runs at half
#: the step, so its base is another setting); the spring law's is the study's
BASE_OF_LAW = {"spring": BASE_SETTING, "hertz_mindlin": "hm_v15"}
#: the override that picks the law of a variant
LAWS_KEY = "study.laws"
#: the protocol's own shears (the calibration's, cut at 15 mm) enter under this name
PROTOCOL_SETTING = "protocol"
#: the lever a variant belongs to, from the first key it overrides in this order
LEVER_OF_KEY = (("contact.normal_reading", "normal reading"),
                ("contact.kn_n_per_m", "contact stiffness"),
                ("shear.velocity_m_s", "shear velocity"),
                ("time.dt_s", "time-step ratio"),
                ("shear.damping_ratio", "damping ratio"),
                ("shear.tangential_damping_ratio", "tangential dashpot"),
                ("box.plate_mass_kg", "plate mass"),
                ("shear.ramp_m", "start-up ramp"))
#: the combination of the express protocol's candidates, measured as a combination at the
#: protocol's velocity: each is paired against the protocol's own shears on the same
#: specimens (its reference), not against the screening base
REFERENCE_OF_COMBINATION = {"v5_k0p3": "v5"}
COMBINATION_LEVER = "combination"
#: the equivalence test of a combination: its 90 % paired interval inside the margin
EQUIVALENCE_LEVEL = 0.90
#: the override that adds specimens without changing the setting
SPECIMENS_KEY = "study.seeds"
#: the stop rule is replayed after every segment of the shipped length, as a run checks
#: it (no lever changes the segment)
SEGMENT_MM = ShearTable().segment_m * 1e3
#: the settings read with the study's own tau_cv at the replayed stop (the stop rule as a
#: lever): the name of the setting it reads, and its own name
STOP_RULE_LEVER = "stop rule"
STOP_RULE_SUFFIX = " + stop rule"


def lever_of(variant: sweep.Variant, law_base: sweep.Variant | None = None) -> str:
    """The lever a variant moves: the first key of LEVER_OF_KEY it sets to another value
    than its law's base does ("base" for none)."""
    same = law_base.overrides if law_base is not None else {}
    for key, lever in LEVER_OF_KEY:
        if key in variant.overrides and variant.overrides[key] != same.get(key):
            return lever
    return "base"


def law_of_variant(variant: sweep.Variant, base_law: str) -> str:
    return variant.overrides.get(LAWS_KEY, [base_law])[0]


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


def steps_to_window_end(velocity_m_s: float, dt_s: float, ramp_steps: int = 0) -> float:
    """The shear steps that carry the box to the window's end, a ramped start-up's
    (R - 1) / 2 later steps included (travel.steps_to_travel)."""
    return travel.steps_to_travel(WINDOW_MM[1] * 1e-3, velocity_m_s * dt_s, ramp_steps)


def test_rows(run_dir: Path, setting: str) -> pd.DataFrame:
    """One row per test of RUN_DIR that reached the window's end: tau_cv over the window,
    and its cost to 15 mm."""
    outputs, _ = readers.read_run_folder(run_dir)
    ramp_steps = deck.shear_plan(case_from_dict(runfolder.read_case_data(run_dir))).ramp_steps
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
        judged = study_strength(curve, analysis.stop_rule_of(o.meta))
        meta = o.meta
        dt, velocity = float(meta["dt_s"]), float(meta["velocity_m_s"])
        steps = o.status.steps if o.status else {}
        wall = o.status.wall_s if o.status else {}
        shear_steps = steps_to_window_end(velocity, dt, ramp_steps)
        # a protocol shear longer than 15 mm is charged for its first 15 mm only
        done = steps.get("shear", 0)
        shear_share = min(1.0, shear_steps / done) if done else math.nan
        core_s = wall.get("compact", 0.0) + wall.get("shear", 0.0) * shear_share
        stop_mm = judged.stop_mm if math.isfinite(judged.stop_mm) else WINDOW_MM[1]
        compacted = o.atoms(rawfiles.COMPACTED_DATA)
        atoms = len(compacted) if compacted is not None else None
        rows.append({"setting": setting, "specimen": meta["specimen_id"],
                     "sigma_kpa": float(meta["sigma_pa"]) / 1e3, "law": meta["law"],
                     "velocity_mm_s": velocity * 1e3, "tau_cv_kpa": found.mean,
                     "tau_cv_valid": found.valid, "state": judged.state,
                     "counts": judged.state == strength.CRITICAL_STATE,
                     "stop_mm": judged.stop_mm, "tau_cv_study_kpa": judged.tau_cv_kpa,
                     "reason": judged.reason,
                     "core_s": core_s,
                     "core_s_to_stop": (wall.get("compact", 0.0) + wall.get("shear", 0.0)
                                        * shear_share * stop_mm / WINDOW_MM[1]),
                     "atom_steps": (atoms * (steps.get("compact", 0) + shear_steps)
                                    if atoms else math.nan),
                     "atom_steps_to_stop": (atoms * (steps.get("compact", 0) + shear_steps
                                                     * stop_mm / WINDOW_MM[1])
                                            if atoms else math.nan)})
    return pd.DataFrame(rows, columns=TEST_COLUMNS)


TEST_COLUMNS = ["setting", "specimen", "sigma_kpa", "law", "velocity_mm_s", "tau_cv_kpa", "tau_cv_valid", "state",
                "counts", "stop_mm", "tau_cv_study_kpa", "reason", "core_s", "core_s_to_stop",
                "atom_steps", "atom_steps_to_stop"]


@dataclasses.dataclass(frozen=True)
class Judged:
    """A test as the study judges it at a 15 mm hard limit: its strength state, where the
    replayed stop rule stopped (NaN: never, the shear ran to the limit) and the study's
    tau_cv there."""

    state: str
    stop_mm: float
    tau_cv_kpa: float
    reason: str = ""


def study_strength(curve: pd.DataFrame, rule: strength.StopRule) -> Judged:
    """The study's verdict on a shear cut at the window's end: the stop rule replayed after
    every segment; the strength of the shear up to the stop, or up to the cut where the
    rule was never met (a hard limit reached)."""
    curve = curve[curve["disp_mm"] <= WINDOW_MM[1] + 1e-9]
    stop_mm, _ = strength.replay_stop_rule(curve, rule, SEGMENT_MM, WINDOW_MM[1])
    if math.isfinite(stop_mm):
        curve = curve[curve["disp_mm"] <= stop_mm + 1e-9]
    found = strength.strength(curve, rule)
    tau_cv = found.critical.tau_kpa if found.critical is not None else math.nan
    return Judged(found.state, stop_mm, tau_cv, found.reason)


#: the stop rule's criteria, by how strength.check_stop begins each missed one
CRITERIA = (("the window's mean tau", "the window's mean not precise to the target"),
            ("the window holds", "fewer effective samples than the interval needs"),
            ("tau's change", "tau's change not shown within the tolerance"),
            ("tau changes by", "tau changes beyond the tolerance"),
            ("plate height changes", "the plate height still changes"),
            ("the smoothed tau rose", "a new maximum within the post-peak length"))


def missed_criteria(reason: str) -> list[str]:
    """The criteria a flagged test missed, read from its strength reason."""
    parts = reason.split(": ", 1)[-1].split("; ")
    return [next((name for start, name in CRITERIA if part.startswith(start)), "other")
            for part in parts if part]


def read_with_stop_rule(tests: pd.DataFrame, setting: str) -> pd.DataFrame:
    """The same tests as the stop rule lever reads them: the study's tau_cv at the
    replayed stop, and the cost up to it."""
    return tests.assign(setting=setting, tau_cv_kpa=tests["tau_cv_study_kpa"],
                        core_s=tests["core_s_to_stop"], atom_steps=tests["atom_steps_to_stop"])


def specimen_phis(tests: pd.DataFrame, flagged_included: bool = False) -> pd.Series:
    """phi_cv through the origin per specimen with both loads: the loads' tests that count
    (the study's default rule), or every test with ``flagged_included``."""
    phis = {}
    if not flagged_included and "counts" in tests:
        tests = tests[tests["counts"].astype(bool)]
    tests = tests[np.isfinite(tests["tau_cv_kpa"].to_numpy(float))]
    for specimen, rows in tests.groupby("specimen"):
        rows = rows[rows["sigma_kpa"].isin(LOADS_KPA)]
        if set(rows["sigma_kpa"]) >= set(LOADS_KPA):
            phis[specimen] = statistics.fit_through_origin(rows["sigma_kpa"],
                                                           rows["tau_cv_kpa"]).phi_deg
    return pd.Series(phis, dtype=float)


def common_specimens(phis: pd.Series, base_phis: pd.Series) -> list[str]:
    """The specimens (index) that both series of phi_cv have, in order."""
    return sorted(set(phis.index) & set(base_phis.index))


def paired_on_common(phis: pd.Series, base_phis: pd.Series,
                     level: float = 0.95) -> statistics.PairedDifference:
    """phi_cv minus the base's on the specimens both have: the paired difference, with
    its interval at ``level``."""
    both = common_specimens(phis, base_phis)
    return statistics.paired_difference(phis[both].to_numpy(), base_phis[both].to_numpy(),
                                        level=level)


def paired_figures(phis: pd.Series, base_phis: pd.Series, is_base: bool, suffix: str = "") -> dict:
    """Delta phi_cv against the base on the specimens both have, its 95 % interval, SD and
    verdict (the base itself: zero, no interval)."""
    both = common_specimens(phis, base_phis)
    diff = paired_on_common(phis, base_phis)
    return {f"n_specimens{suffix}": diff.n, f"specimens{suffix}": " ".join(both),
            f"phi_cv_deg{suffix}": float(phis[both].mean()) if both else math.nan,
            f"delta_phi_cv_deg{suffix}": 0.0 if is_base else diff.mean,
            f"ci_low_deg{suffix}": math.nan if is_base else diff.low,
            f"ci_high_deg{suffix}": math.nan if is_base else diff.high,
            f"sd_paired_deg{suffix}": math.nan if is_base else diff.sd,
            f"verdict{suffix}": ("base" if is_base else
                                 statistics.verdict(diff, statistics.MARGIN_PROTOCOL_DEG))}


def lever_table(settings: dict[str, tuple[str, pd.DataFrame]], base: str = BASE_SETTING) -> pd.DataFrame:
    """One row per setting (name -> (lever, test rows)): Delta phi_cv against the base of
    its law (``base`` for the spring law and test rows without a law; BASE_OF_LAW for the
    others) on the specimens both have, with its 95 % paired interval and verdict, under
    the default rule and (columns ``*_all``) with the flagged tests included; and the
    cost. A setting whose law's base has not run gets no difference."""
    def law(tests: pd.DataFrame) -> str:
        return str(tests["law"].iloc[0]) if "law" in tests and len(tests) else "spring"

    def reference(name: str, tests: pd.DataFrame) -> str:
        if name in REFERENCE_OF_COMBINATION:
            return REFERENCE_OF_COMBINATION[name]
        return base if law(tests) == "spring" else BASE_OF_LAW.get(law(tests), "")

    bases = {}
    for name, (_, tests) in settings.items():
        own = reference(name, tests)
        if own in settings and own not in bases:
            bases[own] = (specimen_phis(settings[own][1]),
                          specimen_phis(settings[own][1], flagged_included=True))
    empty = pd.Series(dtype=float)
    rows = []
    for name, (lever, tests) in settings.items():
        own = reference(name, tests)
        counted_base, all_base = bases.get(own, (empty, empty))
        counted = (tests["counts"].astype(bool) if "counts" in tests
                   else pd.Series(True, index=tests.index))
        rows.append({
            "law": law(tests), "lever": lever, "setting": name, "base": own,
            **paired_figures(specimen_phis(tests), counted_base, name == own),
            **paired_figures(specimen_phis(tests, flagged_included=True), all_base,
                             name == own, "_all"),
            "tests": len(tests), "tests_counted": int(counted.sum()),
            "windows_valid": int(tests["tau_cv_valid"].sum()),
            "core_s_per_test": float(tests["core_s"].mean()) if len(tests) else math.nan,
            "atom_steps_per_test": float(tests["atom_steps"].mean()) if len(tests) else math.nan})
    return pd.DataFrame(rows)


#: the per-test table the page writes beside levers.csv, from which it can be made again
#: without the run folders (collect reads it for every setting whose folders are not there)
TESTS_TABLE = "tests.csv"


def stop_rule_name(base: str) -> str:
    return base + STOP_RULE_SUFFIX


def collect(run_dir: Path, sweep_file: Path, protocol: Path | None = None,
            laws: tuple[str, ...] | None = None, only: tuple[str, ...] | None = None
            ) -> tuple[dict[str, tuple[str, pd.DataFrame]], list[str]]:
    """The test rows of every setting of the sweep found under RUN_DIR (its variants'
    folders pooled by setting; where none is there, the setting's rows of RUN_DIR/tests.csv,
    a table this page wrote), and the protocol's shears; with the settings planned.
    ``laws``, ``only``: only the settings of these laws, or of these names (all where
    None)."""
    parsed = sweep.load_sweep(sweep_file)
    settings: dict[str, tuple[str, pd.DataFrame]] = {}
    every = settings_of(parsed.variants)
    planned = every
    base_law = sweep.variant_case(parsed.base, parsed.variants[0]).model.study.laws[0]
    if laws is not None:
        planned = {name: variants for name, variants in planned.items()
                   if law_of_variant(variants[0], base_law) in laws}
    if only is not None:
        unknown = sorted(set(only) - set(every))
        if unknown:
            raise ValueError(f"{sweep_file}: no setting named {', '.join(unknown)}")
        planned = {name: variants for name, variants in planned.items() if name in only}
    saved: dict[str, pd.DataFrame] = {}
    table_path = Path(run_dir) / TESTS_TABLE
    if table_path.is_file():
        table = pd.read_csv(table_path, dtype={"specimen": str})
        table["reason"] = table["reason"].astype(object).fillna("")   # a test that counts has none
        saved = {name: rows.reset_index(drop=True) for name, rows in table.groupby("setting", sort=False)}
    for name, variants in planned.items():
        found = [test_rows(run_dir / v.name, name) for v in variants
                 if runfolder.tests_dir(run_dir / v.name).is_dir()]
        found = [rows for rows in found if len(rows)]
        if not found and name in saved:
            found = [saved[name]]
        if found:
            law_base = planned.get(BASE_OF_LAW.get(law_of_variant(variants[0], base_law), ""))
            lever = (COMBINATION_LEVER if name in REFERENCE_OF_COMBINATION
                     else lever_of(variants[0], law_base[0] if law_base else None))
            settings[name] = (lever, pd.concat(found, ignore_index=True))
    for base in dict.fromkeys(BASE_OF_LAW.values()):
        if base in settings:
            # the stop rule as a lever: the base's own tests, read where the rule stops them
            name = stop_rule_name(base)
            settings[name] = (STOP_RULE_LEVER, read_with_stop_rule(settings[base][1], name))
    if protocol is not None:
        settings[PROTOCOL_SETTING] = ("shear velocity", test_rows(protocol, PROTOCOL_SETTING))
    elif PROTOCOL_SETTING in saved and (laws is None or base_law in laws):
        settings[PROTOCOL_SETTING] = ("shear velocity", saved[PROTOCOL_SETTING])
    return settings, list(planned)


def tests_table(settings: dict[str, tuple[str, pd.DataFrame]]) -> pd.DataFrame:
    """Every setting's test rows in one table (the stop rule's rows, which read the base's
    tests again, left out): what collect needs to make the page again."""
    frames = [tests for lever, tests in settings.values() if lever != STOP_RULE_LEVER and len(tests)]
    return (pd.concat(frames, ignore_index=True)[TEST_COLUMNS] if frames
            else pd.DataFrame(columns=TEST_COLUMNS))


#: the stability figures of the sweep's table (shearbox.reduction.diagnostics, per variant)
STABILITY_COLUMNS = ("max_overlap_share", "chatter_share", "energy_ratio", "stable")


def stability_of(run_dir: Path, sweep_file: Path) -> pd.DataFrame:
    """Per setting, the worst of its variants' stability figures in the sweep's own table
    (RUN_DIR/sweep.csv, written by every `shearbox sweep`): the largest overlap (a share of
    the smaller diameter), tangential chatter and kinetic-energy ratio, and whether every
    variant is stable. A variant that has not run a step yet (queued, or stopped before
    its first shear, stopped from outside) has neither a verdict nor figures in that
    table, and its row is left out; one that ran and failed keeps its row, and is
    unstable. One still part-way (some tests run, none unstable) gives its figures so
    far, and leaves its setting without a verdict (None) unless another variant of it is
    unstable. Empty where the sweep has not written its table."""
    table_path = Path(run_dir) / sweep.SWEEP_TABLE
    if not table_path.is_file():
        return pd.DataFrame(columns=["setting", *STABILITY_COLUMNS])
    table = pd.read_csv(table_path)
    figures = [c for c in STABILITY_COLUMNS if c != "stable"]
    table = table[table["stable"].notna() | table[figures].notna().any(axis=1)]
    owner = {v.name: name for name, variants in
             settings_of(sweep.load_sweep(sweep_file).variants).items() for v in variants}
    table = table[table["variant"].isin(owner)].assign(setting=lambda t: t["variant"].map(owner))
    found = table.groupby("setting", sort=False).agg(
        max_overlap_share=("max_overlap_share", "max"), chatter_share=("chatter_share", "max"),
        energy_ratio=("energy_ratio", "max")).reset_index()
    found["stable"] = [diagnostics.combined_verdict(table.loc[table["setting"] == setting,
                                                               "stable"])
                       for setting in found["setting"]]
    return found


def flagged_markdown(settings: dict[str, tuple[str, pd.DataFrame]]) -> str:
    """How many tests count, per load, and the criteria the flagged ones missed (the
    stop rule's own rows, which read the base's tests again, left out)."""
    tests = pd.concat([t for lever, t in settings.values() if lever != STOP_RULE_LEVER],
                      ignore_index=True)
    if tests.empty:
        return ""
    flagged = tests[~tests["counts"].astype(bool)]
    states = flagged["state"].value_counts()
    missed = pd.Series([c for reason in flagged["reason"] for c in missed_criteria(reason)],
                       dtype=object).value_counts()
    per_load = "; ".join(f"{sigma:g} kPa {int(g['counts'].sum())} of {len(g)}"
                         for sigma, g in tests.groupby("sigma_kpa"))
    among = ", the protocol's included" if PROTOCOL_SETTING in settings else ""
    return (f"\nTests in the critical state{among}: "
            f"{int(tests['counts'].sum())} of {len(tests)} ({per_load}). The flagged ones: "
            + ", ".join(f"{n} {state}" for state, n in states.items())
            + "; the criteria they missed (a test may miss several): "
            + "; ".join(f"{name} {n}" for name, n in missed.items()) + ".\n")


def planned_specimens(sweep_file: Path, names: list[str]) -> dict[str, int]:
    """Per setting, the specimens its variants plan to shear (their study.seeds pooled)."""
    parsed = sweep.load_sweep(sweep_file)
    counts = {}
    for name, variants in settings_of(parsed.variants).items():
        if name in names:
            seeds = {seed for v in variants
                     for seed in sweep.variant_case(parsed.base, v).model.study.seeds}
            counts[name] = len(seeds)
    return counts


def markdown(table: pd.DataFrame, command: str, planned: list[str],
             specimens: dict[str, int] | None = None) -> str:
    def f(x, spec=".2f"):
        return "–" if not (isinstance(x, (int, float)) and math.isfinite(x)) else format(x, spec)

    missing = [name for name in planned if name not in set(table["setting"])]
    lines = [f"`{command}`", ""]
    if missing:
        lines += [f"**Partial**: not run yet: {', '.join(missing)}.", ""]
    # a setting with fewer specimens sheared to 15 mm than its variants plan
    short = [f"{name} has {int(n)} of its {specimens[name]} specimens"
             for name, n in zip(table["setting"], table["n_specimens_all"])
             if specimens and name in specimens and n < specimens[name]]
    if short:
        lines += [f"**Partial**: {'; '.join(short)} sheared to 15 mm at both loads.", ""]
    def interval(suffix: str) -> list[str]:
        return [f"{f(m, '+.2f')} [{f(a, '+.2f')}, {f(b, '+.2f')}]" if math.isfinite(a)
                else f(m, "+.2f")
                for m, a, b in zip(table[f"delta_phi_cv_deg{suffix}"], table[f"ci_low_deg{suffix}"],
                                   table[f"ci_high_deg{suffix}"])]

    lines += [markdown_table(pd.DataFrame({
        "law": table["law"], "lever": table["lever"], "setting": table["setting"],
        "specimens": table["n_specimens"], "φ_cv (°)": table["phi_cv_deg"].map(f),
        "Δφ_cv (°) [95 %]": interval(""), "verdict (±0.5°)": table["verdict"],
        "tests counted": [f"{c} of {t}" for c, t in zip(table["tests_counted"], table["tests"])],
        "stopped before 15 mm": table["stops_before_15_mm"],
        "valid windows": [f"{v} of {t}" for v, t in zip(table["windows_valid"], table["tests"])],
        "largest overlap (% of d)": (table["max_overlap_share"] * 100).map(f),
        "stable": table["stable"].map(lambda x: "–" if pd.isna(x) else ("yes" if x else "no")),
        "I, κ, 2hI√κ at 100 kPa; step ratio": [
            f"{f(i, '.2g')}, {f(k, '.2g')}, {f(d, '.2g')}; {f(r, '.3f')}" for i, k, d, r in
            zip(table["inertial_100kpa"], table["kappa_100kpa"],
                table["damping_number_100kpa"], table["dt_ratio"])],
        "core s a test": table["core_s_per_test"].map(lambda x: f(x, ".0f")),
        "atom-steps a test": table["atom_steps_per_test"].map(lambda x: f(x, ".3g"))}))]
    lines += ["", "Sensitivity, flagged tests included (every test that reached 15 mm, "
              "unfinished ones and those without steady strength among them):", ""]
    lines += [markdown_table(pd.DataFrame({
        "law": table["law"], "lever": table["lever"], "setting": table["setting"],
        "specimens": table["n_specimens_all"], "φ_cv (°)": table["phi_cv_deg_all"].map(f),
        "Δφ_cv (°) [95 %], flagged included": interval("_all"),
        "verdict (±0.5°)": table["verdict_all"]}))]
    return "\n".join(lines) + "\n"


# --------------------------------------------------------------------------- the numbers

#: the dimensionless numbers that say whether a setting should move phi_cv, at the
#: smaller load (shearbox.physics.regimes; lever_settings.py has both loads)
NUMBER_COLUMNS = {"inertial_100kpa": "I", "kappa_100kpa": "κ", "damping_number_100kpa": "2hI√κ",
                  "dt_ratio": "step ratio"}


def setting_numbers(sweep_file: Path, names: list[str]) -> pd.DataFrame:
    """Per setting: I, kappa and 2 h I sqrt(kappa) at 100 kPa and the step ratio
    dt / sqrt(m_min / k_n), from its case (the first of its variants; the protocol's is
    calibration_long, the stop rule's row the base's)."""
    parsed = sweep.load_sweep(sweep_file)
    first = {name: variants[0] for name, variants in settings_of(parsed.variants).items()}
    rows = []
    for name in names:
        if name == PROTOCOL_SETTING:
            case = load_case(lever_settings.PROTOCOL)
        else:
            owner = name.removesuffix(STOP_RULE_SUFFIX)
            if owner not in first:
                continue
            case = sweep.variant_case(parsed.base, first[owner])
        found = lever_settings.figures(name, "", case, WINDOW_MM[1] * 1e-3)
        rows.append({"setting": name, **{k: found[k] for k in NUMBER_COLUMNS if k in found},
                     "dt_ratio": cost.case_dt_ratio(case)})
    return pd.DataFrame(rows, columns=["setting", *NUMBER_COLUMNS])


# --------------------------------------------------------------------------- the rate law

#: the rate law's velocities are the settings of the velocity lever sheared in the levers'
#: own box (the protocol's shears ran in the calibration's longer box); it is extrapolated
#: to the reference velocity of `shearbox compare` and, where g(0) = 0, to V -> 0
RATE_PROTOCOL_MM_S = 5.0
RATE_TARGET_MM_S = 1.0


def spring_velocities(settings: dict[str, tuple[str, pd.DataFrame]]) -> dict[str, float]:
    """The velocity (mm/s) of each setting of the levers' box that the rate law reads: the
    spring law's velocity settings and its base (the 15 mm/s), not the protocol's shears
    from another box."""
    found = {}
    for name, (lever, tests) in settings.items():
        if (lever not in ("shear velocity", "base") or name == PROTOCOL_SETTING
                or not len(tests) or ("law" in tests and tests["law"].iloc[0] != "spring")):
            continue
        found[name] = float(tests["velocity_mm_s"].iloc[0])
    return found


def velocity_phis(settings: dict[str, tuple[str, pd.DataFrame]], flagged_included: bool
                  ) -> pd.DataFrame:
    """phi_cv per specimen and velocity (columns specimen, velocity_mm_s, phi_deg) over
    the settings the rate law reads (spring_velocities)."""
    rows = []
    for name, velocity in spring_velocities(settings).items():
        phis = specimen_phis(settings[name][1], flagged_included=flagged_included)
        rows += [{"specimen": s, "velocity_mm_s": velocity, "phi_deg": phi}
                 for s, phi in phis.items()]
    return pd.DataFrame(rows, columns=["specimen", "velocity_mm_s", "phi_deg"])


def fit_rate_law(phis: pd.DataFrame) -> pd.DataFrame:
    """statistics.rate_fits from the protocol's velocity to the target's; empty where
    fewer than two velocities have a specimen."""
    if phis["velocity_mm_s"].nunique() < 2:
        return pd.DataFrame()
    # as many values as intercepts and slope (one specimen at two velocities) leave the
    # fit no residual: its point stands, its interval is none (no warning for it)
    with np.errstate(divide="ignore", invalid="ignore"):
        return statistics.rate_fits(phis, RATE_PROTOCOL_MM_S, RATE_TARGET_MM_S)


def rate_law(settings: dict[str, tuple[str, pd.DataFrame]]) -> pd.DataFrame:
    """statistics.rate_fits over the velocity settings of the levers' box (one intercept
    per specimen; g = V, sqrt V, ln V), under the default rule and with the flagged tests
    included (column ``tests``)."""
    frames = []
    for label, flagged in (("default rule", False), ("flagged included", True)):
        phis = velocity_phis(settings, flagged)
        fits = fit_rate_law(phis)
        if len(fits):
            frames.append(fits.assign(tests=label,
                                      velocities=" ".join(f"{v:g}" for v in
                                                          sorted(phis["velocity_mm_s"].unique()))))
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def rate_markdown(fits: pd.DataFrame) -> str:
    if fits.empty:
        return ("\nThe rate law: no specimen counts at two velocities of the levers' box "
                "under either rule yet.\n")
    rows = [{"tests": r["tests"], "velocities (mm/s)": r["velocities"], "g(V)": r["model"],
             "specimens": r["specimens"], "φ values": r["phis"],
             f"φ({RATE_PROTOCOL_MM_S:g}) − φ({RATE_TARGET_MM_S:g}) (°) [95 %]":
                 (f"{r['dphi']:+.2f} [{r['low']:+.2f}, {r['high']:+.2f}]"
                  if math.isfinite(r["low"]) else f"{r['dphi']:+.2f} (no interval)"),
             "slope p": f"{r['slope_p']:.2g}" if math.isfinite(r["slope_p"]) else "–",
             "lack of fit p": "–" if not math.isfinite(r["lack_of_fit_p"]) else f"{r['lack_of_fit_p']:.2g}",
             "fastest V within 0.5° of V → 0 (mm/s)":
                 "–" if not math.isfinite(r["v_quasi_static"]) else f"{r['v_quasi_static']:.3g}"}
            for _, r in fits.iterrows()]
    return ("\nThe rate law (statistics.rate_fits: φ = specimen + b g(V), one intercept per "
            "specimen, over the velocity settings sheared in the levers' box), extrapolated "
            f"from the protocol's {RATE_PROTOCOL_MM_S:g} mm/s to {RATE_TARGET_MM_S:g} mm/s; the "
            "fastest V is read on the steeper bound of b's interval:\n\n"
            + markdown_table(pd.DataFrame(rows)) + "\n")


def slowest_check_markdown(settings: dict[str, tuple[str, pd.DataFrame]]) -> str:
    """The direct check of the rate law: the slowest velocity sheared in the levers' box
    against the protocol's own velocity, paired on the specimens both have, under each rule
    (95 % interval; "the same" by the equivalence test against the protocol margin). Empty
    where the box has no spring setting at the protocol's velocity or none slower."""
    velocity_of = spring_velocities(settings)
    protocol = [name for name, v in velocity_of.items() if v == RATE_PROTOCOL_MM_S]
    slower = sorted((v, name) for name, v in velocity_of.items() if v < RATE_PROTOCOL_MM_S)
    if not protocol or not slower:
        return ""
    velocity, slowest = slower[0]
    lines = []
    for label, flagged in (("default rule", False), ("flagged included", True)):
        pair = paired_figures(specimen_phis(settings[slowest][1], flagged_included=flagged),
                              specimen_phis(settings[protocol[0]][1], flagged_included=flagged),
                              is_base=False)
        n = pair["n_specimens"]
        if n < 2:
            lines.append(f"- {label}: {n} specimen{'' if n == 1 else 's'} at both, no interval")
            continue
        lines.append(f"- {label}: {pair['delta_phi_cv_deg']:+.2f}° [{pair['ci_low_deg']:+.2f}, "
                     f"{pair['ci_high_deg']:+.2f}] on {n} specimens, {pair['verdict']}")
    return (f"\nThe direct check: {slowest} ({velocity:g} mm/s) against {protocol[0]} (the "
            f"protocol's {RATE_PROTOCOL_MM_S:g} mm/s), φ_cv paired on the same specimens:\n\n"
            + "\n".join(lines) + "\n")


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
    """The settings no other setting of their law beats on both cost and |Delta phi_cv|:
    per law (each is read against its own base), from the cheapest up, each that is closer
    to the base than every cheaper one."""
    front = []
    if "lever" in table:
        # a combination is read against the protocol, not the base: no point of this front
        table = table[table["lever"] != COMBINATION_LEVER]
    laws = table["law"] if "law" in table else pd.Series("spring", index=table.index)
    for _, rows in table.groupby(laws, sort=False):
        best = math.inf
        for _, row in rows.sort_values("study_core_hours").iterrows():
            distance = abs(row["delta_phi_cv_deg"])
            if distance < best:
                front.append(row["setting"])
                best = distance
    return front


def pooled_paired_sd(table: pd.DataFrame, suffix: str = "") -> tuple[float, int]:
    """The SD of the paired differences pooled over every setting against the base
    (weighted by degrees of freedom), and those degrees of freedom; ``suffix`` "_all" for
    the flagged tests included. The stop rule's rows are left out: they read the base's
    own runs again, not another realisation of them."""
    n, sd = f"n_specimens{suffix}", f"sd_paired_deg{suffix}"
    is_base = table["setting"] == (table["base"] if "base" in table else BASE_SETTING)
    rows = table[~is_base & (table["lever"] != STOP_RULE_LEVER) & (table[n] >= 2)]
    dof = (rows[n] - 1).to_numpy(float)
    if not dof.sum():
        return math.nan, 0
    return float(math.sqrt((dof * rows[sd].to_numpy(float) ** 2).sum() / dof.sum())), int(dof.sum())


#: the chart's panel title of each law
LAW_TITLES = {"spring": "spring law", "hertz_mindlin": "Hertz/Mindlin"}
CHART_Y_DEG = (-4.0, 4.0)
CHART_LABEL_PT = 6.5


def chart_figure(table: pd.DataFrame):
    """Cost of the paper's whole study (core-hours, log axis) against Delta phi_cv with its
    95 % interval, one panel per law: the headline (the default rule) filled, the flagged
    tests included open and a little to the right, the headline's Pareto front joined and
    the +-0.5 degree margin shaded. Settings that cost about the same would bury each
    other's names, so each point carries a number and the names stand in a column on the
    panel's right, in the order of their points' heights; each names both specimen counts
    (default rule / flagged included)."""
    from matplotlib.figure import Figure
    from matplotlib.ticker import FuncFormatter, NullFormatter

    laws = table["law"] if "law" in table else pd.Series("spring", index=table.index)
    panels = list(dict.fromkeys(laws))
    axes_in, left_in, column_in = 3.6, 0.95, 1.9
    width = len(panels) * (axes_in + left_in + column_in)
    fig = Figure(figsize=(width, 5.0), dpi=110)
    axes = fig.subplots(1, len(panels), squeeze=False)[0]
    bottom, top = 0.11, 0.93
    fig.subplots_adjust(left=left_in / width, right=1 - column_in / width, bottom=bottom,
                        top=top, wspace=(left_in + column_in) / axes_in)
    margin = statistics.MARGIN_PROTOCOL_DEG
    has_combination = "lever" in table and (table["lever"] == COMBINATION_LEVER).any()
    # a stop rule that stops no test is its base's point again: left off, not drawn twice
    shown_rows = table
    if {"lever", "stops_before_15_mm"} <= set(table):
        shown_rows = table[~((table["lever"] == STOP_RULE_LEVER)
                             & (table["stops_before_15_mm"] == 0))]
    front = table.set_index("setting").loc[pareto_front(table)]
    front_laws = front["law"] if "law" in front else pd.Series("spring", index=front.index)
    low_deg, high_deg = CHART_Y_DEG
    for ax, law in zip(axes, panels):
        labelled = {True: "default rule (headline)", False: "flagged included (sensitivity)"}
        ax.axhspan(-margin, margin, color="0.9", zorder=0, label=f"±{margin:g}° margin")
        ax.axhline(0.0, color="0.5", lw=0.8)
        names = []
        rows = shown_rows[laws.loc[shown_rows.index] == law]
        for _, row in rows.sort_values("study_core_hours").iterrows():
            x = row["study_core_hours"]
            if not math.isfinite(x):
                continue
            anchor = None
            for filled, suffix, at in ((True, "", x), (False, "_all", x * 1.06)):
                y = row[f"delta_phi_cv_deg{suffix}"]
                if not math.isfinite(y):
                    continue
                style = ({"color": "C0"} if filled else {"color": "0.45", "mfc": "white"})
                low, high = row[f"ci_low_deg{suffix}"], row[f"ci_high_deg{suffix}"]
                if math.isfinite(low):
                    ax.errorbar(at, y, yerr=[[y - max(low, -10)], [min(high, 10) - y]],
                                fmt="o", capsize=3, lw=1, label=labelled.pop(filled, None),
                                **style)
                else:
                    ax.plot(at, y, "o", label=labelled.pop(filled, None), **style)
                anchor = anchor or (at, min(max(y, low_deg), high_deg))
            if anchor is not None:
                number = len(names) + 1
                ax.annotate(str(number), anchor, xytext=(4, 3), textcoords="offset points",
                            fontsize=CHART_LABEL_PT, color="C3")
                against = (f" against {row['base']}" if row.get("lever") == COMBINATION_LEVER
                           else "")
                names.append((anchor[1], f"{number}  {row['setting']}{against} "
                                         f"(n={row['n_specimens']}/{row['n_specimens_all']})"))
        line = front[front_laws == law].sort_values("study_core_hours")
        ax.plot(line["study_core_hours"], line["delta_phi_cv_deg"], "--", color="C3", lw=1,
                label="Pareto front of the headline")
        ax.set_xscale("log")
        ax.xaxis.set_major_formatter(FuncFormatter(lambda value, _: f"{value:g}"))
        ax.xaxis.set_minor_formatter(NullFormatter())
        ax.set_ylim(low_deg, high_deg)
        gap = 1.5 * CHART_LABEL_PT / 72 / (fig.get_figheight() * (top - bottom))
        heights = plots.spread_labels([(y - low_deg) / (high_deg - low_deg) for y, _ in names],
                                      gap, 0.01, 0.99)
        for (_, text), height in zip(names, heights):
            ax.text(1.03, height, text, transform=ax.transAxes, ha="left", va="center",
                    fontsize=CHART_LABEL_PT)
        ax.set_title(LAW_TITLES.get(law, law), fontsize=9)
        ax.set_xlabel("shears of the paper's whole study (core-hours, log)")
        ax.set_ylabel("Δφ_cv against the base or, for a combination,\nthe protocol (°), 95 % interval"
                      if has_combination else "Δφ_cv against the base (°), 95 % interval")
    axes[0].legend(fontsize=7, loc="lower left")
    return fig


def chart(table: pd.DataFrame, path: Path) -> Path:
    """The chart (chart_figure) saved as ``path``."""
    chart_figure(table).savefig(path)
    return path


# --------------------------------------------------------------------------- the study's budget

def shipped_variance_budget() -> Path:
    """The variance budget of the critical-state answer (bench/variance_budget.py)."""
    return paths.REPO_DIR / "docs" / "results" / "calibration" / "variance_budget.csv"


def study_budget(protocol_core_s: float, case, budget: pd.DataFrame) -> pd.DataFrame:
    """Per law and size of the paper's study under the protocol: the specimens that give
    phi_cv to +-0.5 degree (95 %) by the variance budget (its pooled SD across specimens,
    and at that SD's upper 95 % bound), the core seconds of a test (the protocol's measured
    1500-disc spring test, in proportion to atoms and steps) and the core-hours of the
    four loads on those specimens. One row per rule of the budget (the default rule, and
    the flagged tests included)."""
    one = cost.box_atoms(case, PAPER_SIZES[0])
    rows = []
    for _, rule in budget.iterrows():
        for law, steps in PAPER_LAW_STEPS.items():
            for size in PAPER_SIZES:
                core_s = protocol_core_s * steps * cost.box_atoms(case, size) / one
                for label, n in (("pooled SD", int(rule["specimens_for_0.5deg"])),
                                 ("its upper bound", int(rule["specimens_for_0.5deg_at_upper_sd"]))):
                    rows.append({"rule": rule["rule"], "sd_from": label, "law": law,
                                 "n_particles": size, "specimens": n, "core_s_per_test": core_s,
                                 "core_hours": n * PAPER_LOADS * core_s / 3600})
    return pd.DataFrame(rows)


def budget_markdown(budget: pd.DataFrame) -> str:
    """One row per law and size, a column pair (specimens, core-hours) per rule and SD,
    and the whole study's total."""
    names = {(strength.CRITICAL_STATE, "pooled SD"): "default rule",
             (strength.CRITICAL_STATE, "its upper bound"): "default rule, SD's upper bound",
             ("finished", "pooled SD"): "flagged included",
             ("finished", "its upper bound"): "flagged included, SD's upper bound"}
    table = budget.assign(column=[names.get((r, f), f"{r}, {f}")
                                  for r, f in zip(budget["rule"], budget["sd_from"])])
    rows = []
    for (law, size), group in table.groupby(["law", "n_particles"], sort=False):
        row = {"law": law, "discs": size,
               "core s a test": f"{group['core_s_per_test'].iloc[0]:.0f}"}
        for _, r in group.iterrows():
            row[f"{r['column']}: specimens, core-h"] = f"{r['specimens']}, {r['core_hours']:.1f}"
        rows.append(row)
    total = {"law": "the whole study", "discs": "", "core s a test": ""}
    for column, group in table.groupby("column", sort=False):
        total[f"{column}: specimens, core-h"] = f"–, {group['core_hours'].sum():.0f}"
    rows.append(total)
    return ("\nThe paper's study to ±0.5° (95 %) under the protocol, by the variance budget "
            "(docs/results/calibration/variance_budget.csv: it pools the specimens' spread "
            "over its series, so every law and size gets the same n), each test at the "
            f"protocol's measured cost in proportion to atoms and steps, {PAPER_LOADS} loads "
            "a specimen:\n\n" + markdown_table(pd.DataFrame(rows)) + "\n")


# --------------------------------------------------------------------------- the page

#: the half-width the combination's interval is sized for: half the 0.5 degree margin,
#: leaving the other half for a true difference (fixed in the plan)
COMBINATION_HALF_WIDTH_DEG = 0.25


def study_core_hours(table: pd.DataFrame, factor: float) -> pd.Series:
    """The whole study's core-hours under each setting: its cost of a test over its law's
    base's, times the unit (a 1500-disc spring test at the spring base, the base v15's
    measured cost) times the study's factor in that unit. Where the spring base has not
    run, the unit is another law's base cost over the steps that law needs
    (PAPER_LAW_STEPS), so that a law's table stands on its own runs."""
    core_s = dict(zip(table["setting"], table["core_s_per_test"]))
    if BASE_SETTING in core_s:
        unit = core_s[BASE_SETTING]
    else:
        first = table[table["setting"] == table["base"]].iloc[0]
        unit = first["core_s_per_test"] / PAPER_LAW_STEPS[first["law"]]
    # a test's cost is read against its law's base, also where its difference is read
    # against another reference (a combination's, against the protocol)
    laws = table["law"] if "law" in table else pd.Series("spring", index=table.index)
    cost_bases = [BASE_OF_LAW.get(law, b) for law, b in zip(laws, table["base"])]
    relative = [c / core_s.get(b, math.nan) for c, b in zip(table["core_s_per_test"], cost_bases)]
    return pd.Series(relative, index=table.index, dtype=float) * unit * factor / 3600


#: the calibration table's column that is the levers' fixed window
CALIBRATION_WINDOW_COLUMN = "tau_7.5_15_kpa"


def calibration_box_difference(windows: pd.DataFrame, base_tests: pd.DataFrame
                               ) -> statistics.PairedDifference:
    """The protocol in the calibration's own box, read from that study's table of long
    shears (its tau over the levers' 7.5-15 mm window), against the base on the same
    specimens, flagged included: the table keeps each test's window and not its series,
    so the study's stop rule cannot be replayed on it and there is no headline figure."""
    protocol = pd.DataFrame({"specimen": windows["specimen"].astype(str),
                             "sigma_kpa": windows["sigma_kpa"].astype(float),
                             "tau_cv_kpa": windows[CALIBRATION_WINDOW_COLUMN].astype(float)})
    phis = specimen_phis(protocol, flagged_included=True)
    return paired_on_common(phis, specimen_phis(base_tests, flagged_included=True))


def calibration_box_markdown(windows_path: Path, settings: dict[str, tuple[str, pd.DataFrame]]) -> str:
    """The line of the protocol in the calibration's box, where its table and the spring
    base are there."""
    if BASE_SETTING not in settings or not Path(windows_path).is_file():
        return ""
    diff = calibration_box_difference(pd.read_csv(windows_path), settings[BASE_SETTING][1])
    if diff.n < 2:
        return ""
    return (f"\nThe protocol in the calibration's own box (its long shears' {CALIBRATION_WINDOW_COLUMN} "
            f"at {' and '.join(f'{s:g}' for s in LOADS_KPA)} kPa, from {windows_path}; that table "
            "keeps no series, so only the sensitivity line, flagged included): against "
            f"{BASE_SETTING} on the same {diff.n} specimens {diff.mean:+.2f}° [95 %: "
            f"{diff.low:+.2f}, {diff.high:+.2f}], "
            f"{statistics.verdict(diff, statistics.MARGIN_PROTOCOL_DEG)}.\n")


def combination_markdown(settings: dict[str, tuple[str, pd.DataFrame]],
                         table: pd.DataFrame) -> str:
    """Each combination against its reference: Delta phi_cv with the 90 % paired interval
    of the equivalence test and its verdict, under the default rule and flagged included;
    its own paired SD and the n of a check to +-COMBINATION_HALF_WIDTH_DEG at that SD; and
    its cost against the reference's, and the whole study's under it."""
    text = ""
    rows = table.set_index("setting")
    for name, reference in REFERENCE_OF_COMBINATION.items():
        if name not in settings or reference not in settings:
            continue
        parts = []
        own, ref_row = rows.loc[name], rows.loc[reference]
        for label, flagged, suffix in (("under the default rule", False, ""),
                                       ("flagged included", True, "_all")):
            phis, ref = (specimen_phis(settings[name][1], flagged),
                         specimen_phis(settings[reference][1], flagged))
            diff = paired_on_common(phis, ref, level=EQUIVALENCE_LEVEL)
            if diff.n < 2:
                parts.append(f"{label}, {diff.n} paired specimen{'' if diff.n == 1 else 's'}: "
                             "no interval")
                continue
            n_check = statistics.specimens_for(diff.sd, COMBINATION_HALF_WIDTH_DEG)
            parts.append(
                f"{label}, {diff.n} specimens: {diff.mean:+.2f}°, 90 % interval "
                f"[{diff.low:+.2f}, {diff.high:+.2f}]°, "
                f"{own['verdict' + suffix]}; its paired SD "
                f"{diff.sd:.2f}° puts the check at n = {n_check}")
        text += (f"\nThe combination {name} against the protocol's own shears {reference} "
                 f"(equivalent when its 90 % interval lies inside "
                 f"±{statistics.MARGIN_PROTOCOL_DEG:g}°): " + "; ".join(parts) + ". "
                 f"A test costs {own['core_s_per_test']:.0f} core s against "
                 f"{ref_row['core_s_per_test']:.0f} ({own['core_s_per_test'] / ref_row['core_s_per_test']:.2f} "
                 f"of the protocol's), and the paper's whole study under it "
                 f"{own['study_core_hours']:.1f} core-hours against {ref_row['study_core_hours']:.1f} "
                 f"(the pours left out).\n")
    return text


def protocol_rows(table: pd.DataFrame) -> pd.DataFrame:
    """The protocol's row: its calibration shears cut at 15 mm where they were read, else
    its own shears among the levers (a combination's reference)."""
    rows = table[table["setting"] == PROTOCOL_SETTING]
    if not len(rows):
        rows = table[table["setting"].isin(list(REFERENCE_OF_COMBINATION.values()))].head(1)
    return rows


def freedom(dof: int) -> str:
    return f"{dof} degree{'' if dof == 1 else 's'} of freedom"


def page(run_dir: Path, sweep_file: Path, protocol: Path | None, command: str,
         variance_budget: Path | None = None, laws: tuple[str, ...] | None = None,
         only: tuple[str, ...] | None = None, calibration_windows: Path | None = None
         ) -> tuple[pd.DataFrame, pd.DataFrame, str, pd.DataFrame]:
    """The levers' table (with the whole study's cost and the Pareto front), the rate law
    fitted over the velocities, and their Markdown page, with the per-test table it was
    made from (``laws``, ``only``: only the settings of these laws, or of these names;
    ``calibration_windows``: the calibration's table of long shears, for the protocol read
    in its own box).
    The rate law is written where the spring law's velocity settings are among them."""
    settings, planned = collect(Path(run_dir), Path(sweep_file), protocol, laws, only)
    bases = [base for base in dict.fromkeys(BASE_OF_LAW.values()) if base in settings]
    if not bases:
        raise FileNotFoundError(f"{Path(run_dir)}: no law's base ({', '.join(BASE_OF_LAW.values())}) "
                                "has its tests there yet")
    table = lever_table(settings, BASE_SETTING)
    table["stops_before_15_mm"] = [int(np.isfinite(settings[name][1]["stop_mm"].to_numpy(float)).sum())
                                   for name in table["setting"]]
    # a stop rule that stops no test before the window's end reads the base's own window:
    # its difference is zero by construction, not a measured one. The same holds under one
    # rule when the tests it stops belong to no specimen the rule counts (a specimen counts
    # when both its loads do): every paired difference is then exactly zero, and a
    # zero-width interval is no measurement either
    stop_rule = table["lever"] == STOP_RULE_LEVER
    never = stop_rule & (table["stops_before_15_mm"] == 0)
    for suffix in ("", "_all"):
        unchanged = stop_rule & ~never & (table[f"delta_phi_cv_deg{suffix}"] == 0) & (
            (table[f"sd_paired_deg{suffix}"] == 0) | (table[f"n_specimens{suffix}"] == 1))
        for rows, wording in ((never, "stops no test before 15 mm"),
                              (unchanged, "stops no test of a counted specimen before 15 mm")):
            table.loc[rows, [f"ci_low_deg{suffix}", f"ci_high_deg{suffix}",
                             f"sd_paired_deg{suffix}"]] = math.nan
            table.loc[rows, f"verdict{suffix}"] = wording
    table = table.merge(stability_of(run_dir, sweep_file), on="setting", how="left")
    table = table.merge(setting_numbers(Path(sweep_file), list(table["setting"])),
                        on="setting", how="left")
    # the stop rule's rows are their base's own runs: their stability is that base's
    for base in bases:
        reread = table["setting"] == stop_rule_name(base)
        base_row = table.index[table["setting"] == base][0]
        for column in STABILITY_COLUMNS:
            if column in table:
                table.loc[reread, column] = table.at[base_row, column]
    parsed = sweep.load_sweep(sweep_file)
    factor = study_factor(sweep.variant_case(parsed.base, parsed.variants[0]))
    table["study_core_hours"] = study_core_hours(table, factor)
    front = set(pareto_front(table))
    table["pareto"] = table["setting"].isin(front)
    sd, dof = pooled_paired_sd(table)
    text = markdown(table, command, planned, planned_specimens(Path(sweep_file), planned))
    text += flagged_markdown(settings)
    n = statistics.specimens_for(sd, COMBINATION_HALF_WIDTH_DEG) if math.isfinite(sd) else None
    text += (f"\nThe whole study's cost is the cost of a test times {factor:.1f}: the paper's "
             f"{len(PAPER_SIZES)} sizes x {len(PAPER_LAW_STEPS)} laws x {PAPER_LOADS} loads, "
             "each test in proportion to its atoms and steps (Hertz/Mindlin at half the step), "
             "the pours left out. On the Pareto front (cheaper than every setting closer to "
             f"the base): {', '.join(s for s in table.sort_values('study_core_hours')['setting'] if s in front)}.\n")
    core_s = dict(zip(table["setting"], table["core_s_per_test"]))
    hm_base = BASE_OF_LAW["hertz_mindlin"]
    if BASE_SETTING in core_s and hm_base in core_s:
        ratio = core_s[hm_base] / core_s[BASE_SETTING]
        counted = sum(PAPER_LAW_STEPS.values())
        measured = counted - PAPER_LAW_STEPS["hertz_mindlin"] + ratio
        text += (f"\nMeasured in these runs, Hertz/Mindlin's base test costs {ratio:.1f} times "
                 f"the spring base's ({core_s[hm_base]:.0f} against {core_s[BASE_SETTING]:.0f} "
                 f"core s): {PAPER_LAW_STEPS['hertz_mindlin']:g} times the steps, and "
                 f"{ratio / PAPER_LAW_STEPS['hertz_mindlin']:.1f} times the cost of a step. The "
                 f"factor counts it at {PAPER_LAW_STEPS['hertz_mindlin']:g}, so with it at its "
                 f"measured cost (the distance law still at the spring law's) the whole study "
                 f"costs {measured / counted:.2f} times the figures here.\n")
    if BASE_SETTING not in set(table["setting"]):
        unit_base = table[table["setting"] == table["base"]].iloc[0]
        text += (f"\nThe spring base {BASE_SETTING} is not among these runs, so the unit of that "
                 f"cost is {unit_base['setting']}'s test over the "
                 f"{PAPER_LAW_STEPS[unit_base['law']]:g} times the steps its law needs.\n")
    protocol = protocol_rows(table)

    def protocol_side(specimens: int) -> str:
        if not len(protocol):
            return ""
        core_s = float(protocol["core_s_per_test"].iloc[0])
        return (f" Its protocol side alone is {specimens} x {len(LOADS_KPA)} tests at "
                f"{core_s:.0f} core s: {specimens * len(LOADS_KPA) * core_s / 3600:.0f} "
                "core-hours, the combination's own tests and the pours on top.")

    if n is not None:
        text += (f"\nThe SD of the paired differences, pooled over every setting against the "
                 f"base (the stop rule's rows aside): {sd:.2f}° ({freedom(dof)}). A "
                 f"combination measured against the protocol to ±{COMBINATION_HALF_WIDTH_DEG:g}° "
                 f"(95 %) needs n = {n} specimens at that SD." + protocol_side(n) + "\n")
    else:
        text += ("\nUnder the default rule no setting has two counted specimens paired with "
                 "counted base specimens, so the paired SD has no degrees of freedom.\n")
    sd_all, dof_all = pooled_paired_sd(table, "_all")
    if math.isfinite(sd_all):
        n_all = statistics.specimens_for(sd_all, COMBINATION_HALF_WIDTH_DEG)
        text += (f"\nSensitivity, flagged tests included: pooled paired SD {sd_all:.2f}° "
                 f"({freedom(dof_all)}), n = {n_all} specimens."
                 + protocol_side(n_all) + "\n")
    if calibration_windows is not None:
        text += calibration_box_markdown(calibration_windows, settings)
    text += combination_markdown(settings, table)
    fits = rate_law(settings)
    if any(lever == "shear velocity" and name != PROTOCOL_SETTING
           for name, (lever, _) in settings.items()):
        # the rate law is fitted over the velocity settings (the spring law's)
        text += rate_markdown(fits)
        text += slowest_check_markdown(settings)
    if variance_budget is not None and Path(variance_budget).is_file() and len(protocol):
        case = sweep.variant_case(parsed.base, parsed.variants[0])
        text += budget_markdown(study_budget(float(protocol["core_s_per_test"].iloc[0]), case,
                                             pd.read_csv(variance_budget)))
    return table, fits, text, tests_table(settings)
