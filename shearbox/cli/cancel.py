"""shearbox cancel DIR [--tests GLOB...]: cancel the SLURM jobs submitted for a run folder
that have not finished (recorded in DIR/slurm.json). Finished stages are kept; `shearbox
run DIR --executor slurm` submits the rest again. A local run is stopped with Ctrl-C (or
SIGTERM to its process)."""

from __future__ import annotations

import argparse
from pathlib import Path

from shearbox.errors import MissingFileError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", type=Path, help="a run folder")
    parser.add_argument("--tests", nargs="+", metavar="GLOB", default=None,
                        help="cancel only the jobs of these tests (not their specimens' packing)")


def main(args: argparse.Namespace) -> int:
    # lazy: keeps the parser light (shearbox.cli imports every command)
    from shearbox.storage import runfolder
    from shearbox.run import jobs, slurm

    if not runfolder.is_run_folder(args.folder):
        raise MissingFileError(f"{args.folder} is not a shearbox run folder "
                               f"(no {runfolder.STUDY_FILE})")
    if not jobs.read_jobs(args.folder)["jobs"]:
        print(f"nothing was submitted to SLURM from {args.folder} (a local run stops with "
              "Ctrl-C or SIGTERM to its shearbox process)")
        return 0
    cancelled = slurm.cancel_study(args.folder, args.tests)   # SlurmError: one line
    if cancelled:
        print(f"cancelled {len(cancelled)} job(s): {' '.join(cancelled)}")
    else:
        print("no job of this folder is queued or running")
    return 0
