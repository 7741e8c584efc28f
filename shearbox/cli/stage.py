"""shearbox stage DIR --specimen ID | --test ID --stage compact|shear [--np N]: run one
stage of a built run folder under its folder's lock (internal: what each SLURM job of
`shearbox run --executor slurm` runs). Exit status 0 when the stage is done (or was
already), 1 when it failed, 130 when interrupted (SIGTERM, e.g. a job's time limit)."""

from __future__ import annotations

import argparse
from pathlib import Path

from shearbox.errors import ShearboxError, UserError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", type=Path, help="a built run folder")
    which = parser.add_mutually_exclusive_group(required=True)
    which.add_argument("--specimen", metavar="ID", help="pack this specimen")
    which.add_argument("--test", metavar="ID", help="a stage of this test (with --stage)")
    parser.add_argument("--stage", choices=("compact", "shear"), help="the test's stage")
    parser.add_argument("--np", type=int, default=1, help="MPI ranks of its LAMMPS runs")
    parser.add_argument("--no-progress", action="store_true", help="(progress is never shown)")


def main(args: argparse.Namespace) -> int:
    import signal
    import warnings

    # lazy: keeps the parser light (shearbox.cli imports every command)
    from shearbox.model.case import TimeStepWarning
    from shearbox.run import stages
    from shearbox.run.study import load_run_folder

    if args.test and not args.stage:
        raise UserError("--test needs --stage compact|shear")
    if args.specimen and args.stage:
        raise UserError("--stage goes with --test (a specimen has one stage: pack)")
    if args.np < 1:
        raise UserError(f"--np must be >= 1 (got {args.np})")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = load_run_folder(args.folder)

    def on_term(signum, frame):   # scancel / time limit: stop like Ctrl-C, record it
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, on_term)
    log = lambda text: print(text, flush=True)   # noqa: E731
    try:
        if args.specimen:
            spec = next((s for s in case.specimens() if s.specimen_id == args.specimen), None)
            if spec is None:
                raise UserError(f"{args.folder} has no specimen {args.specimen!r}")
            outcome = stages.pack(case, spec, args.folder, progress=False, log=log)
            what = f"pack {spec.specimen_id}"
        else:
            test = next((t for t in case.tests() if t.test_id == args.test), None)
            if test is None:
                raise UserError(f"{args.folder} has no test {args.test!r}")
            run = stages.compact if args.stage == "compact" else stages.shear
            outcome = run(case, test, args.folder, args.np, progress=False, log=log)
            what = f"{args.stage} {test.test_id}"
    except KeyboardInterrupt:
        print("interrupted", flush=True)
        return 130
    print(f"{'ok' if outcome.ok else 'FAILED'}: {what}: {outcome.message}", flush=True)
    if not outcome.ok and outcome.message.startswith("interrupted"):
        return 130
    return 0 if outcome.ok else 1


if __name__ == "__main__":
    # what a SLURM job runs (`python -m shearbox.cli.stage ...`): this command's parser
    # alone, without importing every other command (plots, reports) as shearbox.cli does
    import sys

    _parser = argparse.ArgumentParser(prog="shearbox stage", description=__doc__.splitlines()[0])
    add_arguments(_parser)
    _args = _parser.parse_args()
    try:
        sys.exit(main(_args))
    except ShearboxError as _error:   # as shearbox.cli: only the project's own errors
        print(f"shearbox stage: error: {_error}", file=sys.stderr)
        sys.exit(2)
