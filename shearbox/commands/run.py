"""shearbox run CASE.toml|DIR [-o DIR]: build if needed, then run every stage of every
test with lmp_shearbox. Finished stages are skipped; a failed test does not stop the
others (exit status 1 if any failed)."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", type=Path, help="case file (TOML) or an existing run folder")
    parser.add_argument("-o", "--output", type=Path, default=None,
                        help="run folder (default runs/<study name>; not with a run folder)")
    parser.add_argument("--jobs", type=int, default=1, help="tests run at the same time")
    parser.add_argument("--np", type=int, default=1, help="MPI ranks per LAMMPS run")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    parser.add_argument("--tests", nargs="+", metavar="GLOB", default=None,
                        help="run only the tests whose id matches (e.g. 'n2000-*'), and the "
                             "specimens they need")
    parser.add_argument("--specimens-from", type=Path, action="append", default=[],
                        metavar="DIR",
                        help="take packed specimens from another run folder when their "
                             "packing deck is this case's (repeatable)")


def main(args: argparse.Namespace) -> int:
    import time
    import warnings

    from shearbox.case import TimeStepWarning
    from shearbox.study import adopt_specimens, resolve, run_study

    from shearbox.paths import engine_path

    if args.jobs < 1 or args.np < 1:
        raise ValueError(f"--jobs and --np must be >= 1 (got {args.jobs}, {args.np})")
    engine = engine_path()   # FileNotFoundError (one line) before anything is built
    if not engine.exists():
        raise FileNotFoundError(f"LAMMPS engine not found: {engine} (run `make setup` or set $SHEARBOX_LMP)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case, out = resolve(args.source, args.output)
    for text in case.warnings:
        print(f"warning: {text}")
    for source in args.specimens_from:
        for line in adopt_specimens(case, out, source):
            print(line)
    import signal

    def on_term(signum, frame):   # SIGTERM (e.g. `timeout`): stop like Ctrl-C
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    start = time.monotonic()
    try:
        outcomes = run_study(case, out, jobs=args.jobs, np_ranks=args.np,
                             progress=False if args.no_progress else None,
                             patterns=args.tests)
    except KeyboardInterrupt:
        print(f"interrupted after {time.monotonic() - start:.0f} s: finished stages are kept in "
              f"{out}; run `shearbox run {out}` to continue")
        return 130
    failed = [o for o in outcomes if not o.ok]
    print(f"{len(outcomes) - len(failed)} of {len(outcomes)} specimen(s)/test(s) ok in "
          f"{time.monotonic() - start:.0f} s; results in {out}")
    for o in failed:
        print(f"failed: {o.name}: {o.message}")
    return 1 if failed else 0
