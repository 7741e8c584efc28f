"""shearbox status DIR [--watch [S]]: every specimen's and test's stages (pending / queued /
running / done / failed), job id, elapsed time and the failure's diagnosis, whichever
executor ran them (local or SLURM). Exit status 1 when a stage failed. Where SLURM
cannot be asked (no squeue here), the states come from the folder alone."""

from __future__ import annotations

import argparse
from pathlib import Path

from shearbox.errors import UserError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("folder", type=Path, help="a run folder")
    parser.add_argument("--watch", nargs="?", type=float, const=5.0, default=None, metavar="S",
                        help="refresh every S seconds (default 5) until nothing is queued or "
                             "running (Ctrl-C stops watching, not the study)")
    parser.add_argument("--full", action="store_true", help="the whole diagnosis, not its first line")
    parser.add_argument("--json", action="store_true", help="one JSON object per stage")


def main(args: argparse.Namespace) -> int:
    import json
    import sys
    import time

    # lazy: keeps the parser light (shearbox.cli imports every command)
    from shearbox.storage import runfolder
    from shearbox.run.overview import finished, format_table, stage_rows

    if args.watch is not None and not args.watch > 0:
        raise UserError(f"--watch must be > 0 seconds (got {args.watch:g})")
    runfolder.read_study(args.folder)   # not a run folder: MissingFileError naming it
    while True:
        rows = stage_rows(args.folder, full=args.full)
        if args.json:
            text = "\n".join(json.dumps(r.to_dict()) for r in rows)
        else:
            text = format_table(rows, width=10_000 if args.full else 100)
        if args.watch is not None and sys.stdout.isatty():
            print("\033[H\033[2J", end="")
        print(text, flush=True)
        if args.watch is None or finished(rows):
            break
        try:
            time.sleep(args.watch)
        except KeyboardInterrupt:
            break
        if not sys.stdout.isatty():
            print(flush=True)
    return 1 if any(r.state == "failed" for r in rows) else 0
