"""The levers' settings before they run: for every variant of a sweep (default
sweeps/levers_cs.toml) and for the protocol itself (cases/calibration_long.toml, cut at
the levers' 15 mm), the dimensionless numbers that say whether the setting should move
phi_cv (shearbox.physics.regimes: the inertial number I, the stiffness number kappa, the damping
number 2 h I sqrt(kappa), at the smallest and largest load) and the atom-steps of one
test, with their ratio to the protocol's.

    python bench/lever_settings.py [SWEEP.toml] [-o docs/results/speed_accuracy_cs]

Writes ``lever_settings.csv`` and ``lever_settings.md`` with ``-o``. Nothing is run: the
figures come from the case files alone.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from shearbox import paths
from shearbox.physics import laws, regimes
from shearbox.model import cost
from shearbox.studies import sweep
from shearbox.studies.pages import write_page
from shearbox.model.case import load_case
from shearbox.output.report import markdown_table

REPO = paths.REPO_DIR
PROTOCOL = REPO / "cases" / "calibration_long.toml"
LEVER_SHEAR_M = 0.015


def figures(name: str, note: str, case, shear_m: float) -> dict:
    m = case.model
    loads = sorted(m.study.normal_stresses_pa)
    row = {"setting": name, "note": note,
           "velocity_mm_s": m.shear.velocity_m_s * 1e3, "dt_s": m.time.dt_s,
           "kn_n_per_m": m.contact.kn_n_per_m, "damping_ratio": m.shear.damping_ratio}
    for sigma in (loads[0], loads[-1]):
        kpa = f"{sigma / 1e3:g}kpa"
        inertial = regimes.inertial_number(m.shear.velocity_m_s, case.d50_m,
                                           m.particles.density_kg_m3, sigma)
        # under power15 the stiffness a contact has at this load: its tangent stiffness at
        # the working force sigma d50 t
        force = sigma * case.d50_m * m.particles.thickness_m
        kn = laws.tangent_stiffness(m.contact.kn_n_per_m, m.contact.normal_reading, force)
        kappa = regimes.stiffness_number(kn, sigma, m.particles.thickness_m)
        row[f"inertial_{kpa}"] = inertial
        row[f"kappa_{kpa}"] = kappa
        row[f"damping_number_{kpa}"] = regimes.damping_number(m.shear.damping_ratio,
                                                              inertial, kappa)
    tests = len(m.study.laws) * len(m.study.seeds) * len(m.study.normal_stresses_pa)
    row["atom_steps_per_test"] = cost.study_atom_steps(case, shear_m=shear_m) / tests
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("sweep_file", nargs="?", type=Path,
                        default=REPO / "sweeps" / "levers_cs.toml")
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args(argv)
    parsed = sweep.load_sweep(args.sweep_file)
    base_path = parsed.base
    rows = [figures("protocol (calibration_long, first 15 mm)", "5 mm/s, the study's settings",
                    load_case(PROTOCOL), LEVER_SHEAR_M)]
    for variant in parsed.variants:
        rows.append(figures(variant.name, variant.note, sweep.variant_case(base_path, variant),
                            LEVER_SHEAR_M))
    table = pd.DataFrame(rows)
    table["cost_vs_protocol"] = table["atom_steps_per_test"] / table["atom_steps_per_test"].iloc[0]
    shown = pd.DataFrame({
        "setting": table["setting"], "note": table["note"],
        "I at 100 kPa": table["inertial_100kpa"].map("{:.2g}".format),
        "κ at 100 / 400 kPa": [f"{a:.2g} / {b:.2g}" for a, b in
                               zip(table["kappa_100kpa"], table["kappa_400kpa"])],
        "2hI√κ at 100 kPa": table["damping_number_100kpa"].map("{:.2g}".format),
        "atom-steps a test": table["atom_steps_per_test"].map("{:.3g}".format),
        "cost / protocol's": table["cost_vs_protocol"].map("{:.2f}".format)})
    command = "python bench/lever_settings.py" + (f" -o {args.output}" if args.output else "")
    text = (f"`{command}` (from the case files; nothing run; atom-steps: the compaction to "
            "its time limit and the shear to 15 mm)\n\n" + markdown_table(shown) + "\n")
    print(text)
    write_page(args.output, "lever_settings.csv", table, "lever_settings.md", text)
    return 0

