"""Packing at a softer contact: the pour's wall time and the packed state, side by side.

    python bench/packing_speed.py cases/maru2019_cs.toml --seeds 1 2 3 --scale 0.0625 --compact -o /tmp/packing_speed

For each seed it pours the case's specimen twice, interleaved (the order alternates from
seed to seed, so that a change in the machine's load falls on both): as the case says,
and with packing.stiffness_scale = SCALE and packing.dt_s = the case's / sqrt(SCALE) (the
same omega dt, so the same distance from the damped stability limit at h = 1); a case that
already pours softer is taken back to the full stiffness at dt x sqrt(its scale). Then it
prints the wall and loop times, their ratio, and the packed state of each pour: the
area fraction of a band of the bed clear of its bottom and its surface, the coordination
number (shearbox.reduction.microstructure), and their mean and spread over the seeds, with Welch's
test of the difference. Why a softer pour does not change the packed state: gravity loads
a contact by F ~ rho g H d t (~0.06 N at the bottom of a 7 cm bed), an overlap of
F/k_n ~ 1e-9 m at k_n = 1e8 N/m and ~1e-8 m at k_n/16, both ~1e-6 of a diameter: the
grains are rigid either way; in impacts at the fall's ~1 m/s the overlap is
v sqrt(m_eff/k) ~ 1e-6 m at the full stiffness and 4e-6 m at 1/16, 0.04 and 0.14 % of d."""

from __future__ import annotations

import argparse
import math
import sys
import time
from pathlib import Path

import pandas as pd
from scipy import stats

from shearbox.io import rawfiles
from shearbox.storage import readers, runfolder
from shearbox.reduction import microstructure
from shearbox.run import study
from shearbox.studies import sweep
from shearbox.storage.readers import read_data_file
from shearbox.output.report import markdown_table

def packed_state(path: Path, width_m: float, d_max_m: float) -> dict[str, float]:
    """Area fraction of the band from 3 d_max above the bottom's face (y = 0) to 3 d_max
    below the bed's highest grain top, and the coordination number of the whole bed."""
    atoms = read_data_file(path).atoms
    grains = atoms[atoms["type"].to_numpy(int) == microstructure.GRAIN]
    top = float((grains["y_m"] + grains["diameter_m"] / 2).max())
    return {"area_fraction_band": microstructure.band_area_fraction(atoms, width_m, 3 * d_max_m, top - 3 * d_max_m),
            "coordination": microstructure.coordination_number(atoms),
            "bed_top_m": top}


def loop_time_s(log: Path) -> float:
    loops = readers.loop_times(log.read_text()) if log.exists() else []
    return loops[-1].seconds if loops else math.nan


def pour(source: Path, seed: int, label: str, packing: dict, out: Path,
         compact: bool) -> dict:
    base = sweep.variant_raw(source, {})
    overrides = {"study.name": f"packing_{label}", "study.seeds": [seed],
                 "study.sizes": base["study"]["sizes"][:1],
                 "study.normal_stresses_pa": base["study"]["normal_stresses_pa"][:1],
                 "output.visual_tests": [], **{f"packing.{k}": v for k, v in packing.items()}}
    case = sweep.variant_case(source, sweep.Variant(label, overrides))
    folder = out / f"{label}-s{seed}"
    study.build(case, folder)
    (spec,) = case.specimens()
    start = time.monotonic()
    outcome = study.pack_specimen(case, spec, folder)
    wall = time.monotonic() - start
    row = {"variant": label, "seed": seed, "ok": outcome.ok, "wall_s": wall}
    specimen = runfolder.specimen_folder(folder, spec.specimen_id)
    row["loop_s"] = loop_time_s(specimen / rawfiles.LOGS["pack"])
    if outcome.ok:
        row.update(packed_state(specimen / rawfiles.PACKED_DATA, case.model.box.width_m,
                                case.model.particles.d_max_m))
    else:
        row["message"] = outcome.message.splitlines()[0]
    print(f"  {label:>8} seed {seed}: {'settled' if outcome.ok else 'FAILED'}, wall {wall:.1f} s, "
          f"loop {row['loop_s']:.1f} s", flush=True)
    if outcome.ok and compact:
        # the state a test starts from: the pour compacted under the study's first load, at
        # the test's own (full) stiffness, exactly as `shearbox run` does it
        test = case.tests()[0]
        compacted = study.run_compaction(case, test, folder)
        row["compacted"] = compacted.ok
        if compacted.ok:
            compacted_data = runfolder.test_folder(folder, test.test_id) / rawfiles.COMPACTED_DATA
            atoms = read_data_file(compacted_data).atoms
            state = microstructure.describe(atoms, case.model.box.width_m)
            row["area_fraction_compacted"] = state["area_fraction"]
            row["coordination_compacted"] = state["coordination"]
    return row


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", type=Path)
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3])
    parser.add_argument("--scale", type=float, default=1 / 16)
    parser.add_argument("--compact", action="store_true",
                        help="also compact each pour under the study's first load and "
                             "compare the compacted states")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args(argv)
    # the reference pour is at the full stiffness: a case that pours softer already
    # (cases/quick.toml) is taken back to its full-stiffness step, dt x sqrt(its scale)
    as_given = sweep.variant_case(args.case, sweep.Variant("case", {}))
    dt0 = as_given.packing_dt_s * math.sqrt(as_given.model.packing.stiffness_scale)
    variants = {"case": {"stiffness_scale": 1.0, "dt_s": dt0},
                "soft": {"stiffness_scale": args.scale, "dt_s": dt0 / math.sqrt(args.scale)}}
    print(f"case: packing.dt_s = {dt0:g}; soft: stiffness_scale = {args.scale:g}, "
          f"dt_s = {variants['soft']['dt_s']:g}")
    rows = []
    for k, seed in enumerate(args.seeds):
        order = list(variants) if k % 2 == 0 else list(variants)[::-1]
        for label in order:
            rows.append(pour(args.case, seed, label, variants[label], args.output, args.compact))
    table = pd.DataFrame(rows).sort_values(["seed", "variant"])
    args.output.mkdir(parents=True, exist_ok=True)
    table.to_csv(args.output / "packing_speed.csv", index=False)
    shown = table[[c for c in ("variant", "seed", "ok", "wall_s", "loop_s", "area_fraction_band",
                               "coordination", "bed_top_m", "area_fraction_compacted",
                               "coordination_compacted") if c in table]]
    print(markdown_table(shown.round(4)))
    ok = table[table["ok"]]
    case_rows, soft_rows = ok[ok["variant"] == "case"], ok[ok["variant"] == "soft"]
    if len(case_rows) and len(soft_rows):
        for what in ("wall_s", "loop_s"):
            print(f"{what}: case {case_rows[what].sum():.1f} s, soft {soft_rows[what].sum():.1f} s "
                  f"over {len(case_rows)}/{len(soft_rows)} pours: soft / case = "
                  f"{soft_rows[what].sum() / case_rows[what].sum():.3f} "
                  f"({case_rows[what].sum() / soft_rows[what].sum():.2f}x faster)")
        for what in ("area_fraction_band", "coordination", "area_fraction_compacted",
                     "coordination_compacted"):
            if what not in ok:
                continue
            a, b = case_rows[what].dropna().to_numpy(), soft_rows[what].dropna().to_numpy()
            p = stats.ttest_ind(a, b, equal_var=False).pvalue if len(a) > 1 and len(b) > 1 else math.nan
            print(f"{what}: case {a.mean():.4f} (SD {a.std(ddof=1) if len(a) > 1 else math.nan:.4f}), "
                  f"soft {b.mean():.4f} (SD {b.std(ddof=1) if len(b) > 1 else math.nan:.4f}), "
                  f"difference {b.mean() - a.mean():+.4f}, Welch p = {p:.2f}")
    return 0 if table["ok"].all() else 1


if __name__ == "__main__":
    sys.exit(main())
