"""Speed against accuracy (issue 5, part 2) and the quasi-static check (part 4).

One command runs every variant of cases/quick.toml (300 discs, 6 cm box, 100 and
200 kPa, 2 mm of shear, one seed, one packed specimen shared by all) and writes the
sweep table, the chart and the figures quoted in docs/speed_accuracy.md:

    .venv/bin/python bench/speed_accuracy.py --out runs/speed_accuracy --jobs 1

Resumable: finished variants are not rerun. ``--only NAME ...`` runs a subset;
``--report`` only rebuilds the table and chart from what is on disk.
What varies: shear velocity (1, 3, 10, 30 mm/s), time step (as dt / sqrt(m_min/kn):
1.1 = the paper's 1e-6 s, 0.8, 0.44), stiffness scaling (kn, ks x 0.1, dt x sqrt(10)),
output frequency, compaction (settling) criteria. The paper-faithful protocol (dt 1e-6 s,
1 mm/s, ``ref_paper``) failed the stability checks (docs/stability.md), so the reference
is 1 mm/s at the largest time step that passed them for both laws, dt ratio 0.8
(``ref_fine``).
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import pandas as pd

from shearbox import cost, laws, sweep
from shearbox.sweep import Variant

SWEEP = Path(__file__).resolve().parent.parent / "sweeps" / "speed_accuracy.toml"
BASE = sweep.load_sweep(SWEEP).base          # cases/quick.toml
LAWS = sweep.load_sweep(SWEEP).variants[0].overrides["study.laws"]   # [common] of the file


def variants() -> list[Variant]:
    """The variants, as data in sweeps/speed_accuracy.toml (`shearbox sweep` runs the same file)."""
    return sweep.load_sweep(SWEEP).variants


REFERENCE = "ref_fine"
FIGURE = Path(__file__).resolve().parent.parent / "docs" / "figures" / "speed_accuracy.png"


def deviations(table: pd.DataFrame, reference: str = REFERENCE) -> pd.DataFrame:
    """Per (variant, law): phi, tau_f and their deviations from the reference variant of
    the same law, the cost and its speed-up (reference wall s / wall s, and atom-steps)."""
    rows = []
    tau_cols = [c for c in table.columns if c.startswith("tau_peak_")]
    for law, group in table.groupby("law"):
        ref = group[group["variant"] == reference]
        if not len(ref):
            continue
        ref = ref.iloc[0]
        for _, r in group.iterrows():
            row = {"variant": r["variant"], "law": law, "dt_ratio": r["dt_ratio"],
                   "velocity_mm_s": 1e3 * r["velocity_m_s"], "kn_n_per_m": r["kn_n_per_m"],
                   "record_every_steps": r["record_every_steps"], "wall_s": r["wall_s"],
                   "atom_steps": r["atom_steps"], "phi_deg": r["phi_origin_deg"],
                   "dphi_deg": r["phi_origin_deg"] - ref["phi_origin_deg"],
                   "phi_res_deg": r.get("phi_residual_deg", math.nan),
                   "dphi_res_deg": r.get("phi_residual_deg", math.nan) - ref.get("phi_residual_deg", math.nan),
                   "speedup_wall": ref["wall_s"] / r["wall_s"],
                   "speedup_atom_steps": ref["atom_steps"] / r["atom_steps"],
                   "I_max": r["inertial_number_max"], "stable": r["stable"],
                   "chatter_share": r.get("chatter_share", math.nan),
                   "energy_ratio": r.get("energy_ratio", math.nan)}
            for c in tau_cols:
                row["d" + c.replace("tau_peak_", "tau_") + "_pct"] = 100 * (r[c] / ref[c] - 1)
            rows.append(row)
    return pd.DataFrame(rows)


def chart(dev: pd.DataFrame, path: Path = FIGURE) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(9, 5.5), dpi=100)
    for (law, g), colour in zip(dev.groupby("law"), ("tab:orange", "tab:blue", "tab:green")):
        g = g.sort_values("wall_s")
        ok = g["stable"].astype(bool)
        ax.scatter(g.loc[ok, "wall_s"], g.loc[ok, "dphi_deg"].abs(), label=f"{law} (stable)",
                   color=colour, s=40, marker="o")
        ax.scatter(g.loc[~ok, "wall_s"], g.loc[~ok, "dphi_deg"].abs(),
                   label=f"{law} (not stable: a check failed, or dt beyond the full-size map)",
                   color=colour, s=55, marker="x")
        for _, r in g.iterrows():
            ax.annotate(r["variant"], (r["wall_s"], abs(r["dphi_deg"])), fontsize=6,
                        xytext=(3, 2), textcoords="offset points", color=colour)
    ax.axhline(0.5, color="k", ls="--", lw=0.8)
    ax.text(ax.get_xlim()[0], 0.52, " 0.5 deg target", fontsize=8)
    ax.set_xscale("log")
    ax.set_xlabel("wall time of the variant's 2 tests of this law, LAMMPS compaction + shear (s)")
    ax.set_ylabel(f"|phi - phi({REFERENCE})| (deg), phi through the origin")
    ax.set_title("Speed against accuracy: 300 discs, 100 + 200 kPa, 2 mm of shear, one seed",
                 fontsize=9)
    ax.legend()
    ax.grid(alpha=0.3, which="both")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


#: the protocols whose full-study cost is estimated (throughput: measured, per law)
PROTOCOLS = {
    "paper-faithful (dt 1e-6 s, 1 mm/s)": {"dt_s": 1e-6, "velocity_m_s": 1e-3,
                                           "throughput_from": "ref_fine"},
    "stable reference (dt 7.3e-7 s, 1 mm/s)": {"dt_s": 7.3e-7, "velocity_m_s": 1e-3,
                                               "throughput_from": "ref_fine"},
    "fast (dt 7.3e-7 s, 30 mm/s)": {"dt_s": 7.3e-7, "velocity_m_s": 3e-2,
                                    "throughput_from": "v30_dt0.8"},
}


#: the paper's study whose cost is estimated, and the shear length the estimate assumes
PAPER_CASE = Path(__file__).resolve().parent.parent / "cases" / "maru2019.toml"
PAPER_SHEAR_M = 0.010


def full_study_cost(table: pd.DataFrame, protocols: dict[str, dict]) -> pd.DataFrame:
    """Estimated cost of the full paper study (cases/maru2019.toml: 1500 and 2000 discs,
    4 loads, each law, 10 mm of shear) under each protocol, from the throughput this sweep
    measured (atom-steps per wall second of the variant named in the protocol, per law).

    Atoms per test: the grains plus the box that shearbox.geometry builds for that case
    (shearbox.cost.box_atoms; it used to be a hard-coded 629 wall discs).
    Steps: shear distance / (V dt); compaction: 0.01 s (compaction.min_time_s) for laws
    that settle, 1.0 s (compaction.max_time_s) for the distance law, which never does."""
    paper = sweep.variant_case(PAPER_CASE, Variant("base"))
    atoms = {n: cost.box_atoms(paper, n) for n in (1500, 2000)}
    rows = []
    for name, p in protocols.items():
        for law in LAWS:
            src = table[(table["variant"] == p["throughput_from"]) & (table["law"] == law)]
            if not len(src):
                continue
            rate = float(src["atom_steps"].iloc[0]) / float(src["wall_s"].iloc[0])
            # a law without static friction never settles: its compaction runs 1 s
            compact_s = 0.01 if laws.law(law).static_friction else 1.0
            if "compaction_time_s" in p:
                compact_s = p["compaction_time_s"]
            atom_steps = sum(4 * cost.test_cost(a, p["dt_s"], p["velocity_m_s"], PAPER_SHEAR_M,
                                                compact_s).atom_steps for a in atoms.values())
            rows.append({"protocol": name, "law": law, "dt_s": p["dt_s"],
                         "velocity_mm_s": 1e3 * p["velocity_m_s"],
                         "atom_steps": atom_steps, "throughput_M_atom_steps_s": rate / 1e6,
                         "throughput_from": p["throughput_from"],
                         "hours_one_core": atom_steps / rate / 3600})
    return pd.DataFrame(rows)


def _f(x, fmt):
    return "–" if not (isinstance(x, (int, float)) and math.isfinite(x)) else format(x, fmt)


def markdown(dev: pd.DataFrame) -> str:
    """The per-run table of docs/speed_accuracy.md."""
    from shearbox.report import markdown_table
    order = {v.name: i for i, v in enumerate(variants())}
    rows = []
    for _, r in dev.sort_values(["law", "variant"], key=lambda c: c.map(order) if c.name == "variant" else c).iterrows():
        rows.append({
            "variant": r["variant"], "law": r["law"], "dt ratio": _f(r["dt_ratio"], ".2f"),
            "V (mm/s)": _f(r["velocity_mm_s"], "g"), "kn (N/m)": _f(r["kn_n_per_m"], ".0e"),
            "rows every": int(r["record_every_steps"]),
            "wall (s)": _f(r["wall_s"], ".0f"), "atom-steps": _f(r["atom_steps"], ".3g"),
            "speed-up (atom-steps)": _f(r["speedup_atom_steps"], ".1f"),
            "φ (°)": _f(r["phi_deg"], ".2f"), "Δφ (°)": _f(r["dphi_deg"], "+.2f"),
            "φ_res (°)": _f(r["phi_res_deg"], ".2f"), "Δφ_res (°)": _f(r["dphi_res_deg"], "+.2f"),
            "Δτ_f 100 kPa (%)": _f(r.get("dtau_100kpa_pct", math.nan), "+.1f"),
            "Δτ_f 200 kPa (%)": _f(r.get("dtau_200kpa_pct", math.nan), "+.1f"),
            "I (100 kPa)": _f(r["I_max"], ".1e"),
            "stable": "yes" if r["stable"] else "**no**",
        })
    return markdown_table(pd.DataFrame(rows)) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/speed_accuracy")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", nargs="*", help="variant names to run (default: all)")
    ap.add_argument("--report", action="store_true", help="no running: table and chart only")
    args = ap.parse_args(argv)
    every = variants()
    chosen = [v for v in every if not args.only or v.name in args.only]
    out = Path(args.out)
    table = sweep.sweep_table(BASE, every, chosen, out, jobs=args.jobs, report_only=args.report)
    pd.set_option("display.width", 250)
    if (table["variant"] == REFERENCE).any():
        dev = deviations(table)
        dev.to_csv(out / "deviations.csv", index=False)
        chart(dev)
        (out / "speed_accuracy.md").write_text(markdown(dev))
        study_cost = full_study_cost(table, PROTOCOLS)
        study_cost.to_csv(out / "full_study_cost.csv", index=False)
        print(study_cost.to_string())
        print(dev.to_string())
    else:
        print(table.to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
