"""What the visual output (docs/visualise.md) costs: the shear deck of one compacted test
run for the same steps with the visual frames off and on, side by side (alternating, on
the same machine), and the wall-time ratio printed.

    .venv/bin/python bench/visual_cost.py RUN_DIR TEST_ID [--steps 60000] [--repeats 2]
        [--every-m M] [--keep DIR]

RUN_DIR/tests/TEST_ID must be compacted (compacted.restart). The decks are the run's
case with output.visual_tests = [TEST_ID] (on) or [] (off); the frame interval is the
case's (default shear.distance_m / 250) unless --every-m is given. --keep DIR keeps the
last "on" run as a run folder with one sheared test (frames, shear.csv, test.json), e.g.
to time `shearbox movie` on it. Nothing in RUN_DIR is written.

Each run is one shear segment (templates/shear.lmp.j2) from the compacted state, given the
-var set the shear stage gives a shear's first segment, in a folder cleared as the stage
clears it when a shear starts afresh (shearbox.run.shear_stage); the kept run's segment
outputs are then appended to the test's files as the stage appends them (shear.raw,
diag.local, ...), and shear.csv is made from them.
"""

from __future__ import annotations

import argparse
import shutil
import sys
import tempfile
from pathlib import Path

from shearbox.io import rawfiles
from shearbox.storage import runfolder
from shearbox.run import deck, shear_stage
from shearbox.model.case import parse_case
from shearbox.run.runner import run_deck

COPIED = (runfolder.TEST_FILE, runfolder.LAYOUT_FILE, rawfiles.COMPACTED_RESTART,
          rawfiles.COMPACTED_DATA, rawfiles.SERIES_FILES["compact"])


def case_with(run_dir: Path, test_id: str, visual: bool, every_m: float | None):
    raw = runfolder.read_case_data(run_dir)
    raw["output"]["visual_tests"] = [test_id] if visual else []
    if every_m is not None:
        raw["output"]["visual_every_m"] = every_m
    import warnings
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return parse_case(raw, str(run_dir / runfolder.CASE_FILE), resolved=True)


def prepare(run_dir: Path, test_id: str, folder: Path, visual: bool, every_m: float | None,
            steps: int) -> tuple[Path, int]:
    case = case_with(run_dir, test_id, visual, every_m)
    test = next(t for t in case.tests() if t.test_id == test_id)
    source = runfolder.test_folder(run_dir, test_id)
    folder.mkdir(parents=True, exist_ok=True)
    for name in COPIED:
        if (source / name).exists():
            shutil.copy2(source / name, folder / name)
    deck.write_test_decks(case, test, folder, skip=("compact",))
    every = deck.shear_context(case, test)["visual_every"]
    return folder, every


def run(folder: Path, steps: int) -> float:
    # what an earlier run left goes, as when the shear stage starts a shear afresh: the
    # segment's outputs and restart, the test's appended records, the series, the ledger
    ledger = shear_stage.started_afresh(folder, np_ranks=1)
    for stale in (folder / rawfiles.VISUAL_DIR).glob("*.dump"):
        stale.unlink()
    # the shear's first segment, ending at `steps`
    result = run_deck(folder, rawfiles.DECKS["shear"], rawfiles.LOGS["shear"], progress=False,
                      variables=shear_stage.segment_variables(ledger, steps))
    return result.wall_s


def finish(folder: Path, record: runfolder.TestRecord) -> int:
    """A folder after its run as the shear stage leaves a sheared test: the segment's
    outputs appended to the test's files, the sheared state in place, the segment's restart
    gone, shear.csv made from shear.raw; the rows of shear.csv."""
    shear_stage.append_segment_outputs(folder)
    sheared = folder / rawfiles.part(rawfiles.SHEARED_DATA)
    if sheared.exists():
        sheared.replace(folder / rawfiles.SHEARED_DATA)
    (folder / rawfiles.SEGMENT_RESTART).unlink(missing_ok=True)
    rows, _ = runfolder.raw_to_series(folder / rawfiles.RAW_FILES["shear"], record,
                                      runfolder.sliding_source(folder, record, "shear"))
    runfolder.write_series(rows, runfolder.series_path(folder, "shear"))
    return len(rows)


def breakdown(folder: Path) -> str:
    """LAMMPS's own timing breakdown of the last run (seconds per section)."""
    parts = []
    for line in (folder / rawfiles.LOGS["shear"]).read_text(errors="replace").splitlines():
        words = line.split("|")
        if len(words) >= 6 and words[0].strip() in ("Pair", "Neigh", "Comm", "Output",
                                                      "Modify", "Other"):
            parts.append(f"{words[0].strip()} {float(words[2]):.2f}")
    return ", ".join(parts)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("test_id")
    parser.add_argument("--steps", type=int, default=60000)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--every-m", type=float, default=None,
                        help="frame interval in shear displacement (m)")
    parser.add_argument("--keep", type=Path, default=None,
                        help="keep the last 'on' run as a run folder here")
    args = parser.parse_args(argv)
    compacted = runfolder.test_folder(args.run_dir, args.test_id) / rawfiles.COMPACTED_RESTART
    if not compacted.exists():
        print(f"{args.run_dir}/tests/{args.test_id} is not compacted", file=sys.stderr)
        return 2
    with tempfile.TemporaryDirectory(prefix="visual_cost_") as tmp:
        tmp = Path(tmp)
        on, every = prepare(args.run_dir, args.test_id, runfolder.test_folder(tmp / "on", args.test_id),
                            True, args.every_m, args.steps)
        off, _ = prepare(args.run_dir, args.test_id, runfolder.test_folder(tmp / "off", args.test_id),
                         False, args.every_m, args.steps)
        record = runfolder.read_test(on)
        meta = record.as_dict()
        print(f"{args.test_id}: {meta['n_particles']} grains, {args.steps} steps of shear, "
              f"frames every {every} steps ({args.steps // every + 1} frames)")
        times = {"off": [], "on": []}
        for k in range(args.repeats):
            for name, folder in (("off", off), ("on", on)):
                times[name].append(run(folder, args.steps))
                print(f"  repeat {k + 1}: visual {name:3s} {times[name][-1]:7.2f} s "
                      f"(LAMMPS, s: {breakdown(folder)})", flush=True)
        frames = sorted((on / rawfiles.VISUAL_DIR).glob("*.dump"))
        size = sum(p.stat().st_size for p in frames)
        best_off, best_on = min(times["off"]), min(times["on"])
        print(f"best of {args.repeats}: off {best_off:.2f} s, on {best_on:.2f} s, "
              f"ratio on/off = {best_on / best_off:.3f}; "
              f"{len(frames)} files, {size / 1e6:.1f} MB ({size / max(1, len(frames)) / 2e3:.0f} kB a frame)")
        if args.keep:
            keep = Path(args.keep)
            runfolder.tests_dir(keep).mkdir(parents=True, exist_ok=True)
            target = runfolder.test_folder(keep, args.test_id)
            if target.exists():
                shutil.rmtree(target)
            rows = finish(on, record)
            shutil.copytree(on, target)
            print(f"kept the 'on' run in {target} ({rows} rows in "
                  f"{runfolder.series_path(target, 'shear').name})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
