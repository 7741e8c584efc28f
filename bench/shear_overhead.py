"""What the shear stage's outputs cost: a real shear deck against the same loaded specimen
run for the same steps with only the pair style, the integrator and the moving box.

    python bench/shear_overhead.py runs/quick/tests/n300-s1-spring-100kpa --steps 20000 --repeats 5
    python bench/shear_overhead.py FOLDER --current-deck      # the deck today's code writes

Takes a test folder that has been compacted (compacted.restart, in.shear) and writes, in a
scratch folder, three decks cut from its in.shear, each one ``run STEPS`` from the
compacted state:

* ``stage``: the deck as shearbox wrote it (every fix, compute, dump and record; with
  ``--current-deck`` as the code writes it now, from the run folder's case.json), without
  the segment loop (its stop checks come every 0.5 mm, outside a short timing);
* ``loaded``: the physics only — pair style, integrator, moving box, gravity, the plate's
  load and guide — with no compute, record, dump or thermo output;
* ``baseline``: the pair style, the integrator and the moving box alone.

Each deck is given the -var set of the shear's first segment, as the shear stage builds it
(shearbox.run.shear_stage.segment_variables: the state to start from, ``first``, the
segment's end, its restart), and the two cut-down decks keep the deck's own parameters
(its index-style variables, which -var sets; its equal- and atom-style ones feed only the
outputs).

The three run interleaved ``--repeats`` times (the machine may be busy: interleaving
spreads its load over all three); the fastest and the median of LAMMPS's loop times and
their ratios baseline/stage and loaded/stage are printed (on a busy machine the fastest
repeat is the better estimate of the work itself). A ratio of 1 means the outputs cost
nothing.
"""

from __future__ import annotations

import argparse
import re
import shutil
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

from shearbox.engines.lammps import LAMMPS
from shearbox.io import rawfiles
from shearbox.run import runner, shear_stage
from shearbox.storage import runfolder
from shearbox.studies.pages.performance import deck_lines, loop_time

PHYSICS_FIXES = ("integrate", "shear_move", "flat", "gravity", "plate_nve", "hold", "load",
                 "plate")
BASELINE_FIXES = ("integrate", "shear_move", "flat")
OUTPUT_COMMANDS = ("compute", "dump", "dump_modify", "thermo", "thermo_style",
                   "thermo_modify", "restart")


def segment_variables(steps: int) -> dict:
    """The -var set the shear stage gives the first segment of a shear, ending at ``steps``."""
    return shear_stage.segment_variables(runfolder.SegmentLedger(np_ranks=1), steps)


def physics_only(lines: list[str], fixes: tuple[str, ...]) -> list[str]:
    """The deck without its outputs and with only ``fixes``: its parameters (``variable
    NAME index ...``: the restart to read, ``first``, an older deck's ``resume``) stay, its
    computed variables go with the computes they read."""
    kept = []
    for line in lines:
        words = line.split()
        if words[0] in OUTPUT_COMMANDS:
            continue
        if words[0] == "variable" and words[2:3] != ["index"]:
            continue
        if words[0] in ("fix", "unfix") and words[1] not in fixes:
            continue
        kept.append(line)
    return kept


def current_deck(test_folder: Path, scratch: Path) -> Path:
    """in.shear of this test as the code writes it today (from the run folder's case.json)."""
    from shearbox.run import deck, study

    case = study.load_run_folder(runfolder.run_folder_of(test_folder.resolve()))
    test = next(t for t in case.tests() if t.test_id == test_folder.name)
    deck.write_test_decks(case, test, scratch, skip=("compact",))
    return scratch / rawfiles.DECKS["shear"]


def run_timed(engine: str, work: Path, name: str, variables: dict) -> Path:
    """Run the timing deck ``name`` in ``work`` with the segment's -var set; its log."""
    log = work / f"log.{name}"
    done = subprocess.run(runner.command(f"in.{name}", log.name, engine=Path(engine),
                                         variables=variables) + ["-screen", "none"],
                          cwd=work, capture_output=True, text=True)
    if done.returncode != 0:
        tail = log.read_text(errors="replace").splitlines()[-8:] if log.exists() else []
        sys.exit(f"the {name!r} deck failed (exit {done.returncode}):\n" + "\n".join(tail))
    return log


def section_times(log: Path) -> dict[str, float]:
    """LAMMPS's timing breakdown of the loop (Pair, Neigh, Comm, Output, Modify, Other)."""
    found = {}
    for line in log.read_text().splitlines():
        match = re.match(r"^(Pair|Neigh|Comm|Output|Modify|Other)\s*\|\s*(?:[0-9.eE+-]+\s*\|\s*)?([0-9.eE+-]+)", line)
        if match:
            found[match.group(1)] = float(match.group(2))
    return found


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("test_folder", type=Path)
    parser.add_argument("--steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--current-deck", action="store_true",
                        help="write in.shear with today's code instead of the folder's own")
    args = parser.parse_args(argv)
    source = args.test_folder
    for name in (rawfiles.COMPACTED_RESTART, rawfiles.DECKS["shear"]):
        if not (source / name).exists():
            parser.error(f"{source / name} not found: compact the test first")
    engine = str(LAMMPS.executable())
    variables = segment_variables(args.steps)
    with tempfile.TemporaryDirectory() as tmp:
        work = Path(tmp) / "work"
        work.mkdir()
        in_shear = source / rawfiles.DECKS["shear"]
        if args.current_deck:
            in_shear = current_deck(source, Path(tmp) / "deck")
        lines = deck_lines(in_shear)
        decks = {"stage": lines, "loaded": physics_only(lines, PHYSICS_FIXES),
                 "baseline": physics_only(lines, BASELINE_FIXES)}
        times: dict[str, list[float]] = {name: [] for name in decks}
        sections: dict[str, list[dict[str, float]]] = {name: [] for name in decks}
        neighbours: dict[str, int] = {}
        shutil.copy(source / rawfiles.COMPACTED_RESTART, work)
        for sub in (rawfiles.VISUAL_DIR,):
            (work / sub).mkdir()
        for name, body in decks.items():
            (work / f"in.{name}").write_text("\n".join(body + [f"run {args.steps}"]) + "\n")
        for _ in range(args.repeats):
            for name in decks:
                log = run_timed(engine, work, name, variables)
                times[name].append(loop_time(log))
                found = re.findall(r"Total # of neighbors = (\d+)", log.read_text())
                neighbours[name] = int(found[-1]) if found else 0
                sections[name].append(section_times(log))
    print(f"{source}: {args.steps} steps, {args.repeats} interleaved repeats, engine {engine}")
    for name, values in times.items():
        spread = ", ".join(f"{v:.3f}" for v in values)
        print(f"  {name:9s} loop time fastest {min(values):.3f} s, median "
              f"{statistics.median(values):.3f} s   ({spread})")
    # The pair does the same work in all three decks (same specimen, same steps), but on a
    # busy machine its time scatters more than the fixes cost; with the pair's median over
    # every run put in for all three, what is left is the fixes' and outputs' own time.
    pair = statistics.median(s["Pair"] for runs in sections.values() for s in runs)
    rest = {name: statistics.median(sum(v for k, v in s.items() if k != "Pair") for s in runs)
            for name, runs in sections.items()}
    for name in decks:
        print(f"  {name:9s} median time outside the pair {rest[name]:.3f} s "
              f"(Modify {statistics.median(s.get('Modify', 0.0) for s in sections[name]):.3f} s), "
              f"in the pair {statistics.median(s['Pair'] for s in sections[name]):.3f} s, "
              f"{neighbours[name]} neighbour pairs at the end")
    print(f"  the same pair time ({pair:.3f} s) in all: baseline / stage = "
          f"{(pair + rest['baseline']) / (pair + rest['stage']):.3f}, loaded / stage = "
          f"{(pair + rest['loaded']) / (pair + rest['stage']):.3f}")
    for label, pick in (("fastest", min), ("median", statistics.median)):
        stage = pick(times["stage"])
        print(f"  {label:7s}: baseline / stage = {pick(times['baseline']) / stage:.3f} "
              f"(goal >= 0.85), loaded / stage = {pick(times['loaded']) / stage:.3f} "
              "(what the outputs alone cost)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
