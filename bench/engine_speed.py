"""LAMMPS against LIGGGHTS on the same specimen: atom-steps per second per engine and law
(docs/engines.md).

    python bench/engine_speed.py cases/quick.toml --dt-s 2e-7 --shear-mm 0.25 --repeats 2 -o runs/engine_speed
    python bench/engine_speed.py cases/maru2019_cs.toml --laws spring hertz_mindlin \
        --specimen runs/maru2019_cs/specimens/n1500-s1 --dt-s 2e-7 --shear-mm 0.25 -o runs/engine_speed_full

The case's first specimen is packed once, on LIGGGHTS (``--pack-on``), or taken from a
packed specimen folder of a run folder (``--specimen``: its packed.data, which must be the
case's first specimen), and both engines' folders are given the same packed grains
(positions and diameters: what the box is assembled from), so both engines compact and
shear the same specimen under the study's first load. The shear is a fixed ``--shear-mm``
(``shear.stop = "distance"``), in the case's segments. The tests run in turn, each law on
both engines, the engines' order alternating from repeat to repeat, ``--repeats`` times
over (each repeat compacts and shears afresh). Printed per engine and law: the atoms, the
steps, LAMMPS's or LIGGGHTS's own loop time (summed over the stage's runs: every segment
of the shear is one) and the million atom-steps per second of the compaction and of the
shear (the fastest repeat), and LIGGGHTS's ratio to LAMMPS for each law. Serial runs
(one rank each)."""

from __future__ import annotations

import argparse
import shutil
import sys
from pathlib import Path

import pandas as pd

from shearbox.io import rawfiles
from shearbox.storage import readers, runfolder
from shearbox.run import study
from shearbox.studies import sweep
from shearbox.output.report import markdown_table

def loop_totals(log: Path) -> tuple[float, int, int]:
    """(seconds, steps, atom-steps) summed over every run of a log."""
    loops = readers.loop_times(log.read_text() if log.exists() else "")
    return (sum(loop.seconds for loop in loops), sum(loop.steps for loop in loops),
            sum(loop.steps * loop.atoms for loop in loops))


def case_for(source: Path, engine: str, laws: list[str], shear_mm: float, dt_s: float | None):
    base = sweep.variant_raw(source, {})
    overrides = {"engine.name": engine, "study.name": f"engine_speed_{engine}",
                 "study.laws": laws, "study.seeds": base["study"]["seeds"][:1],
                 "study.sizes": base["study"]["sizes"][:1],
                 "study.normal_stresses_pa": base["study"]["normal_stresses_pa"][:1],
                 "shear.stop": "distance", "shear.distance_m": shear_mm / 1e3,
                 "output.visual_tests": []}
    if dt_s is not None:
        overrides["time.dt_s"] = dt_s
    return sweep.variant_case(source, sweep.Variant(engine, overrides))


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", type=Path)
    parser.add_argument("--laws", nargs="+", default=["spring", "hertz_mindlin"])
    parser.add_argument("--shear-mm", type=float, default=0.5)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--pack-on", choices=("liggghts", "lammps"), default="liggghts")
    parser.add_argument("--dt-s", type=float, default=None,
                        help="time.dt_s for both engines and every law (default: the case's)")
    parser.add_argument("--specimen", type=Path, default=None,
                        help="a packed specimen folder (DIR/specimens/ID) to use instead of a pour")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args(argv)
    cases = {engine: case_for(args.case, engine, args.laws, args.shear_mm, args.dt_s)
             for engine in ("lammps", "liggghts")}
    folders = {engine: study.build(case, args.output / engine) for engine, case in cases.items()}
    (spec,) = cases["lammps"].specimens()
    if args.specimen is not None:
        source = args.specimen / rawfiles.PACKED_DATA
    else:
        packed = study.pack_specimen(cases[args.pack_on], spec, folders[args.pack_on])
        if not packed.ok:
            raise SystemExit(f"packing failed: {packed.message}")
        source = (runfolder.specimen_folder(folders[args.pack_on], spec.specimen_id)
                  / rawfiles.PACKED_DATA)
    # the same specimen on both engines: its packed grains, and the pack marked done
    for folder in folders.values():
        mine = runfolder.specimen_folder(folder, spec.specimen_id)
        if mine / rawfiles.PACKED_DATA != source:
            shutil.copy(source, mine / rawfiles.PACKED_DATA)
        status = runfolder.read_status(mine, runfolder.SPECIMEN_STAGES)
        status.mark_done("pack")
        runfolder.write_status(mine, status)
    rows = []
    for repeat in range(args.repeats):
        for law in args.laws:
            order = list(cases) if repeat % 2 == 0 else list(cases)[::-1]
            for engine, case in ((name, cases[name]) for name in order):
                test = next(t for t in case.tests() if t.law == law)
                folder = runfolder.test_folder(folders[engine], test.test_id)
                # afresh: a new compaction voids the shear (study.run_compaction)
                status = runfolder.read_status(folder, runfolder.TEST_STAGES)
                status.stages["compact"] = runfolder.StageState.pending
                runfolder.write_status(folder, status)
                for stage, run in (("compact", study.run_compaction), ("shear", study.run_shear)):
                    outcome = run(case, test, folders[engine])
                    if not outcome.ok:
                        raise SystemExit(f"{engine} {law} {stage}: {outcome.message}")
                    seconds, steps, atom_steps = loop_totals(folder / rawfiles.LOGS[stage])
                    rows.append({"engine": engine, "law": law, "stage": stage, "repeat": repeat,
                                 "steps": steps, "atoms": atom_steps // max(steps, 1),
                                 "loop_s": seconds, "Matom_steps_per_s": atom_steps / seconds / 1e6})
                print(f"  repeat {repeat}: {engine} {law} done", flush=True)
    table = pd.DataFrame(rows)
    table.to_csv(args.output / "engine_speed.csv", index=False)
    best = (table.sort_values("Matom_steps_per_s", ascending=False)
            .groupby(["law", "stage", "engine"], sort=False).head(1)
            .sort_values(["law", "stage", "engine"]))
    shown = best[["law", "stage", "engine", "atoms", "steps", "loop_s", "Matom_steps_per_s"]].copy()
    shown["loop_s"] = shown["loop_s"].round(2)
    shown["Matom_steps_per_s"] = shown["Matom_steps_per_s"].round(2)
    print(f"fastest of {args.repeats} repeats, one rank each")
    print(markdown_table(shown))
    for (law, stage), group in best.groupby(["law", "stage"]):
        speed = group.set_index("engine")["Matom_steps_per_s"]
        print(f"{law} {stage}: LIGGGHTS / LAMMPS = {speed['liggghts'] / speed['lammps']:.3f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
