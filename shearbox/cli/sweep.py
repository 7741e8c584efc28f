"""`shearbox sweep SWEEP.toml -o OUT`: run every variant of a sweep file (a base case file
and named dotted-key overrides; format in docs/analysis.md, "Sweep files") into
OUT/<variant>/, resumably, and write OUT/sweep.csv (one row per variant and law)."""

from __future__ import annotations

import argparse
import math
import shlex
from pathlib import Path

from shearbox import paths
from shearbox.cli.build import add_accept_cost
from shearbox.errors import UserError
from shearbox.model import cost


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("sweep_file", type=Path, metavar="SWEEP.toml",
                        help="sweep file: [sweep] base = CASE.toml, [common], [variants.NAME]")
    parser.add_argument("-o", "--output", type=Path, default=None,
                        help="folder of the variants' run folders (default runs/<sweep file name>)")
    parser.add_argument("--jobs", type=int, default=1,
                        help="tests run side by side within a variant (default 1)")
    parser.add_argument("--only", nargs="+", metavar="NAME", default=None,
                        help="run only these variants (the table still lists every variant "
                             "found on disk)")
    parser.add_argument("--report", action="store_true",
                        help="run nothing: tabulate what is on disk")
    parser.add_argument("--check", action="store_true",
                        help="run nothing: check the file and every variant's case, list them")
    parser.add_argument("--specimens-from", type=Path, default=None,
                        help="a run folder whose packed specimens the shared packing takes "
                             "over where they are the base case's")
    parser.add_argument("--tests", nargs="+", metavar="GLOB", default=None,
                        help="run only the tests whose id matches (e.g. 'n1500-s5-*'), in "
                             "every variant that has them, and the specimens they need")
    add_accept_cost(parser)


def _fmt(value, spec: str) -> str:
    return "–" if not (isinstance(value, (int, float)) and math.isfinite(value)) \
        else format(value, spec)


def main(args: argparse.Namespace) -> int:
    # lazy: keeps pandas out of the parser (shearbox.cli imports every command)
    from shearbox.run.study import check_specimen_source
    from shearbox.studies import sweep

    if args.jobs < 1:
        raise UserError(f"--jobs must be >= 1 (got {args.jobs})")
    found = sweep.load_sweep(args.sweep_file)      # every variant checked before any runs
    names = [v.name for v in found.variants]
    if args.only:
        unknown = sorted(set(args.only) - set(names))
        if unknown:
            raise sweep.SweepError(args.sweep_file, "--only", unknown,
                                   f"no such variant (the file has {', '.join(names)})")
    print(f"{args.sweep_file}: {len(names)} variant(s) of {found.base}"
          + (f" ({found.description})" if found.description else ""))
    if args.check:
        for variant in found.variants:
            settings = ", ".join(f"{k} = {v!r}" for k, v in variant.overrides.items())
            print(f"  {variant.name}: {settings or 'the base case as it is'}"
                  + (f"  # {variant.note}" if variant.note else ""))
        return 0
    out = args.output or Path("runs") / args.sweep_file.stem
    if out.exists() and not out.is_dir():
        raise UserError(f"-o {shlex.quote(str(out))} is a file, not a folder: give the sweep "
                        "a folder (new, or one it wrote before)")
    chosen = [v for v in found.variants if not args.only or v.name in args.only]
    if args.tests:
        sweep.check_patterns(found.base, chosen, args.tests, source=args.sweep_file)
    if not args.report:
        # the cost of every variant to be run, before anything is written (a finished
        # variant costs nothing when run again, but its estimate cannot know that)
        estimates = [cost.study_estimate(sweep.variant_case(found.base, v)) for v in chosen]
        hours = sum(e.core_hours for e in estimates)
        print(f"estimated cost: at most {hours:.3g} core-hours for {len(chosen)} variant(s) "
              f"(each as `shearbox build` estimates it); limit {cost.COST_LIMIT_CORE_HOURS:g} "
              "core-hours")
        # refused before anything is built: a folder that cannot be written, a
        # --specimens-from that is no run folder, an engine that is missing or no program
        paths.check_writable(out)
        if args.specimens_from is not None:
            check_specimen_source(args.specimens_from)
        used = {case.model.engine.name: case.engine
                for case in (sweep.variant_case(found.base, v) for v in chosen)}
        for name in sorted(used):
            used[name].checked_executable()
        if hours > cost.COST_LIMIT_CORE_HOURS and not args.accept_cost:
            raise cost.CostError(
                f"{args.sweep_file}: the sweep may cost {hours:.3g} core-hours, above the "
                f"limit of {cost.COST_LIMIT_CORE_HOURS:g}: pass --accept-cost to run it anyway, "
                "or run fewer variants (--only)")
        sweep.run_sweep(found.base, chosen, out, jobs=args.jobs,
                        share_packing=found.share_packing, write_table=False,
                        specimens_from=args.specimens_from, common=found.common,
                        patterns=args.tests)
    table = sweep.collect(found.base, found.variants, out)
    out.mkdir(parents=True, exist_ok=True)
    table.to_csv(out / "sweep.csv", index=False)
    print(f"wrote {out / 'sweep.csv'} ({len(table)} row(s))")
    for _, row in table.iterrows():
        print(f"  {row['variant']:>24} {row['law']:>14}: dt ratio {_fmt(row['dt_ratio'], '.2f')}, "
              f"V {_fmt(1e3 * row['velocity_m_s'], 'g')} mm/s, "
              f"phi_f(c=0) {_fmt(row['phi_origin_deg'], '.2f')} deg, "
              f"{_fmt(row['atom_steps'], '.3g')} atom-steps, "
              f"{_fmt(row['wall_s'], '.0f')} s" + ("" if row["complete"] else " (incomplete)"))
    return 0
