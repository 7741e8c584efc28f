"""Cost per step against particle count, and MPI scaling, of a shear segment (docs/performance.md).

    python bench/scale.py cases/maru2019_cs.toml --packed runs/maru2019_cs/specimens/n1500-s1/packed.data \\
        --tiles 1 2 3 4 --np 1 2 --steps 2000 --repeats 3 -o runs/scale

The specimens keep the shape of the case's while the count grows: the packed 1500-disc
bed is tiled k x k (1500 k^2 discs: 1500, 6000, 13 500, 24 000) into a box k times as wide
and as tall, so the box, the walls and the plate scale with it. Pouring 24 000 discs
would take longer than the whole benchmark, and the cost of a step depends on the number
of atoms and contacts, not on how the bed was made: the tiles' seams are voids that the
compaction closes. Each specimen is compacted under the study's first load for a short,
fixed time (``--compaction-s``: the plate has touched and the bed carries it, which is
all a timing needs; the stage says the criterion was not met), then the shear deck that
shearbox wrote runs ``--steps`` steps from that state on each rank count, interleaved
``--repeats`` times. Printed per specimen: atoms, the fastest loop time, microseconds per
step and nanoseconds per atom-step (and its ratio to the smallest specimen's), and the
speed-up of each rank count over one rank. ``--prepare-only`` builds and compacts without
timing, so that the timing can be taken later on a quiet machine."""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

from shearbox import units
from shearbox.io import rawfiles
from shearbox.physics import geometry
from shearbox.storage import readers, runfolder
from shearbox.run import runner, study
from shearbox.studies import sweep
from shearbox.output.report import markdown_table
from shearbox.studies.pages.performance import deck_lines, loop_time, tiled_grains


def prepare(source: Path, packed: Path, k: int, compaction_s: float, out: Path):
    """The k x k specimen's run folder, packed (tiled) and compacted; returns (case, test)."""
    base = sweep.variant_raw(source, {})
    n1 = sum(1 for t in readers.read_atoms(packed).type if t == geometry.GRAIN)
    overrides = {"study.name": f"scale_k{k}", "study.sizes": [n1 * k * k], "study.seeds": [1],
                 "study.laws": ["spring"],
                 "study.normal_stresses_pa": base["study"]["normal_stresses_pa"][:1],
                 "box.width_m": k * base["box"]["width_m"], "box.height_m": k * base["box"]["height_m"],
                 # a fixed, short compaction: the plate has touched and the bed carries it
                 "compaction.max_time_s": compaction_s, "compaction.min_time_s": 0.5 * compaction_s,
                 "compaction.ramp_time_s": 0.25 * compaction_s, "output.visual_tests": []}
    case = sweep.variant_case(source, sweep.Variant(f"k{k}", overrides))
    folder = out / f"k{k}"
    study.build(case, folder)
    (spec,) = case.specimens()
    (test,) = case.tests()
    specimen = runfolder.specimen_folder(folder, spec.specimen_id)
    status = runfolder.read_status(specimen, runfolder.SPECIMEN_STAGES)
    if not study.stage_done(specimen, status, "pack"):
        m = case.model
        grains = tiled_grains(packed, k, m.box.width_m / k, m.particles.d_min_m / 100)
        top = float(np.max(grains.y + grains.diameter / 2))
        bounds = {"xlo": -m.particles.d_max_m, "xhi": m.box.width_m + m.particles.d_max_m,
                  "ylo": -m.particles.d_max_m, "yhi": top + m.particles.d_max_m,
                  "zlo": -0.5, "zhi": 0.5}
        density = {geometry.GRAIN: units.areal_density(m.particles.density_kg_m3,
                                                       m.particles.thickness_m)}
        geometry.write_data(specimen / rawfiles.PACKED_DATA, grains, bounds, density,
                            title=f"{k} x {k} tiles of {packed}")
        status.mark_done("pack")
        runfolder.write_status(specimen, status)
    outcome = study.run_compaction(case, test, folder)
    if not outcome.ok:
        raise SystemExit(f"k = {k}: compaction failed: {outcome.message}")
    return case, test, runfolder.test_folder(folder, test.test_id)


def atom_count(log: Path) -> int:
    match = re.search(r"with (\d+) atoms", log.read_text())
    return int(match.group(1)) if match else 0


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("case", type=Path)
    parser.add_argument("--packed", type=Path, required=True, help="a packed.data of the case")
    parser.add_argument("--tiles", type=int, nargs="+", default=[1, 2, 3, 4])
    parser.add_argument("--np", type=int, nargs="+", default=[1, 2])
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeats", type=int, default=3)
    parser.add_argument("--compaction-s", type=float, default=0.004)
    parser.add_argument("--prepare-only", action="store_true")
    parser.add_argument("-o", "--output", type=Path, required=True)
    args = parser.parse_args(argv)
    tests = {}
    for k in args.tiles:
        tests[k] = prepare(args.case, args.packed, k, args.compaction_s, args.output)
        print(f"k = {k}: {tests[k][1].specimen.n_particles} discs compacted "
              f"({tests[k][2]})", flush=True)
    if args.prepare_only:
        return 0
    times: dict[tuple[int, int], list[float]] = {}
    atoms: dict[int, int] = {}
    for k, (_, _, folder) in tests.items():
        work = args.output / f"timing-k{k}"
        shutil.rmtree(work, ignore_errors=True)
        (work / rawfiles.VISUAL_DIR).mkdir(parents=True)
        shutil.copy(folder / rawfiles.COMPACTED_RESTART, work)
        (work / "in.segment").write_text("\n".join(deck_lines(folder / rawfiles.DECKS["shear"])
                                                   + [f"run {args.steps}"]) + "\n")
    for _ in range(args.repeats):
        for k in tests:
            work = args.output / f"timing-k{k}"
            for np_ranks in args.np:
                log = f"log.np{np_ranks}"
                subprocess.run(runner.command("in.segment", log, np_ranks) + ["-screen", "none"],
                               cwd=work, check=True)
                times.setdefault((k, np_ranks), []).append(loop_time(work / log))
                atoms[k] = atom_count(work / log)
    rows = []
    first = min(tests)
    per_atom_step_1 = {}
    for k in tests:
        for np_ranks in args.np:
            best = min(times[(k, np_ranks)])
            per_atom_step = best / (args.steps * atoms[k]) * 1e9
            if np_ranks == args.np[0]:
                per_atom_step_1[k] = per_atom_step
            rows.append({"tiles": f"{k} x {k}", "discs": tests[k][1].specimen.n_particles,
                         "atoms": atoms[k], "ranks": np_ranks,
                         "loop s (fastest)": round(best, 3),
                         "us / step": round(best / args.steps * 1e6, 1),
                         "ns / atom-step": round(per_atom_step, 1),
                         f"vs {tests[first][1].specimen.n_particles} discs":
                             round(per_atom_step / per_atom_step_1[first], 3)
                             if np_ranks == args.np[0] else "",
                         f"speed-up over {args.np[0]} rank(s)":
                             round(min(times[(k, args.np[0])]) / best, 3)})
    import pandas as pd
    print(f"{args.steps} steps of the shear segment, fastest of {args.repeats} interleaved repeats")
    print(markdown_table(pd.DataFrame(rows)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
