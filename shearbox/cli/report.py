"""`shearbox report DIR`: DIR/report.md with its PNG figures beside it."""

from __future__ import annotations

import argparse
import shlex

from shearbox.output import report


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run_dir", metavar="DIR",
                        help="a run folder (analysed with `shearbox analyze`; its settings "
                             "are reused, the defaults otherwise)")
    parser.add_argument("--snapshots", choices=("seed0", "all", "none"), default="seed0",
                        help="specimen snapshots for the first seed of each law and size "
                             "(default), every test, or none")
    parser.add_argument("--run-command", default=None,
                        help="the command that made DIR, to state in the report (default: "
                             "from DIR/study.json where recorded)")


def main(args: argparse.Namespace) -> int:
    parts = ["shearbox", "report", args.run_dir]
    if args.snapshots != "seed0":
        parts += ["--snapshots", args.snapshots]
    answer: list[str] = []
    path = report.build_report(args.run_dir, shlex.join(parts), snapshots=args.snapshots,
                               run_cmd=args.run_command, headline_to=answer)
    print(f"wrote {path}")
    # the answer last, where a terminal (make demo) leaves it in view
    for line in answer:
        print(f"  {line}")
    return 0
