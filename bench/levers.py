"""The levers' table: Delta phi_cv of every setting of a lever sweep against its base, paired
on the same packed specimens (docs/speed_accuracy.md, "The levers").

    python bench/levers.py runs/levers_cs [--protocol runs/calibration_long]
                           [--sweep sweeps/levers_cs.toml] [-o docs/results/speed_accuracy_cs]

For every variant folder of the sweep's output (RUN_DIR/<variant>/) that has tests, and
for the protocol's own shears (``--protocol``: the calibration shears, cut at 15 mm), per
test tau_cv is shearbox.window_mean over 7.5-15 mm, the window fixed in the plan; per
specimen phi_cv is fitted through the origin of its 100 and 400 kPa tau_cv; per setting
Delta phi_cv is the paired difference against the base variant over the specimens both
have (shearbox.reduction.statistics.paired_difference, 95 %), with the one wording of
statistics.verdict against the protocol margin of 0.5 degree. Cost per test: the measured
core seconds (compaction and shear, one rank each, on a machine that may be shared) and
the atom-steps (atoms x steps, independent of the machine).

Writes ``levers.csv`` (one row per setting: lever, setting, n_specimens,
delta_phi_cv_deg, ci_low_deg, ci_high_deg, verdict, core_s_per_test,
atom_steps_per_test, ...) and ``levers.md``. A setting whose runs are not all at 15 mm
enters with the specimens it has, and the page says how many.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox.io import rawfiles
from shearbox.storage import readers
from shearbox.reduction import analysis, statistics, window
from shearbox.studies import sweep
from shearbox.output.report import markdown_table

REPO = Path(__file__).resolve().parents[1]
#: the window of tau_cv, the same for every setting (fixed in the plan)
WINDOW_MM = (7.5, 15.0)
LOADS_KPA = (100.0, 400.0)
BASE_VARIANT = "v15"
#: the lever a variant belongs to, from the first key it overrides in this order
LEVER_OF_KEY = (("contact.kn_n_per_m", "contact stiffness"),
                ("shear.velocity_m_s", "shear velocity"),
                ("time.dt_s", "time-step ratio"),
                ("shear.damping_ratio", "damping ratio"),
                ("box.plate_mass_kg", "plate mass"))


def lever_of(variant: sweep.Variant) -> str:
    for key, lever in LEVER_OF_KEY:
        if key in variant.overrides:
            return lever
    return "base"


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


def lever_table(settings: dict[str, tuple[str, pd.DataFrame]], base: str) -> pd.DataFrame:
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
        "core s a test": table["core_s_per_test"].map(lambda x: f(x, ".0f")),
        "atom-steps a test": table["atom_steps_per_test"].map(lambda x: f(x, ".3g"))}))]
    return "\n".join(lines) + "\n"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="the sweep's output folder")
    parser.add_argument("--protocol", type=Path, default=None,
                        help="the protocol's run folder (its shears are cut at 15 mm)")
    parser.add_argument("--sweep", type=Path, default=REPO / "sweeps" / "levers_cs.toml")
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args()
    parsed = sweep.load_sweep(args.sweep)
    settings: dict[str, tuple[str, pd.DataFrame]] = {}
    for variant in parsed.variants:
        folder = args.run_dir / variant.name
        if (folder / "tests").is_dir():
            tests = test_rows(folder, variant.name)
            if len(tests):
                settings[variant.name] = (lever_of(variant), tests)
    if args.protocol is not None:
        settings["protocol"] = ("shear velocity", test_rows(args.protocol, "protocol"))
    if BASE_VARIANT not in settings:
        raise SystemExit(f"{args.run_dir / BASE_VARIANT}: the base's tests are not there yet")
    table = lever_table(settings, BASE_VARIANT)
    command = " ".join(["python bench/levers.py", str(args.run_dir)]
                       + ([f"--protocol {args.protocol}"] if args.protocol else [])
                       + ([f"-o {args.output}"] if args.output else []))
    text = markdown(table, command, [v.name for v in parsed.variants])
    print(text)
    if args.output:
        args.output.mkdir(parents=True, exist_ok=True)
        table.to_csv(args.output / "levers.csv", index=False, float_format="%.6g")
        (args.output / "levers.md").write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
