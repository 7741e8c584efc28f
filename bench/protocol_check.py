"""The fast protocol checked at full size (issue 5, part 2).

docs/speed_accuracy.md chose a fast protocol on 300 discs, where the seed spread (2-4 deg)
hides a 0.5 deg error. This script runs one full-size load pair of the paper's study,
1500 discs (seed 1, the specimen of cases/maru2019_fast.toml), 100 and 400 kPa, 3 mm of
shear, under each protocol on the same packed specimen (Delta t as a ratio of
sqrt(m_min/k_n) = 9.12e-7 s):

* ``paper``          the paper-faithful protocol: dt 1e-6 s (ratio 1.10), 1 mm/s;
* ``reference_044``  1 mm/s at dt 4e-7 s (ratio 0.44), where the loaded specimen comes to
  rest: the converged reference (the costliest run: 7.5 M steps a test);
* ``study``, ``study_v5``, ``study_v30``  dt 4e-7 s at 15 (docs/results), 5 and 30 mm/s;
* ``spring075_v5``, ``spring075_v15``  the spring law's full-size limit, ratio 0.75;
* ``fast``, ``reference``  ratio 0.8 (stable on 300 discs, creeps at full size), 30 and 1 mm/s;
* ``hertz_study``, ``hertz04_v15``  Hertz/Mindlin at 15 mm/s, ratio 0.22 (docs/results)
  and 0.4 (its full-size limit).

    .venv/bin/python bench/protocol_check.py --out runs/protocol_check

Resumable (finished variants cost nothing); ``--only NAME ...`` runs a subset and
``--report`` only tabulates. ``--specimens-from DIR`` takes the packed specimen from an
earlier run folder when its packing deck is the same (saves the 10 min of packing).
It prints, and writes to OUT/protocol_check.md, phi and tau_f of every protocol with their
deviations from ``reference_044`` and from ``paper`` (same law only), and the cost of each
(LAMMPS wall seconds and atom-steps of the two tests) with the speed-up; the spring law's
curves go to docs/figures/protocol_check.png.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import pandas as pd

from shearbox import sweep
from shearbox.report import markdown_table
from shearbox.sweep import Variant

ROOT = Path(__file__).resolve().parent.parent
SWEEP = ROOT / "sweeps" / "protocol_check.toml"
BASE = sweep.load_sweep(SWEEP).base          # cases/maru2019_fast.toml
FIGURE = ROOT / "docs" / "figures" / "protocol_check.png"
LOADS = ["100 kPa", "400 kPa"]
# the protocols every other is measured against: the paper's own, and 1 mm/s at a step
# where the full-size specimen comes to rest under load (the paper's turned out to creep)
REFERENCES = ("reference_044", "paper")


def variants() -> list[Variant]:
    """The variants, as data in sweeps/protocol_check.toml (`shearbox sweep` runs the same file)."""
    return sweep.load_sweep(SWEEP).variants


def compare(table: pd.DataFrame) -> pd.DataFrame:
    """One row per protocol: phi, tau_f at each load, their deviations from the
    reference and the paper protocols, cost and speed-up against each."""
    by_name = {}
    for _, r in table.iterrows():
        r = r.copy()
        taus = [c for c in table.columns if c.startswith("tau_peak_")]
        if not bool(r["complete"]) or r[taus].isna().any():
            # a fit over fewer loads than the others' is not the same phi
            r["phi_origin_deg"] = r["phi_residual_deg"] = math.nan
        by_name[r["variant"]] = r
    taus = [c for c in table.columns if c.startswith("tau_peak_")]
    rows = []
    for name, r in by_name.items():
        row = {"protocol": name, "law": r["law"], "dt_s": r["dt_s"], "dt_ratio": r["dt_ratio"],
               "velocity_mm_s": 1e3 * r["velocity_m_s"], "wall_s": r["wall_s"],
               "atom_steps": r["atom_steps"], "phi_deg": r["phi_origin_deg"],
               "phi_res_deg": r.get("phi_residual_deg", math.nan),
               "I_max": r["inertial_number_max"], "stable": bool(r["stable"]),
               "complete": bool(r["complete"]),
               "chatter_share": r.get("chatter_share", math.nan),
               "energy_ratio": r.get("energy_ratio", math.nan)}
        for c in taus:
            row[c.replace("tau_peak_", "tau_f_")] = r[c]
        for ref in REFERENCES:
            if ref not in by_name or by_name[ref]["law"] != r["law"]:
                continue   # a deviation is measured within one law
            base = by_name[ref]
            row[f"dphi_vs_{ref}_deg"] = r["phi_origin_deg"] - base["phi_origin_deg"]
            row[f"dphi_res_vs_{ref}_deg"] = (r.get("phi_residual_deg", math.nan)
                                             - base.get("phi_residual_deg", math.nan))
            for c in taus:
                row[f"dtau_{c[len('tau_peak_'):]}_vs_{ref}_pct"] = 100 * (r[c] / base[c] - 1)
            row[f"speedup_wall_vs_{ref}"] = base["wall_s"] / r["wall_s"]
            row[f"speedup_atom_steps_vs_{ref}"] = base["atom_steps"] / r["atom_steps"]
        rows.append(row)
    return pd.DataFrame(rows)


def _f(x, fmt):
    return "–" if not (isinstance(x, (int, float)) and math.isfinite(x)) else format(x, fmt)


def markdown(cmp: pd.DataFrame) -> str:
    rows = []
    for _, r in cmp.iterrows():
        row = {"protocol": r["protocol"], "law": r["law"], "dt (s)": _f(r["dt_s"], ".3g"),
               "dt ratio": _f(r["dt_ratio"], ".2f"), "V (mm/s)": _f(r["velocity_mm_s"], "g"),
               "wall (s)": _f(r["wall_s"], ".0f"), "atom-steps": _f(r["atom_steps"], ".3g"),
               "τ_f 100 kPa (kPa)": _f(r.get("tau_f_100kpa", math.nan), ".1f"),
               "τ_f 400 kPa (kPa)": _f(r.get("tau_f_400kpa", math.nan), ".1f"),
               "φ (°)": _f(r["phi_deg"], ".2f"), "φ_res (°)": _f(r["phi_res_deg"], ".2f")}
        for ref in REFERENCES:
            row[f"Δφ vs {ref} (°)"] = _f(r.get(f"dphi_vs_{ref}_deg", math.nan), "+.2f")
            row[f"speed-up vs {ref} (atom-steps)"] = _f(
                r.get(f"speedup_atom_steps_vs_{ref}", math.nan), ".1f")
        row["I (100 kPa)"] = _f(r["I_max"], ".1e")
        row["stable"] = "yes" if r["stable"] else "**no**"
        row["complete"] = "yes" if r["complete"] else "**no**"
        rows.append(row)
    return markdown_table(pd.DataFrame(rows)) + "\n"


# the curves drawn, and how: the creep-free spring protocols, the paper's, and ratio 0.8
CURVES = {
    "reference_044": ("k", "-", 1.6), "study_v5": ("tab:green", "-", 1.0),
    "study": ("tab:blue", "-", 1.0), "study_v30": ("tab:purple", "-", 1.0),
    "spring075_v5": ("tab:olive", "--", 1.0), "spring075_v15": ("tab:cyan", "--", 1.0),
    "paper": ("tab:red", "-", 1.0), "fast": ("tab:grey", ":", 1.0),
}


def chart(out_dir: Path, path: Path = FIGURE) -> None:
    """The smoothed tau-displacement curves of the spring protocols, one panel per load."""
    import warnings

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shearbox import analysis

    fig, axes = plt.subplots(1, len(LOADS), figsize=(11, 4.4), dpi=100, sharex=True)
    for name, (colour, style, width) in CURVES.items():
        folder = out_dir / name
        if not (folder / "tests").is_dir():
            continue
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            run = analysis.analyze_run(folder)
        for ax, load in zip(axes, LOADS):
            kpa = float(load.split()[0])
            rows = run.results[run.results["sigma_kpa"].round(6) == kpa]
            for test_id in rows["test_id"]:
                curve = run.curves[test_id]
                ax.plot(curve["disp_mm"], curve["tau_smooth_kpa"], color=colour, ls=style,
                        lw=width, label=name)
    for ax, load in zip(axes, LOADS):
        ax.set_title(f"1500 discs, spring, {load}", fontsize=9)
        ax.set_xlabel("shear displacement (mm)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("τ, moving median over 0.25 mm (kPa)")
    axes[0].legend(fontsize=7, ncol=2)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


def main(argv=None) -> int:
    args = sweep.variant_script_arguments(__doc__, "runs/protocol_check").parse_args(argv)
    every = variants()
    chosen = [v for v in every if not args.only or v.name in args.only]
    table = sweep.sweep_table(BASE, every, chosen, args.out, jobs=args.jobs,
                              report_only=args.report, specimens_from=args.specimens_from)
    if not len(table):
        print("nothing run yet")
        return 1
    cmp = compare(table)
    cmp.to_csv(args.out / "protocol_check.csv", index=False)
    (args.out / "protocol_check.md").write_text(markdown(cmp))
    chart(args.out)
    pd.set_option("display.width", 250)
    print(cmp.T.to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
