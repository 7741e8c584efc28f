"""The fast protocol checked at full size (issue 5, part 2).

docs/speed_accuracy.md chose a fast protocol on 300 discs, where the seed spread (2-4 deg)
hides a 0.5 deg error. This script runs one full-size load pair of the paper's study,
1500 discs (seed 1, the specimen of cases/maru2019_fast.toml), `spring`, 100 and 400 kPa,
3 mm of shear, under each protocol on the same packed specimen:

* ``paper``      the paper-faithful protocol: dt 1e-6 s (ratio 1.10), 1 mm/s;
* ``reference``  1 mm/s at the largest stable step, dt 7.3e-7 s (ratio 0.8);
* ``fast``       the recommended fast protocol: dt 7.3e-7 s, 30 mm/s;
* ``study``      the protocol of docs/results (dt 4e-7 s, ratio 0.44, 15 mm/s);
* ``study_v30``  the same step at 30 mm/s;
* ``reference_044`` 1 mm/s at that step, at 100 kPa only (the costliest run: 7.5 M steps).

    .venv/bin/python bench/protocol_check.py --out runs/protocol_check

Resumable (finished variants cost nothing); ``--only NAME ...`` runs a subset and
``--report`` only tabulates. ``--specimens-from DIR`` takes the packed specimen from an
earlier run folder when its packing deck is the same (saves the 10 min of packing).
It prints, and writes to OUT/protocol_check.md, phi and tau_f of every protocol with their
deviations from ``reference`` and from ``paper``, and the cost of each (LAMMPS wall
seconds and atom-steps of the two tests) with the speed-up; the curves of every protocol go
to docs/figures/protocol_check.png.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pandas as pd

from shearbox import sweep
from shearbox.report import markdown_table
from shearbox.sweep import Variant

ROOT = Path(__file__).resolve().parent.parent
BASE = ROOT / "cases" / "maru2019_fast.toml"
FIGURE = ROOT / "docs" / "figures" / "protocol_check.png"
LOADS = ["100 kPa", "400 kPa"]
DT_STABLE = 7.3e-7   # dt / sqrt(m_min/kn) = 0.8 for 2 mm discs of 1 cm (docs/stability.md)


def variants() -> list[Variant]:
    pair = {"study.laws": ["spring"], "study.normal_stresses_pa": LOADS}
    return [
        Variant("fast", {**pair, "time.dt_s": DT_STABLE, "shear.velocity_m_s": 0.03},
                "recommended fast protocol: dt ratio 0.8, 30 mm/s"),
        Variant("reference", {**pair, "time.dt_s": DT_STABLE, "shear.velocity_m_s": 0.001},
                "stable reference: dt ratio 0.8, 1 mm/s"),
        Variant("paper", {**pair, "time.dt_s": 1e-6, "shear.velocity_m_s": 0.001},
                "paper-faithful: dt 1e-6 s (ratio 1.10), 1 mm/s"),
        Variant("study", pair, "the protocol of docs/results: dt 4e-7 s, 15 mm/s"),
        Variant("study_v30", {**pair, "shear.velocity_m_s": 0.03},
                "dt 4e-7 s (ratio 0.44), 30 mm/s"),
        # the paper's 1 mm/s at a step that lets the full-size specimen come to rest
        # (ratio 0.44, bench/creep_limit.py); 100 kPa only, for lack of compute
        Variant("reference_044", {**pair, "study.normal_stresses_pa": LOADS[:1],
                                  "shear.velocity_m_s": 0.001},
                "creep-free reference: dt 4e-7 s (ratio 0.44), 1 mm/s, 100 kPa only"),
    ]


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
        row = {"protocol": name, "dt_s": r["dt_s"], "dt_ratio": r["dt_ratio"],
               "velocity_mm_s": 1e3 * r["velocity_m_s"], "wall_s": r["wall_s"],
               "atom_steps": r["atom_steps"], "phi_deg": r["phi_origin_deg"],
               "phi_res_deg": r.get("phi_residual_deg", math.nan),
               "I_max": r["inertial_number_max"], "stable": bool(r["stable"]),
               "complete": bool(r["complete"]),
               "chatter_share": r.get("chatter_share", math.nan),
               "energy_ratio": r.get("energy_ratio", math.nan)}
        for c in taus:
            row[c.replace("tau_peak_", "tau_f_")] = r[c]
        for ref in ("reference", "paper"):
            if ref not in by_name:
                continue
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
        row = {"protocol": r["protocol"], "dt (s)": _f(r["dt_s"], ".2g"),
               "dt ratio": _f(r["dt_ratio"], ".2f"), "V (mm/s)": _f(r["velocity_mm_s"], "g"),
               "wall (s)": _f(r["wall_s"], ".0f"), "atom-steps": _f(r["atom_steps"], ".3g"),
               "τ_f 100 kPa (kPa)": _f(r.get("tau_f_100kpa", math.nan), ".1f"),
               "τ_f 400 kPa (kPa)": _f(r.get("tau_f_400kpa", math.nan), ".1f"),
               "φ (°)": _f(r["phi_deg"], ".2f"), "φ_res (°)": _f(r["phi_res_deg"], ".2f")}
        for ref in ("reference", "paper"):
            row[f"Δφ vs {ref} (°)"] = _f(r.get(f"dphi_vs_{ref}_deg", math.nan), "+.2f")
            row[f"speed-up vs {ref} (atom-steps)"] = _f(
                r.get(f"speedup_atom_steps_vs_{ref}", math.nan), ".1f")
        row["I (100 kPa)"] = _f(r["I_max"], ".1e")
        row["stable"] = "yes" if r["stable"] else "**no**"
        row["complete"] = "yes" if r["complete"] else "**no**"
        rows.append(row)
    return markdown_table(pd.DataFrame(rows)) + "\n"


def chart(out_dir: Path, names: list[str], path: Path = FIGURE) -> None:
    """The smoothed tau-displacement curves of every protocol, one panel per load."""
    import warnings

    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from shearbox import analysis

    fig, axes = plt.subplots(1, len(LOADS), figsize=(11, 4.2), dpi=100, sharex=True)
    colours = dict(zip(names, ("tab:green", "k", "tab:red", "tab:blue", "tab:purple", "tab:orange")))
    for name in names:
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
                ax.plot(curve["disp_mm"], curve["tau_smooth_kpa"], color=colours.get(name),
                        lw=1.0, label=name)
    for ax, load in zip(axes, LOADS):
        ax.set_title(f"1500 discs, spring, {load}", fontsize=9)
        ax.set_xlabel("shear displacement (mm)")
        ax.grid(alpha=0.3)
    axes[0].set_ylabel("τ, moving median over 0.25 mm (kPa)")
    axes[0].legend(fontsize=8)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", type=Path, default=Path("runs/protocol_check"))
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", nargs="*", help="protocol names to run (default: all)")
    ap.add_argument("--report", action="store_true", help="no running: table only")
    ap.add_argument("--specimens-from", type=Path, default=None,
                    help="a run folder whose packed specimen n1500-s1 is reused if its "
                         "packing deck matches")
    args = ap.parse_args(argv)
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
    chart(args.out, [v.name for v in every])
    pd.set_option("display.width", 250)
    print(cmp.T.to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
