"""The stability map along the stiffness and damping axes (docs/stability.md, "Along the
stiffness and damping axes"): where each contact law blows up, creeps or rings when the
grains are softened or the dashpots changed, at each law's own step of the study.

    .venv/bin/python bench/stability_axes.py --out runs/stability_axes --jobs 1

Every run is the time-step map's short test (shearbox.studies.pages.stability_map: one
300-disc specimen of cases/quick.toml's grains, packed once and shared; compaction to
200 kPa, then 0.3 mm of shear at 10 mm/s), judged by the same diagnostics (lost atoms or a
failed stage: blow-up; overlaps above 5 % of the smaller diameter: the grains creep into
each other; tangential chatter above 5 % of the persistent contacts, or kinetic energy
above 100 x that of the specimen moving at V: ringing). Two axes, each from the study's
setting (k_n = 1e8 N/m, h = 0.215):

* stiffness: k_n and k_s x SCALES with dt x sqrt(1 / scale), so that the step ratio stays
  the law's study value and only the stiffness number kappa = k_n / (sigma t) moves; the
  pour's stiffness is scaled back (packing.stiffness_scale = 1 / scale) so that every
  variant is sheared on the same specimen;
* damping: the ratio h of both dashpots (shear.damping_ratio, which compaction and shear
  share: they run the test's one pair style, shearbox.run.deck.test_contact_spec) over
  DAMPING_RATIOS at the study's stiffness and step.

The laws and their study steps: spring and distance (xi = 2, neighbour mass) at the
protocol's step ratio 0.438, hertz_mindlin at half of it (its time-step map stops at
about 0.5). Writes OUT/sweep.csv, OUT/stability_axes.csv, OUT/stability_axes.md and
docs/figures/stability_axes.png. Resumable; ``--report`` only redraws.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import pandas as pd

from shearbox import paths
from shearbox.studies import sweep
from shearbox.studies.pages import stability_map
from shearbox.studies.sweep import Variant

#: the protocol's step ratio dt / sqrt(m_min / k_n) (cases/maru2019_cs.toml: 4e-7 s)
PROTOCOL_RATIO = 0.438
#: (label, law, overrides, the law's step ratio in the study)
LAWS = (("spring", "spring", {}, PROTOCOL_RATIO),
        ("hertz_mindlin", "hertz_mindlin", {}, PROTOCOL_RATIO / 2),
        ("distance_xi2_neighbor", "distance", {"contact.xi": 2.0, "contact.mass": "neighbor"},
         PROTOCOL_RATIO))
#: the stiffness scales: from the study's grains down to where the overlap flag is expected
#: (the full-size levers' largest overlap grows about as k^-0.9 and reaches 2.8 % of d at
#: x 0.03, 400 kPa)
SCALES = (1.0, 0.1, 0.03, 0.01, 0.003)
#: the damping ratios: none, the levers' 0.05 and 0.5, the paper's 0.215, and on to where
#: the damped oscillator's explicit step stops being stable at the protocol's step
#: (omega dt < 2 (sqrt(1 + h^2) - h): h = 1.46 at omega dt = sqrt(2) x 0.438)
DAMPING_RATIOS = (0.0, 0.05, 0.215, 0.5, 1.0, 1.5, 2.0)
STUDY_H = 0.215
KN, KS = 1.0e8, 2.5e7


def _tag(value: float) -> str:
    return f"{value:g}".replace(".", "p")


def variants() -> list[Variant]:
    """Every run of both axes; the study's own setting once per law."""
    out = []
    for label, law, extra, ratio in LAWS:
        unit = stability_map.time_unit_s(label)    # sqrt(m_min / k_n) at k_n = 1e8 N/m
        common = {**stability_map.COMMON, **extra, "study.laws": [law]}
        for scale in SCALES:
            out.append(Variant(f"{label}_k{_tag(scale)}", {
                **common, "contact.kn_n_per_m": KN * scale, "contact.ks_n_per_m": KS * scale,
                "packing.stiffness_scale": 1.0 / scale,
                "time.dt_s": ratio * unit / math.sqrt(scale)}, f"{label}|stiffness"))
        for h in DAMPING_RATIOS:
            if h == STUDY_H:
                continue    # the stiffness axis' scale 1 is the study's setting
            out.append(Variant(f"{label}_h{_tag(h)}", {
                **common, "shear.damping_ratio": h, "time.dt_s": ratio * unit},
                f"{label}|damping"))
    return out


def axes_table(table: pd.DataFrame) -> pd.DataFrame:
    """One row per run: its law, axis, the value on the axis and the verdict with the
    figures behind it (the time-step map's own reading of the diagnostics; its "config"
    is the variant's name here, which carries no ratio suffix). The study's setting (scale
    1) stands on both axes."""
    judged = stability_map.map_table(table).set_index("config")
    rows = []
    for variant in variants():
        if variant.name not in judged.index:
            continue
        label, axis = variant.note.split("|")
        figures = judged.loc[variant.name].to_dict()
        if axis == "stiffness":
            # the label names the law with its options (the map's "law" column does not)
            rows.append({**figures, "law": label, "axis": axis,
                         "value": variant.overrides["contact.kn_n_per_m"] / KN,
                         "variant": variant.name})
            if variant.overrides["contact.kn_n_per_m"] == KN:
                rows.append({**figures, "law": label, "axis": "damping", "value": STUDY_H,
                             "variant": variant.name})
        else:
            rows.append({**figures, "law": label, "axis": axis,
                         "value": variant.overrides["shear.damping_ratio"],
                         "variant": variant.name})
    columns = ["law", "axis", "value", "variant", "stable", "dt_s", "max_overlap_share",
               "chatter_share", "energy_ratio", "warnings"]
    if not rows:
        return pd.DataFrame(columns=columns)
    frame = pd.DataFrame(rows)
    return frame[[c for c in columns if c in frame]].sort_values(
        ["law", "axis", "value"]).reset_index(drop=True)


def figure(m: pd.DataFrame, path: Path) -> None:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    laws = [label for label, *_ in LAWS if label in set(m["law"])]
    fig, axes = plt.subplots(1, 2, figsize=(10, 0.6 * len(laws) + 2.0), dpi=100)
    for ax, axis, xlabel in ((axes[0], "stiffness", "k_n, k_s x scale (dt x sqrt(1/scale))"),
                             (axes[1], "damping", "damping ratio h of compaction and shear")):
        for y, law in enumerate(laws):
            g = m[(m["law"] == law) & (m["axis"] == axis)]
            for _, r in g.iterrows():
                stable = bool(r["stable"])
                ax.scatter(r["value"], y, s=120, marker="o" if stable else "X",
                           c="tab:green" if stable else "tab:red", edgecolors="k", linewidths=0.5)
                overlap = r.get("max_overlap_share", math.nan)
                if axis == "stiffness" and isinstance(overlap, float) and math.isfinite(overlap):
                    ax.annotate(f"{100 * overlap:.2g}", (r["value"], y), xytext=(0, 8),
                                textcoords="offset points", ha="center", fontsize=7)
        # the protocol's own setting, and the screen's cheapest candidate (k x 0.3)
        ax.axvline(1.0 if axis == "stiffness" else STUDY_H, color="tab:blue", lw=1.2)
        if axis == "stiffness":
            ax.axvline(0.3, color="tab:blue", lw=1.0, ls=":")
            ax.set_xscale("log")
        ax.set_yticks(range(len(laws)), laws)
        ax.set_ylim(-0.6, len(laws) - 0.4)
        ax.set_xlabel(xlabel)
        ax.grid(axis="x", alpha=0.3)
    fig.suptitle("Stability along the stiffness and damping axes (green: every check passed; "
                 "red X: a check failed;\nnumbers: largest overlap in % of d; blue: the "
                 "protocol, dotted: k x 0.3), 300 discs, 200 kPa, 0.3 mm of shear", fontsize=9)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path)
    plt.close(fig)


def markdown(m: pd.DataFrame) -> str:
    from shearbox.output.report import markdown_table   # lazy: brings matplotlib

    def pct(x, digits):
        return "–" if not (isinstance(x, float) and math.isfinite(x)) else f"{100 * x:.{digits}f}"

    rows = [{"law": r["law"], "axis": r["axis"], "value": f"{r['value']:g}",
             "dt (s)": f"{r['dt_s']:.3g}", "stable": "yes" if r["stable"] else "**no**",
             "largest overlap % d": pct(r["max_overlap_share"], 2),
             "chatter %": pct(r["chatter_share"], 1),
             "KE ratio": ("–" if not math.isfinite(r["energy_ratio"]) else f"{r['energy_ratio']:.3g}"),
             "failed checks": str(r["warnings"] or "").replace("|", "/")[:160]}
            for _, r in m.iterrows()]
    return markdown_table(pd.DataFrame(rows)) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="runs/stability_axes")
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--only", nargs="*", help="variant names to run (default: all)")
    ap.add_argument("--report", action="store_true")
    ap.add_argument("--figure", default=str(paths.REPO_DIR / "docs" / "figures" / "stability_axes.png"))
    ap.add_argument("--results", type=Path, default=None,
                    help="also write stability_axes.{csv,md} and the sweep's table here")
    args = ap.parse_args(argv)
    every = variants()
    chosen = [v for v in every if not args.only or v.name in args.only]
    out = Path(args.out)
    table = sweep.sweep_table(stability_map.BASE, every, chosen, out, jobs=args.jobs,
                              report_only=args.report)
    m = axes_table(table)
    m.to_csv(out / "stability_axes.csv", index=False)
    figure(m, Path(args.figure))
    command = ("python bench/stability_axes.py" + (f" --out {args.out}" if args.out else "")
               + (f" --results {args.results}" if args.results else ""))
    text = f"`{command}`\n\n" + markdown(m)
    (out / "stability_axes.md").write_text(text)
    if args.results:
        args.results.mkdir(parents=True, exist_ok=True)
        m.to_csv(args.results / "stability_axes.csv", index=False)
        table.to_csv(args.results / sweep.SWEEP_TABLE, index=False)
        (args.results / "stability_axes.md").write_text(text)
    print(text)
    return 0
