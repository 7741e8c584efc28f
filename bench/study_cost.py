"""Measured cost of finished studies: the wall seconds and steps each stage recorded in
its status.json (shearbox run writes them), summed per stage and law.

    .venv/bin/python bench/study_cost.py runs/maru2019_fast runs/maru2019_fast_n2000 ...
    .venv/bin/python bench/study_cost.py --full-study runs/maru2019_fast runs/maru2019_fast_n2000 runs/maru2019_fast_hertz

With ``--full-study``, also the cost of the paper's whole study (2 sizes x 4 loads x
spring, distance, hertz_mindlin; 3 mm of shear) under each protocol of FULL_STUDY:
atom-steps counted from the geometry (shearbox.cost: atoms of the box shearbox builds for
each size's case file x steps), hours from the throughput
(atom-steps per wall second of the shear stages) that the given runs measured per law.

Only finished stages count; a failed or interrupted stage is listed apart. Wall times
are those of the machine as it was (say how loaded it was when quoting them).
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

from shearbox import cost, runfolder, sweep


def stage_rows(run_dir: Path):
    """(kind, law, n_particles, stage, state, wall_s, steps) for every stage on disk."""
    for status_path in sorted(run_dir.glob(f"specimens/*/{runfolder.STATUS_FILE}")):
        status = runfolder.read_status(status_path.parent)
        n = status_path.parent.name.split("-")[0].lstrip("n")
        for stage, state in status.stages.items():
            yield ("specimen", "-", n, stage, state.value,
                   status.wall_s.get(stage), status.steps.get(stage))
    for status_path in sorted(run_dir.glob(f"tests/*/{runfolder.STATUS_FILE}")):
        status = runfolder.read_status(status_path.parent)
        test = runfolder.read_test(status_path.parent)
        for stage, state in status.stages.items():
            yield ("test", test.law, str(test.n_particles), stage, state.value,
                   status.wall_s.get(stage), status.steps.get(stage))


#: the paper's study, 3 mm protocol: its two sizes' case files, whose boxes are counted by
#: the geometry that builds them (shearbox.cost.box_atoms: 2117 and 2629 atoms; the 2000-disc
#: box as assembled had 2625, its specimen's height being estimated here)
ROOT = Path(__file__).resolve().parent.parent
SIZE_CASES = {1500: ROOT / "cases" / "maru2019_fast.toml",
              2000: ROOT / "cases" / "maru2019_fast_n2000.toml"}


def box_atoms() -> dict[int, int]:
    """Atoms of the assembled box (grains + wall discs + plate) of each size."""
    return {n: cost.box_atoms(sweep.variant_case(path, sweep.Variant("base")), n)
            for n, path in SIZE_CASES.items()}
#: per protocol and law: (dt s, V m/s, compaction s). The compaction runs to its criterion:
#: 0.026 s for spring, 0.03 s for hertz_mindlin at their creep-free steps (docs/results);
#: the full 0.05 s for the distance law (it never settles) and at the paper's unstable step
def _creep_free(velocity_m_s: float) -> dict:
    """Every law at its creep-free step (spring and distance 4e-7 s, Hertz 2e-7 s)."""
    return {"spring": (4e-7, velocity_m_s, 0.026), "distance": (4e-7, velocity_m_s, 0.05),
            "hertz_mindlin": (2e-7, velocity_m_s, 0.03)}


FULL_STUDY = {
    "paper-faithful (dt 1e-6 s, 1 mm/s)": {
        "spring": (1e-6, 1e-3, 0.05), "distance": (1e-6, 1e-3, 0.05),
        "hertz_mindlin": (1e-6, 1e-3, 0.05)},
    "creep-free, 1 mm/s (dt 4e-7 s; Hertz 2e-7 s)": _creep_free(1e-3),
    "2.5 mm/s (dt 4e-7 s; Hertz 2e-7 s)": _creep_free(2.5e-3),
    "5 mm/s (dt 4e-7 s; Hertz 2e-7 s)": _creep_free(5e-3),
    "15 mm/s, docs/results (dt 4e-7 s; Hertz 2e-7 s)": _creep_free(1.5e-2),
    "30 mm/s (dt 4e-7 s; Hertz 2e-7 s)": _creep_free(3e-2),
}
#: the protocols every other is compared with
BASELINES = ("paper-faithful (dt 1e-6 s, 1 mm/s)", "creep-free, 1 mm/s (dt 4e-7 s; Hertz 2e-7 s)")
SHEAR_M = 0.003


def throughput(run_dirs) -> dict[str, float]:
    """Atom-steps per wall second of the finished shear stages, per law."""
    from shearbox.sweep import _data_atoms
    work = defaultdict(lambda: [0.0, 0.0])
    for run_dir in run_dirs:
        for status_path in sorted(run_dir.glob(f"tests/*/{runfolder.STATUS_FILE}")):
            status = runfolder.read_status(status_path.parent)
            if status.state("shear") != runfolder.StageState.done:
                continue
            law = runfolder.read_test(status_path.parent).law
            atoms = _data_atoms(status_path.parent / "assembled.data") or 0
            work[law][0] += atoms * int(status.steps["shear"])
            work[law][1] += float(status.wall_s["shear"])
    return {law: steps / wall for law, (steps, wall) in work.items() if wall > 0}


def full_study(rates: dict[str, float]) -> None:
    print("\n| protocol | law | atom-steps | M atom-steps/s (measured) | hours, one core |")
    print("| --- | --- | --- | --- | --- |")
    totals = {}
    atoms_per_size = box_atoms()
    for name, laws in FULL_STUDY.items():
        total_steps = total_h = 0.0
        for law, (dt, velocity, compact_s) in laws.items():
            steps = sum(4 * cost.test_cost(atoms, dt, velocity, SHEAR_M, compact_s).atom_steps
                        for atoms in atoms_per_size.values())
            rate = rates.get(law, float("nan"))
            hours = steps / rate / 3600
            total_steps += steps
            total_h += hours
            print(f"| {name} | {law} | {steps:.3g} | {rate / 1e6:.1f} | {hours:.2f} |")
        totals[name] = (total_steps, total_h)
        print(f"| {name} | **all 24 tests** | {total_steps:.3g} | | **{total_h:.2f}** |")
    print("\n| protocol | " + " | ".join(f"speed-up against {b} (atom-steps; hours)"
                                          for b in BASELINES) + " |")
    print("| --- |" + " --- |" * len(BASELINES))
    for name, (steps, hours) in totals.items():
        cells = [f"{totals[b][0] / steps:.1f} ×; {totals[b][1] / hours:.1f} ×" for b in BASELINES]
        print(f"| {name} | " + " | ".join(cells) + " |")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", type=Path)
    parser.add_argument("--full-study", action="store_true",
                        help="also the whole paper study's cost under each protocol")
    args = parser.parse_args()
    done = defaultdict(lambda: [0, 0.0, 0])  # (law, n, stage) -> count, wall, steps
    unfinished = []
    seen_packings = set()  # a packed specimen reused by several run folders counts once
    for run_dir in args.run_dirs:
        for kind, law, n, stage, state, wall, steps in stage_rows(run_dir):
            if kind == "specimen":
                if (n, wall) in seen_packings:
                    continue
                seen_packings.add((n, wall))
            if state == "done" and wall is not None:
                entry = done[(law, n, stage)]
                entry[0] += 1
                entry[1] += float(wall)
                entry[2] += int(steps or 0)
            elif state != "done":
                unfinished.append(f"{run_dir.name}: {kind} {law} n={n} {stage}: {state}")
    print("| law | particles | stage | finished | wall s (sum) | wall s (mean) | steps (mean) |")
    print("| --- | --- | --- | --- | --- | --- | --- |")
    total = 0.0
    for (law, n, stage), (count, wall, steps) in sorted(done.items()):
        total += wall
        print(f"| {law} | {n} | {stage} | {count} | {wall:.0f} | {wall / count:.0f} | {steps / count:.3g} |")
    print(f"\ntotal wall time of the finished stages: {total:.0f} s ({total / 3600:.2f} h of one core)")
    if unfinished:
        print("\nnot finished:")
        for line in unfinished:
            print(f"- {line}")
    if args.full_study:
        full_study(throughput(args.run_dirs))


if __name__ == "__main__":
    main()
