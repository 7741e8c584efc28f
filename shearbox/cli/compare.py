"""`shearbox compare DIR... --compare KEY`: pool run folders that differ only in the
named settings; print per-specimen phi, its interval under each setting and the paired
difference between settings (docs/analysis.md, "Comparing run folders")."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from shearbox.reduction import statistics


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("run_dirs", type=Path, nargs="+", metavar="DIR",
                        help="run folders made by `shearbox run` (analysed here)")
    parser.add_argument("--compare", action="append", default=[], metavar="KEY",
                        help="a case setting the folders may differ in, as a dotted key of "
                             "case.json (shear.velocity_m_s, time.dt_s; a table name such "
                             "as shear admits all its keys), or law (pairs the laws on the "
                             "same specimens); repeat for several")
    parser.add_argument("--laws", nargs="+", default=None, help="only these laws")
    parser.add_argument("--strength", default="tau_f_kpa",
                        choices=("tau_f_kpa", "tau_cv_kpa", "tau_peak_kpa"),
                        help="the strength phi is fitted on (default %(default)s: the "
                             "distinct peak or the critical state)")
    parser.add_argument("--admit", default="critical_state", choices=statistics.ADMIT,
                        help="which tests count (default %(default)s: the stop rule found "
                             "the critical state; finished: a complete shear, for the "
                             "fixed-length 3 mm studies; any: incomplete ones too)")
    parser.add_argument("--level", type=float, default=0.95,
                        help="confidence level of the intervals (default %(default)g)")
    parser.add_argument("--margin", type=float, default=statistics.MARGIN_SETTINGS_DEG,
                        metavar="DEG",
                        help="equivalence margin: two settings are called the same only when "
                             "the two one-sided tests put |Δφ| below it (default %(default)g°, "
                             "between laws, engines or wall settings; "
                             f"{statistics.MARGIN_PROTOCOL_DEG:g}° for a protocol against its "
                             "reference); state it before looking at the numbers")
    parser.add_argument("--protocol", type=float, default=5.0, metavar="MM_S",
                        help="with --compare shear.velocity_m_s alone: the rate-law fits "
                             "predict phi at this velocity (mm/s, default %(default)g) ...")
    parser.add_argument("--target", type=float, default=1.0, metavar="MM_S",
                        help="... minus phi at this one (mm/s, default %(default)g)")
    parser.add_argument("-o", "--output", type=Path, default=None,
                        help="also write compare_specimens.csv, compare_intervals.csv and "
                             "compare_pairs.csv into this folder")


def _f(value, spec: str) -> str:
    return "–" if not (isinstance(value, (int, float)) and math.isfinite(value)) \
        else format(value, spec)


def main(args: argparse.Namespace) -> int:
    import pandas as pd

    # lazy: keeps the parser light (shearbox.cli imports every command)
    from shearbox.studies import compare
    from shearbox.output.report import markdown_table

    if not 0 < args.level < 1:
        raise compare.CompareError(f"--level {args.level}: must lie in (0, 1)")
    if args.output is not None and args.output.exists() and not args.output.is_dir():
        raise compare.CompareError(f"-o {args.output} is a file, not a folder: give -o the "
                                   "folder to write the comparison's tables into")
    pooled = compare.pool(args.run_dirs, args.compare, laws=args.laws)
    if not args.margin > 0:
        raise compare.CompareError(f"--margin {args.margin}: must be a positive angle in degrees")
    found = compare.compare(pooled, value=args.strength, admit=args.admit, level=args.level,
                            margin=args.margin)
    names = ", ".join(str(d) for d in args.run_dirs)
    print(f"pooled {len(pooled.results)} test(s) of {names}")
    if args.compare:
        print("compared: " + ", ".join(args.compare)
              + ("" if pooled.varied else " (the folders do not differ in it)"))
    level = f"{100 * args.level:g} %"
    print(f"\n## φ per specimen ({args.strength}, tests admitted: {args.admit})\n")
    if len(found.specimens):
        print(markdown_table(pd.DataFrame({
            "law": found.specimens["law"], "discs": found.specimens["n_particles"],
            "setting": found.specimens["setting"], "specimen": found.specimens["specimen"],
            "loads": found.specimens["n_loads"],
            "φ (°)": found.specimens["phi_deg"].map(lambda x: _f(x, ".2f")),
            "fit SE (°)": found.specimens["phi_se_deg"].map(lambda x: _f(x, ".2f"))})))
    else:
        print("no specimen with a usable test at every load")
    for line in found.left_out:
        print(f"left out: {line}")
    if len(found.intervals):
        print(f"\n## Across specimens (mean, SD, {level} t-interval)\n")
        t = found.intervals
        print(markdown_table(pd.DataFrame({
            "law": t["law"], "discs": t["n_particles"], "setting": t["setting"],
            "specimens": t["specimens"], "mean φ (°)": t["mean_deg"].map(lambda x: _f(x, ".2f")),
            "SD (°)": t["sd_deg"].map(lambda x: _f(x, ".2f")),
            f"{level} interval (°)": [f"{_f(a, '.2f')} to {_f(b, '.2f')}"
                                      for a, b in zip(t["ci_low_deg"], t["ci_high_deg"])]})))
    if len(found.pairs):
        print("\n## Paired differences (same specimen; Δφ = φ at a − φ at b)\n")
        t = found.pairs
        print(markdown_table(pd.DataFrame({
            "law": t["law"], "discs": t["n_particles"], "a": t["setting_a"], "b": t["setting_b"],
            "pairs": t["n"], "mean Δφ (°)": t["mean_deg"].map(lambda x: _f(x, "+.2f")),
            "SD (°)": t["sd_deg"].map(lambda x: _f(x, ".2f")),
            f"{level} interval (°)": [f"{_f(a, '+.2f')} to {_f(b, '+.2f')}"
                                      for a, b in zip(t["low_deg"], t["high_deg"])],
            "paired t-test p": t["p"].map(lambda x: _f(x, ".3f")),
            f"TOST p (±{args.margin:g}°)": t["equivalence_p"].map(lambda x: _f(x, ".3f")),
            "verdict": t["verdict"]})))
        print(f"\nresolved: the {level} interval excludes zero; the same: |Δφ| < "
              f"{args.margin:g}° by two one-sided tests at {100 * (1 - args.level):g} %; "
              "otherwise not resolved")
    fits = compare.rate_fits(found, args.protocol, args.target, level=args.level) \
        if args.compare == ["shear.velocity_m_s"] else pd.DataFrame()
    if len(fits):
        print(f"\n## Rate laws: φ = specimen + b·g(V); Δφ = φ at {args.protocol:g} − φ at "
              f"{args.target:g} mm/s\n")
        print(markdown_table(pd.DataFrame({
            "law": fits["law"], "discs": fits["n_particles"], "g(V)": fits["model"],
            "specimens": fits["specimens"],
            "b (° per unit g)": [f"{b:+.4f} ± {e:.4f}" for b, e in zip(fits["slope"], fits["slope_se"])],
            "Δφ (°)": fits["dphi"].map(lambda x: _f(x, "+.2f")),
            f"{level} interval (°)": [f"{_f(a, '+.2f')} to {_f(b, '+.2f')}"
                                      for a, b in zip(fits["low"], fits["high"])],
            "lack-of-fit p": fits["lack_of_fit_p"].map(lambda x: _f(x, ".2f")),
            "fastest V within 0.5° of V → 0 (mm/s)": fits["v_quasi_static"].map(
                lambda x: _f(x, ".1f"))})))
    if args.output:
        args.output.mkdir(parents=True, exist_ok=True)
        if len(fits):
            fits.to_csv(args.output / "compare_rate_fits.csv", index=False)
        found.specimens.to_csv(args.output / "compare_specimens.csv", index=False)
        found.intervals.to_csv(args.output / "compare_intervals.csv", index=False)
        found.pairs.to_csv(args.output / "compare_pairs.csv", index=False)
        print(f"\nwrote compare_specimens.csv, compare_intervals.csv, compare_pairs.csv "
              f"into {args.output}")
    return 0
