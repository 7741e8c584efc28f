"""The paper's whole study in one run, against the hour (docs/speed_accuracy.md, "The
hour, measured"): per law and size, what its tests cost and their φ_cv, beside the study
protocol's φ_cv on the same specimens (read from the protocol's results.csv, as its
reports committed them).

φ_cv of a specimen is the library's one rule (statistics.specimen_phis on τ_cv, through
the origin over every load): under the default rule (the stop rule met, or admitted at
the hard limit) and with the flagged tests included (every test that reached the hard
limit). One specimen gives a reading, not an interval, and the page draws no verdict."""

from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from shearbox.reduction import analysis, statistics
from shearbox.storage import runfolder
from shearbox.studies import sweep

#: the two readings of each specimen: (label, statistics.usable's admit)
READINGS = (("default rule", "critical_state"), ("flagged included", "finished"))
KEYS = ["law", "n_particles"]


def specimen_readings(results: pd.DataFrame) -> pd.DataFrame:
    """φ_cv per law, size and specimen under each reading (columns ``phi_cv_<admit>``)."""
    merged = None
    for _, admit in READINGS:
        phis, _ = statistics.specimen_phis(results, by=KEYS, value="tau_cv_kpa", admit=admit)
        phis = phis[KEYS + ["specimen", "phi_deg"]].rename(columns={"phi_deg": f"phi_cv_{admit}"})
        merged = phis if merged is None else merged.merge(phis, on=KEYS + ["specimen"], how="outer")
    return merged


def summary(results: pd.DataFrame, costs: pd.DataFrame, protocol: pd.DataFrame) -> pd.DataFrame:
    """One row per law and size: tests and tests complete, core seconds and atom-steps a
    complete test (compaction and shear) and the core seconds of all its tests so far, φ_cv of this run's specimens under each reading, and the
    protocol's φ_cv on those specimens. ``costs``: sweep.test_costs rows (test_id,
    compact_wall_s, shear_wall_s, atom_steps)."""
    tests = results.merge(costs[["test_id", "compact_wall_s", "shear_wall_s", "atom_steps"]],
                          on="test_id", how="left")
    tests["core_s"] = tests["compact_wall_s"] + tests["shear_wall_s"]
    mine, theirs = specimen_readings(results), specimen_readings(protocol)
    rows = []
    for (law, size), group in tests.groupby(KEYS, sort=False):
        complete = group[group["complete"].astype(bool)]
        row = {"law": law, "n_particles": int(size), "tests": len(group),
               "tests_complete": len(complete),
               "core_s_per_test": float(complete["core_s"].mean()) if len(complete) else math.nan,
               "atom_steps_per_test": (float(complete["atom_steps"].mean()) if len(complete)
                                       else math.nan),
               "core_s_all": float(group["core_s"].fillna(0.0).sum())}
        specimens = sorted(statistics.specimen_key(group).unique())
        for source, prefix in ((mine, ""), (theirs, "protocol_")):
            own = source[(source["law"] == law) & (source["n_particles"] == size)
                         & source["specimen"].isin(specimens)]
            for _, admit in READINGS:
                values = own[f"phi_cv_{admit}"].dropna()
                row[f"{prefix}phi_cv_{admit}_deg"] = float(values.mean()) if len(values) else math.nan
        rows.append(row)
    return pd.DataFrame(rows)


def pour_core_s(run_dir: Path) -> float:
    """The pours' LAMMPS seconds (every specimen of the run)."""
    total = 0.0
    for folder in sorted(runfolder.specimens_dir(run_dir).glob("*")):
        total += float(runfolder.read_status(folder, runfolder.SPECIMEN_STAGES).wall_s.get("pack", 0.0))
    return total


def _number(value: float, spec: str) -> str:
    return "–" if not math.isfinite(value) else format(value, spec)


def _deg(value: float) -> str:
    return _number(value, ".2f")


def markdown(table: pd.DataFrame, pours_s: float, command: str) -> str:
    expected = int(table["tests"].sum())
    done = int(table["tests_complete"].sum())
    tests_s = float(table["core_s_all"].sum())
    lines = [f"`{command}`", ""]
    if done < expected:
        lines += [f"**Partial**: {done} of {expected} tests sheared to their end.", ""]
    lines += ["| law | discs | tests | core s a test | atom-steps a test | φ_cv, default rule (°) "
              "| φ_cv, flagged included (°) | the protocol's φ_cv on these specimens, default "
              "rule / flagged included (°) |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for _, r in table.iterrows():
        lines.append(
            f"| {r['law']} | {r['n_particles']} | {r['tests_complete']} of {r['tests']} "
            f"| {_number(r['core_s_per_test'], '.0f')} | {_number(r['atom_steps_per_test'], '.3g')} "
            f"| {_deg(r['phi_cv_critical_state_deg'])} | {_deg(r['phi_cv_finished_deg'])} "
            f"| {_deg(r['protocol_phi_cv_critical_state_deg'])} / "
            f"{_deg(r['protocol_phi_cv_finished_deg'])} |")
    lines += ["", f"LAMMPS core seconds so far: {tests_s:.0f} for the tests and {pours_s:.0f} for the "
              f"pours, {(tests_s + pours_s) / 3600:.2f} core-hours; on two cores that is at "
              f"least {(tests_s + pours_s) / 7200:.2f} hours of wall time. One specimen a law "
              "and size: a reading, no interval and no verdict.", ""]
    return "\n".join(lines)


def page(run_dir: Path, protocol_files: list[Path], command: str) -> tuple[pd.DataFrame, str]:
    results = analysis.analyze_run(Path(run_dir)).results
    protocol = pd.concat([pd.read_csv(p) for p in protocol_files], ignore_index=True)
    table = summary(results, sweep.test_costs(Path(run_dir)), protocol)
    return table, markdown(table, pour_core_s(run_dir), command)
