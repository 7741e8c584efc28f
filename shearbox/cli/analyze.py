"""`shearbox analyze DIR`: results.csv (one row per test) and phi.csv (one row per law and
particle count) into DIR."""

from __future__ import annotations

import argparse
import shlex
import sys
import warnings

from shearbox.reduction import analysis
from shearbox.output import report
from shearbox.errors import UserError


def add_arguments(parser: argparse.ArgumentParser) -> None:
    defaults = analysis.Settings()
    parser.add_argument("run_dir", metavar="DIR", help="a run folder made by `shearbox run`")
    parser.add_argument("--peak-window-mm", type=float, default=defaults.peak_window_m * 1e3,
                        help="moving-median window in shear displacement for the peak and "
                             "the dilatancy (default %(default)g mm)")
    parser.add_argument("--band-thickness-d50", type=float, default=defaults.band_thickness_d50,
                        help="shear-band thickness in d50 for the inertial number's shear "
                             "rate (default %(default)g)")
    parser.add_argument("--include-incomplete", action="store_true",
                        help="fit phi on incomplete tests and on those that reached the hard "
                             "limit before the stop rule too (excluded by default; tests "
                             "without steady strength never enter)")
    parser.add_argument("--strict", action="store_true",
                        help="stop at a missing or corrupt test.json instead of skipping it")


def settings_from(args: argparse.Namespace) -> analysis.Settings:
    """The analysis settings of the command line; a value Settings refuses is the user's to
    fix (UserError, one line), while Settings itself keeps ValueError for library callers."""
    try:
        return analysis.Settings(peak_window_m=args.peak_window_mm * 1e-3,
                                 band_thickness_d50=args.band_thickness_d50,
                                 include_incomplete=args.include_incomplete)
    except ValueError as error:
        raise UserError(f"--peak-window-mm / --band-thickness-d50: {error}") from None


def command_line(args: argparse.Namespace) -> str:
    parts = ["shearbox", "analyze", args.run_dir]
    defaults = analysis.Settings()
    if abs(args.peak_window_mm - defaults.peak_window_m * 1e3) > 1e-12:
        parts += ["--peak-window-mm", f"{args.peak_window_mm:g}"]
    if args.band_thickness_d50 != defaults.band_thickness_d50:
        parts += ["--band-thickness-d50", f"{args.band_thickness_d50:g}"]
    if args.include_incomplete:
        parts.append("--include-incomplete")
    if args.strict:
        parts.append("--strict")
    return shlex.join(parts)


def main(args: argparse.Namespace) -> int:
    settings = settings_from(args)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        result = analysis.analyze_run(args.run_dir, settings, strict=args.strict)
    for warning in caught:
        print(f"shearbox analyze: warning: {warning.message}", file=sys.stderr)
    paths = report.write_tables(args.run_dir, result, command_line(args))
    results = result.results
    states = results["strength_state"].value_counts().to_dict()
    print(f"{len(results)} test(s) ({', '.join(f'{v} {k}' for k, v in sorted(states.items()))}); "
          "wrote " + ", ".join(str(p) for p in paths))
    for _, row in result.phi.iterrows():
        excluded = (int(row["n_incomplete_excluded"]) + int(row["n_unfinished_excluded"])
                    + int(row["n_no_steady_strength"]))
        print(f"  {row['law']:>15} {int(row['n_particles']):>6} particles: "
              f"phi_f(c=0) = {row['phi_origin_deg']:.2f} ± {row['phi_origin_se_deg']:.2f} deg, "
              f"phi_cv = {row['phi_cv_deg']:.2f} ± {row['phi_cv_se_deg']:.2f} deg "
              f"({int(row['n_tests'])} tests, {excluded} kept out)")
    lines = report.headline(result.results, settings)
    if lines:
        print("headline:")
        for line in lines:
            print(f"  {line}")
    return 0
