"""The shearbox command line: thin. Each subcommand lives in shearbox/cli/<name>.py
with `add_arguments(parser)` and `main(args) -> int`, imported only when used."""

from __future__ import annotations

import argparse
import importlib
import sys

from shearbox import __version__
from shearbox.errors import ENVIRONMENT_ERRNOS, ShearboxError, os_error_line

__all__ = ["COMMANDS", "main", "make_parser"]

COMMANDS = {
    "build": "write the LAMMPS decks of every test in a case file",
    "run": "build if needed and run every stage of every test with lmp_shearbox",
    "analyze": "reduce run output to results.csv (per test) and phi.csv (per law and size)",
    "report": "write a Markdown report with figures from an analysed run folder",
    "sweep": "run the variants of a sweep file (a base case + named overrides) and tabulate them",
    "compare": "pool run folders: per-specimen phi, intervals and paired differences",
    "movie": "write a film of one test's shear (MP4 with ffmpeg, else GIF)",
    "status": "the state of every stage of a run folder (any executor); --watch refreshes it",
    "cancel": "cancel the SLURM jobs submitted for a run folder",
    "stage": "(internal) run one stage of a run folder under its lock: what a SLURM job runs",
}


def make_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="shearbox", description=__doc__.splitlines()[0])
    parser.add_argument("--traceback", action="store_true", help="show the full stack on errors")
    parser.add_argument("--version", action="version", version=f"shearbox {__version__}")
    sub = parser.add_subparsers(dest="command", required=True)
    for name, help_text in COMMANDS.items():
        module = importlib.import_module(f"shearbox.cli.{name}")
        command_parser = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(command_parser)
    return parser


def main(argv: list[str] | None = None) -> int:
    args = make_parser().parse_args(argv)
    module = importlib.import_module(f"shearbox.cli.{args.command}")
    try:
        return int(module.main(args) or 0)
    except ShearboxError as error:
        # only the project's own errors (shearbox.errors) are the user's to fix; anything
        # else is a bug and keeps its stack
        if args.traceback:
            raise
        print(f"shearbox {args.command}: error: {error}", file=sys.stderr)
        return 2
    except OSError as error:
        # a full or read-only disk, a file where a folder must go, no permission: the
        # machine's state, said in one line with the path; any other OSError keeps its stack
        if args.traceback or error.errno not in ENVIRONMENT_ERRNOS:
            raise
        print(f"shearbox {args.command}: error: {os_error_line(error)}", file=sys.stderr)
        return 2
