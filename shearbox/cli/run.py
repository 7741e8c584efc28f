"""shearbox run CASE.toml|DIR [-o DIR]: build if needed, then run every stage of every
test with lmp_shearbox. Finished stages are skipped; a failed test does not stop the
others (exit status 1 if any failed). With --executor slurm: submit one batch job per
stage that is not done (shearbox.run.slurm) and return."""

from __future__ import annotations

import argparse
import shlex
from pathlib import Path

from shearbox import engines
from shearbox.cli.build import add_accept_cost
from shearbox.errors import UserError
from shearbox.model.case import TimeStepWarning


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("source", type=Path, help="case file (TOML) or an existing run folder")
    parser.add_argument("-o", "--output", type=Path, default=None,
                        help="run folder (default runs/<study name>; not with a run folder)")
    parser.add_argument("--jobs", type=int, default=None,
                        help="tests run at the same time (local; default: cores // --np)")
    parser.add_argument("--np", type=int, default=1,
                        help="MPI ranks per LAMMPS run (slurm: tasks of each job)")
    parser.add_argument("--executor", choices=("local", "slurm"), default="local",
                        help="local: run here, --jobs at a time; slurm: submit one sbatch job "
                             "per stage and return (see `shearbox status`, `shearbox cancel`)")
    slurm = parser.add_argument_group(
        "slurm", "site settings: a TOML file (docs/slurm.example.toml; default "
                 "$SHEARBOX_SLURM_SETTINGS, else ~/.config/shearbox/slurm.toml), then these")
    slurm.add_argument("--slurm-settings", type=Path, default=None, metavar="FILE")
    slurm.add_argument("--partition", default=None)
    slurm.add_argument("--account", default=None)
    slurm.add_argument("--time", default=None, help="time limit of each job (sbatch --time)")
    slurm.add_argument("--slurm-setup", action="append", default=[], metavar="LINE",
                       help="a shell line each job runs first, e.g. 'module load openmpi' (repeatable)")
    slurm.add_argument("--sbatch-arg", action="append", default=[], metavar="ARG",
                       help="a further sbatch option, e.g. --sbatch-arg=--qos=long (repeatable)")
    parser.add_argument("--engine", choices=engines.names(), default=None,
                        help="run a case file on this engine instead of the one its [engine] "
                             "table names (default folder runs/<study name>-<engine>)")
    parser.add_argument("--no-progress", action="store_true", help="no progress bars")
    add_accept_cost(parser)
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

    # lazy: keeps the parser light (shearbox.cli imports every command)
    from shearbox.run import slurm
    from shearbox.run.local import default_jobs, run_study
    from shearbox.run.study import adopt_specimens, check_specimen_source, prepare, target

    if args.jobs is None:
        args.jobs = default_jobs(args.np)
    if args.jobs < 1 or args.np < 1:
        raise UserError(f"--jobs and --np must be >= 1 (got {args.jobs}, {args.np})")
    settings = None
    if args.executor == "slurm":
        # SlurmError (a shearbox.errors type): one line
        settings = slurm.load_settings(args.slurm_settings, partition=args.partition,
                                       account=args.account, time=args.time,
                                       setup=args.slurm_setup, sbatch_args=args.sbatch_arg)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        found = target(args.source, args.output, engine=args.engine)   # nothing written
    case, out = found.case, found.out_dir
    # the engine of the case (or run folder) is checked before anything is built: missing,
    # a folder or not executable is one line naming it
    case.engine.checked_executable()
    for source in args.specimens_from:     # refused before anything is built
        check_specimen_source(source)
    prepare(found, accept_cost=args.accept_cost, log=print)
    for text in case.warnings:
        print(f"warning: {text}")
    for source in args.specimens_from:
        for line in adopt_specimens(case, out, source):
            print(line)
    if settings is not None:
        return _submit(case, out, settings, args)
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
              f"{out}; run `shearbox run {shlex.quote(str(out))}` to continue")
        return 130
    failed = [o for o in outcomes if not o.ok]
    print(f"{len(outcomes) - len(failed)} of {len(outcomes)} specimen(s)/test(s) ok in "
          f"{time.monotonic() - start:.0f} s; results in {out}")
    for o in failed:
        print(f"failed: {o.name}: {o.message}")
    return 1 if failed else 0


def _submit(case, out, settings, args) -> int:
    """--executor slurm: submit what is neither done nor queued, print the job ids."""
    # lazy: keeps the parser light (shearbox.cli imports every command)
    from shearbox.run import slurm

    # SlurmError (a shearbox.errors type): one line
    submitted = slurm.submit_study(case, out, settings, np_ranks=args.np,
                                   patterns=args.tests)
    new = [s for s in submitted if s.new]
    kept = [s for s in submitted if not s.new]
    if kept:
        print(f"{len(kept)} stage(s) already queued or running: "
              + " ".join(sorted({s.job_id for s in kept}, key=lambda j: (len(j), j))))
    if not submitted:
        print(f"nothing to submit: every stage of {out} is done")
    elif new:
        print(f"submitted {len(new)} job(s) for {out}: {' '.join(s.job_id for s in new)}")
    quoted = shlex.quote(str(out))
    print(f"follow with `shearbox status {quoted} --watch`; cancel with `shearbox cancel {quoted}`")
    return 0
