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
import json
import math
import sys
from pathlib import Path

import numpy as np
import pandas as pd

from shearbox import laws, sweep
from shearbox.sweep import Variant

BASE = Path(__file__).resolve().parent.parent / "cases" / "quick.toml"
LAWS = ["spring", "distance"]


def variants(laws=LAWS) -> list[Variant]:
    law = {"study.laws": list(laws)}
    dt08 = {"time.dt_s": 7.3e-7}          # dt ratio 0.8: the largest stable for both laws
    v = [
        # the reference: the paper's 1 mm/s at the largest time step that passed every
        # stability check for both laws (docs/stability.md: the paper's 1e-6 s did not)
        Variant("ref_fine", {**law, **dt08, "shear.velocity_m_s": 0.001},
                "reference: 1 mm/s, dt ratio 0.8"),
        # velocity at dt ratio 0.8
        Variant("v10_dt0.8", {**law, **dt08}, "10 mm/s"),
        Variant("v30_dt0.8", {**law, **dt08, "shear.velocity_m_s": 0.03}, "30 mm/s"),
        Variant("v3_dt0.8", {**law, **dt08, "shear.velocity_m_s": 0.003}, "3 mm/s"),
        # time step at 10 mm/s: 1.1 (the paper's 1e-6 s), 0.8, 0.44 (quick.toml as it is)
        Variant("v10_dt1.1", {**law, "time.dt_s": 1e-6}, "paper dt, 10 mm/s"),
        # stiffness scaling: kn, ks x 0.1 and dt x sqrt(10) (dt ratio unchanged, 0.44)
        Variant("soft_v10", {**law, "contact.kn_n_per_m": 1e7, "contact.ks_n_per_m": 2.5e6,
                             "time.dt_s": 4e-7 * math.sqrt(10)}, "kn, ks x 0.1, 10 mm/s"),
        Variant("soft_v30", {**law, "contact.kn_n_per_m": 1e7, "contact.ks_n_per_m": 2.5e6,
                             "time.dt_s": 4e-7 * math.sqrt(10), "shear.velocity_m_s": 0.03},
                "kn, ks x 0.1, 30 mm/s"),
        # output frequency (rows of shear.csv; the base has 1000) at 30 mm/s, dt ratio 0.8
        Variant("v30_dt0.8_rec100", {**law, **dt08, "shear.velocity_m_s": 0.03,
                                     "output.record_every_steps": 100}, "a row every 100 steps"),
        Variant("v30_dt0.8_rec10000", {**law, **dt08, "shear.velocity_m_s": 0.03,
                                       "output.record_every_steps": 10000},
                "a row every 10000 steps"),
        # settling (compaction) criteria: looser and shorter, at 30 mm/s, dt ratio 0.8
        Variant("v30_dt0.8_settle_loose", {**law, **dt08, "shear.velocity_m_s": 0.03,
                                           "compaction.force_tolerance": 0.05,
                                           "compaction.plate_speed_m_s": 1e-3,
                                           "compaction.ramp_time_s": 0.002,
                                           "compaction.min_time_s": 0.004,
                                           "compaction.max_time_s": 0.02}, "loose compaction"),
        Variant("v10_dt0.44", {**law, "time.dt_s": 4e-7}, "quick.toml as it is"),
        # other specimens (seeds 2, 3) at 30 mm/s, dt ratio 0.8: the seed-to-seed spread
        # that puts the 0.5 deg target in context (each packs its own specimen)
        Variant("v30_dt0.8_seed2", {**law, **dt08, "shear.velocity_m_s": 0.03,
                                    "study.seeds": [2]}, "seed 2"),
        Variant("v30_dt0.8_seed3", {**law, **dt08, "shear.velocity_m_s": 0.03,
                                    "study.seeds": [3]}, "seed 3"),
        # the paper-faithful protocol as printed: dt 1e-6 s, 1 mm/s (the most expensive
        # after the reference; last)
        Variant("ref_paper", {**law, "shear.velocity_m_s": 0.001, "time.dt_s": 1e-6},
                "paper-faithful: dt 1e-6 s, 1 mm/s"),
    ]
    return v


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


def full_study_cost(table: pd.DataFrame, protocols: dict[str, dict]) -> pd.DataFrame:
    """Estimated cost of the full paper study (cases/maru2019.toml: 1500 and 2000 discs,
    4 loads, each law, 10 mm of shear) under each protocol, from the throughput this sweep
    measured (atom-steps per wall second of the variant named in the protocol, per law).

    Atoms per test: the grains plus the box (bottom row, plate, two side walls of the box
    height, two flanges of shear distance + d_max; wall discs of d_min/2 = 1 mm): 629.
    Steps: shear distance / (V dt); compaction: 0.01 s (compaction.min_time_s) for laws
    that settle, 1.0 s (compaction.max_time_s) for the distance law, which never does."""
    walls = 202 + 199 + 2 * 100 + 2 * 14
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
            atom_steps = sum((n + walls) * (0.010 / (p["velocity_m_s"] * p["dt_s"])
                                            + compact_s / p["dt_s"])
                             for n in (1500, 2000) for _ in range(4))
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
        cost = full_study_cost(table, PROTOCOLS)
        cost.to_csv(out / "full_study_cost.csv", index=False)
        print(cost.to_string())
        print(dev.to_string())
    else:
        print(table.to_string())
    return 0


if __name__ == "__main__":
    sys.exit(main())
