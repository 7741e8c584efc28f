"""The levers' table and chart on the critical-state test (docs/speed_accuracy.md,
"The levers"): shearbox.studies.pages.levers does the work.

    python bench/levers.py runs/levers_cs [--protocol runs/calibration_long]
                           [--calibration-windows docs/results/calibration/long_shears.csv]
                           [--sweep sweeps/levers_cs.toml] [--law LAW] [--only SETTING ...]
                           [-o docs/results/speed_accuracy_cs]

RUN_DIR is the sweep's output folder, or a folder holding a ``tests.csv`` this script
wrote (the settings whose run folders are not there are read from it), so that a committed
results folder makes its page again: ``python bench/levers.py docs/results/X -o docs/results/X``.

Writes ``levers.csv`` (one row per setting: lever, setting, n_specimens,
delta_phi_cv_deg, ci_low_deg, ci_high_deg, verdict, core_s_per_test,
atom_steps_per_test, study_core_hours, ...; the columns ending in ``_all`` are the
sensitivity with the flagged tests included), ``tests.csv`` (one row per test: what
the page is made from), ``rate_law.csv`` (the rate law over the
velocities), ``levers.md`` and ``levers.png``. A setting
whose runs are not all at 15 mm enters with the specimens it has, and the page says how
many.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from shearbox.studies.pages import levers


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="the sweep's output folder")
    parser.add_argument("--protocol", type=Path, default=None,
                        help="the protocol's run folder (its shears are cut at 15 mm)")
    parser.add_argument("--calibration-windows", type=Path, default=None,
                        help="the calibration's table of long shears (e.g. "
                             "docs/results/calibration/long_shears.csv): the protocol read in "
                             "its own box, flagged included, where its run folder is not there")
    parser.add_argument("--sweep", type=Path, default=levers.shipped_sweep())
    parser.add_argument("--variance-budget", type=Path, default=levers.shipped_variance_budget(),
                        help="the variance budget whose specimens the study's cost is for")
    parser.add_argument("--law", action="append", default=None,
                        help="only the settings of this law (repeatable; default every law)")
    parser.add_argument("--only", nargs="+", default=None, metavar="SETTING",
                        help="only these settings (each named after its sweep's first variant)")
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args()
    if args.calibration_windows is not None and not args.calibration_windows.is_file():
        parser.error(f"--calibration-windows {args.calibration_windows}: no such file "
                     "(the calibration's table of long shears)")
    command = " ".join(["python bench/levers.py", str(args.run_dir)]
                       + ([f"--protocol {args.protocol}"] if args.protocol else [])
                       + ([f"--calibration-windows {args.calibration_windows}"]
                          if args.calibration_windows else [])
                       + ([f"--sweep {args.sweep}"]
                          if args.sweep.resolve() != levers.shipped_sweep().resolve() else [])
                       + [f"--law {law}" for law in args.law or []]
                       + ([f"--only {' '.join(args.only)}"] if args.only else [])
                       + ([f"-o {args.output}"] if args.output else []))
    laws = tuple(args.law) if args.law else None
    table, fits, text, tests = levers.page(args.run_dir, args.sweep, args.protocol, command,
                                           args.variance_budget, laws,
                                           tuple(args.only) if args.only else None,
                                           args.calibration_windows)
    print(text)
    if args.output:
        args.output.mkdir(parents=True, exist_ok=True)
        table.to_csv(args.output / "levers.csv", index=False, float_format="%.6g")
        # every digit kept: the page is made again from this table
        tests.to_csv(args.output / levers.TESTS_TABLE, index=False)
        fits.to_csv(args.output / "rate_law.csv", index=False, float_format="%.6g")
        (args.output / "levers.md").write_text(text)
        levers.chart(table, args.output / "levers.png")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
