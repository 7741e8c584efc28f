"""shearbox build CASE.toml -o DIR: write one folder per test (decks, resolved case,
manifest) and one per specimen, without running anything."""

from __future__ import annotations

import argparse
from pathlib import Path


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("case", type=Path, help="case file (TOML)")
    parser.add_argument("-o", "--output", type=Path, default=None,
                        help="run folder to write (default runs/<study name>)")


def main(args: argparse.Namespace) -> int:
    import warnings

    from shearbox.case import TimeStepWarning, load_case
    from shearbox.study import build

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", TimeStepWarning)
        case = load_case(args.case)
    for text in case.warnings:
        print(f"warning: {text}")
    out = args.output or Path("runs") / case.model.study.name
    build(case, out)
    print(f"built {len(case.specimens())} specimen(s) and {len(case.tests())} test(s) in {out}")
    return 0
