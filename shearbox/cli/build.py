"""shearbox build CASE.toml -o DIR: write one folder per test (decks, resolved case,
manifest) and one per specimen, without running anything. The study's cost is estimated
first and printed; a study above the cost limit (shearbox.model.cost) is refused unless
--accept-cost."""

from __future__ import annotations

import argparse
from pathlib import Path

from shearbox import engines
from shearbox.errors import UserError
from shearbox.model.case import TimeStepWarning
from shearbox.model.cost import COST_LIMIT_CORE_HOURS


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("case", type=Path, help="case file (TOML)")
    parser.add_argument("-o", "--output", type=Path, default=None,
                        help="run folder to write (default runs/<study name>)")
    parser.add_argument("--engine", choices=engines.names(), default=None,
                        help="build for this engine instead of the one the case's [engine] "
                             "table names (default folder runs/<study name>-<engine>)")
    add_accept_cost(parser)


def add_accept_cost(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--accept-cost", action="store_true",
                        help="build and run a study estimated above the cost limit "
                             f"({COST_LIMIT_CORE_HOURS:g} core-hours; the estimate is printed)")


def main(args: argparse.Namespace) -> int:
    import warnings

    # lazy: keeps the parser light (shearbox.cli imports every command)
    from shearbox.run.study import resolve

    if args.case.is_dir():
        raise UserError(f"{args.case} is a folder: `shearbox build` takes a case file")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case, out = resolve(args.case, args.output, engine=args.engine,
                            accept_cost=args.accept_cost, log=print)
    for text in case.warnings:
        print(f"warning: {text}")
    print(f"built {len(case.specimens())} specimen(s) and {len(case.tests())} test(s) in {out}")
    return 0
