"""Measured cost of finished studies: the wall seconds and steps each stage recorded in
its status.json (shearbox run writes them), summed per stage and law.

    .venv/bin/python bench/study_cost.py runs/maru2019_cs runs/maru2019_cs_n2000 ...

A packed specimen that several run folders share (``--specimens-from``) counts once.
Only finished stages count; a failed or interrupted stage is listed apart. Wall times
are those of the machine as it was (say how loaded it was when quoting them).
"""

from __future__ import annotations

import argparse
from collections import defaultdict
from pathlib import Path

from shearbox.storage import runfolder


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


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dirs", nargs="+", type=Path)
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


if __name__ == "__main__":
    main()
