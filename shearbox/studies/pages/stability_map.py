"""Stability map (docs/stability.md): where each contact law fails as the time step grows.

    .venv/bin/python bench/stability_map.py --out runs/stability_map --jobs 1

For each law (spring, spring_builtin, spring_literal, hertz_mindlin, distance) and, for
the distance law, each coefficient xi and mass option, the time step dt = ratio x
sqrt(m_min/kn) is swept; the spring and distance laws also under the paper's stiffness read
as f_n = k_n delta^1.5 (normal_reading "power15", docs/stability.md), where kn on the axis is
the tangent stiffness at the working force sigma d50 t (shearbox.model.cost), and the paper's own
dt = 1e-6 s is added to their sweep. Every run is one short test on one specimen of cases/quick.toml's grains (300 discs, packed once
and shared): compaction to 200 kPa at that dt, then 0.3 mm of shear at 10 mm/s.
Failure is detected automatically by every run's diagnostics (shearbox.reduction.diagnostics):
lost atoms / blow-up / failed stage, sustained grain kinetic energy above 100 x that of
the specimen moving at V, overlaps above 5% of the smaller diameter, tangential chatter
above 5% of the persistent contacts. Writes OUT/sweep.csv, OUT/stability_map.csv and
docs/figures/stability_map.png. Resumable; ``--report`` only redraws.
"""

from __future__ import annotations

import argparse
import math
import re
from pathlib import Path

import pandas as pd

from shearbox import paths
from shearbox.model import cost
from shearbox.studies import sweep
from shearbox.studies.sweep import Variant

ROOT = paths.REPO_DIR
BASE = ROOT / "cases" / "quick.toml"
RATIOS = (0.2, 0.5, 0.8, 1.1, 1.4, 1.8)
# sqrt(m_min / kn) of quick.toml's grains (d_min 2 mm, 1 cm thick, 2650 kg/m3, kn 1e8 N/m:
# 9.12e-7 s), computed where every dt ratio is (shearbox.model.cost)
COMMON = {"study.normal_stresses_pa": [2e5], "shear.distance_m": 3e-4, "shear.stop": "distance",
          # the map's specimen as it was made: one of 300 discs in a 6 cm box (the demo's
          # specimen then; cases/quick.toml has five smaller ones since)
          "study.sizes": [300], "study.seeds": [1], "box.width_m": 0.06,
          "shear.velocity_m_s": 0.01, "compaction.max_time_s": 0.03,
          "output.record_every_steps": 200, "output.visual_tests": [],
          # the map's specimen, poured as when the map was first made (cases/quick.toml
          # pours softer since): every variant shares it
          "packing.stiffness_scale": 1.0, "packing.dt_s": 2e-7}
#: the paper's Table 1 stiffnesses read as N/cm^1.5 (cases/maru2019_power15.toml)
POWER15 = {"contact.normal_reading": "power15", "contact.kn_n_per_m": 1.0e9,
           "contact.ks_n_per_m": 2.5e8}
#: (label, law, overrides)
CONFIGS = [
    ("spring", "spring", {}),
    ("spring_builtin", "spring_builtin", {}),
    ("hertz_mindlin", "hertz_mindlin", {}),
    ("spring_literal", "spring_literal", {}),
    ("distance_xi2_neighbor", "distance", {"contact.xi": 2.0, "contact.mass": "neighbor"}),
    ("distance_xi1_neighbor", "distance", {"contact.xi": 1.0, "contact.mass": "neighbor"}),
    ("distance_xi0.67_neighbor", "distance", {"contact.xi": 0.67, "contact.mass": "neighbor"}),
    ("distance_xi0.3_neighbor", "distance", {"contact.xi": 0.3, "contact.mass": "neighbor"}),
    ("distance_xi2_reduced", "distance", {"contact.xi": 2.0, "contact.mass": "reduced"}),
    ("distance_xi1_reduced", "distance", {"contact.xi": 1.0, "contact.mass": "reduced"}),
    ("distance_xi0.67_reduced", "distance", {"contact.xi": 0.67, "contact.mass": "reduced"}),
    ("distance_xi0.3_reduced", "distance", {"contact.xi": 0.3, "contact.mass": "reduced"}),
    ("spring_power15", "spring", POWER15),
    ("distance_xi2_neighbor_power15", "distance",
     {"contact.xi": 2.0, "contact.mass": "neighbor", **POWER15}),
]
PAPER_DT_S = 1e-6


def time_unit_s(label: str) -> float:
    """sqrt(m_min / kn) of one config at the map's load: 9.12e-7 s under the linear reading;
    under power15 kn is the tangent stiffness at sigma d50 t (200 kPa)."""
    _, law, extra = next(c for c in CONFIGS if c[0] == label)
    case = sweep.variant_case(BASE, Variant(label, {**COMMON, **extra, "study.laws": [law]}))
    return cost.case_contact_time_unit_s(case)


def paper_ratio(label: str) -> float:
    """The paper's dt = 1e-6 s with 1 cm thick discs on a config's axis (1.096 linear)."""
    return PAPER_DT_S / time_unit_s(label)


#: the distance law's xi / mass variants: a coarser sweep (compute budget)
RATIOS_EXTRA = (0.5, 0.8, 1.1, 1.8)
FULL_SWEEP = ("spring", "spring_builtin", "hertz_mindlin", "spring_literal",
              "distance_xi2_neighbor", "spring_power15", "distance_xi2_neighbor_power15")


#: extra ratios near each boundary found by the first pass
REFINE = {"spring": (1.25,), "spring_literal": (1.25,), "hertz_mindlin": (0.65,),
          "distance_xi2_neighbor": (0.95,), "spring_power15": (0.65,),
          "distance_xi2_neighbor_power15": (0.25, 0.3)}


def variants(ratios=RATIOS) -> list[Variant]:
    out = []
    for label, law, extra in CONFIGS:
        chosen = set(ratios if label in FULL_SWEEP else RATIOS_EXTRA) | set(REFINE.get(label, ()))
        unit = time_unit_s(label)
        dts = {f"r{r:g}": r * unit for r in sorted(chosen)}
        if extra.get("contact.normal_reading") == "power15":
            dts["paper"] = PAPER_DT_S      # the paper's own step: off the ratio grid here
        for tag, dt in dts.items():
            out.append(Variant(f"{label}_{tag}", {**COMMON, **extra, "study.laws": [law],
                                                  "time.dt_s": dt}, label))
    return out


def map_table(table: pd.DataFrame) -> pd.DataFrame:
    """One row per (config, ratio) with the verdict and the figures behind it."""
    # a variant without a verdict (not yet run to its end) is no point of the map
    t = table[table["stable"].notna()].astype({"stable": bool})
    t["config"] = t["variant"].str.replace(r"_(r[0-9.]+|paper)$", "", regex=True)
    # judge on the measured checks only: the "time step: beyond the mapped boundary"
    # warning comes from this map itself (each law's stable_dt_ratio in shearbox.physics.laws)
    def measured(text):
        parts = re.split(r" \| |; ", text) if isinstance(text, str) else []
        return [p for p in parts if p and not p.startswith("time step:")]
    only_dt = t["warnings"].map(lambda w: isinstance(w, str) and bool(w) and not measured(w))
    t.loc[only_dt & t["complete"].astype(bool), "stable"] = True
    t["warnings"] = t["warnings"].map(lambda w: "; ".join(measured(w)))
    keep = ["config", "law", "xi", "mass", "dt_ratio", "dt_s", "stable", "chatter_share",
            "max_overlap_share", "energy_ratio", "compaction_settled", "warnings"]
    t = t[[c for c in keep if c in t.columns]]
    return t.sort_values(["config", "dt_ratio"]).reset_index(drop=True)


def boundaries(m: pd.DataFrame) -> pd.DataFrame:
    """Per config: the largest ratio below which every run passed, the smallest failed."""
    rows = []
    for config, g in m.groupby("config", sort=False):
        g = g.sort_values("dt_ratio")
        failed = g[~g["stable"].astype(bool)]
        first_fail = float(failed["dt_ratio"].min()) if len(failed) else math.nan
        ok = g[g["dt_ratio"] < first_fail] if len(failed) else g
        last_ok = float(ok["dt_ratio"].max()) if len(ok) else math.nan
        paper = paper_ratio(config)
        rows.append({"config": config, "largest_stable_ratio": last_ok,
                     "first_failed_ratio": first_fail, "paper_ratio": paper,
                     "paper_setting_stable": bool(g.loc[(g["dt_ratio"] - paper).abs().idxmin(),
                                                        "stable"])})
    return pd.DataFrame(rows)


def figure(m: pd.DataFrame, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    configs = list(dict.fromkeys(c for c, *_ in CONFIGS if c in set(m["config"])))
    fig, ax = plt.subplots(figsize=(9, 0.45 * len(configs) + 1.6), dpi=100)
    for y, config in enumerate(configs):
        g = m[m["config"] == config]
        for _, r in g.iterrows():
            stable = bool(r["stable"])
            ax.scatter(r["dt_ratio"], y, s=140, marker="o" if stable else "X",
                       c="tab:green" if stable else "tab:red", edgecolors="k", linewidths=0.5)
            ch = r.get("chatter_share", math.nan)
            if isinstance(ch, float) and math.isfinite(ch):
                ax.annotate(f"{100 * ch:.0f}", (r["dt_ratio"], y), xytext=(0, 9),
                            textcoords="offset points", ha="center", fontsize=7)
    # the paper's dt = 1e-6 s sits at a different ratio under each reading: a mark per row
    for y, config in enumerate(configs):
        ax.plot([paper_ratio(config)] * 2, [y - 0.35, y + 0.35], color="tab:blue", lw=1.5)
    ax.set_yticks(range(len(configs)), configs)
    ax.set_ylim(-0.6, len(configs) + 0.2)
    ax.set_xlabel("dt / sqrt(m_min / k_n)   (power15: k_n = tangent stiffness at sigma d50 t)")
    ax.set_title("Stability map (green: every check passed; red X: a check failed; numbers:\n"
                 "chatter share in %; blue bar: the paper's dt = 1e-6 s with 1 cm discs), "
                 "300 discs, 200 kPa, 0.3 mm of shear", fontsize=9)
    ax.grid(axis="x", alpha=0.3)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)


def _pct(x, digits=1):
    return "–" if not (isinstance(x, float) and math.isfinite(x)) else f"{100 * x:.{digits}f}"


def markdown(m: pd.DataFrame, b: pd.DataFrame) -> str:
    """The tables of docs/stability.md."""
    # lazy: output.report brings matplotlib (output.plots), which the tables do not need
    from shearbox.output.report import markdown_table
    rows = []
    for _, r in m.iterrows():
        why = str(r["warnings"]) if isinstance(r["warnings"], str) else ""
        why = why.replace("|", "/")
        if "lost atoms" in why:
            why = "lost atoms (blow-up)"
        rows.append({"config": r["config"], "dt ratio": f"{r['dt_ratio']:.2f}",
                     "dt (s)": f"{r['dt_s']:.3g}", "stable": "yes" if r["stable"] else "**no**",
                     "chatter %": _pct(r["chatter_share"]),
                     "max overlap % d": _pct(r["max_overlap_share"], 3),
                     "KE ratio": "–" if not math.isfinite(r["energy_ratio"]) else f"{r['energy_ratio']:.3g}",
                     "compaction settled": "yes" if r.get("compaction_settled") else "no",
                     "failed checks": why[:160]})
    bounds = [{"config": r["config"], "largest stable ratio": f"{r['largest_stable_ratio']:.2f}",
               "first failed ratio": f"{r['first_failed_ratio']:.2f}",
               "paper's dt (1e-6 s) as ratio": f"{r['paper_ratio']:.2f}",
               "paper's setting stable": "yes" if r["paper_setting_stable"] else "no"}
              for _, r in b.iterrows()]
    return (markdown_table(pd.DataFrame(bounds)) + "\n\n" + markdown_table(pd.DataFrame(rows)) + "\n")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/stability_map")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", nargs="*", help="config labels to run (default: all)")
    ap.add_argument("--report", action="store_true")
    ap.add_argument("--figure", default=str(ROOT / "docs" / "figures" / "stability_map.png"))
    args = ap.parse_args(argv)
    every = variants()
    chosen = [v for v in every if not args.only or v.note in args.only]
    out = Path(args.out)
    table = sweep.sweep_table(BASE, every, chosen, out, jobs=args.jobs, report_only=args.report)
    m = map_table(table)
    m.to_csv(out / "stability_map.csv", index=False)
    b = boundaries(m)
    b.to_csv(out / "boundaries.csv", index=False)
    figure(m, Path(args.figure))
    (out / "stability_map.md").write_text(markdown(m, b))
    pd.set_option("display.width", 250)
    print(m.drop(columns=["warnings"]).to_string())
    print(b.to_string())
    return 0

