"""The rate law's extrapolation against a direct run at 1 mm/s (docs/speed_accuracy.md,
"The direct check at 1 mm/s, on soft grains"): shearbox.studies.pages.rate_check does the
work.

    python bench/rate_check.py runs/rate_soft [--sweep sweeps/rate_soft.toml]
                               [--full-stiffness docs/results/speed_accuracy_cs/tests.csv]
                               [-o docs/results/rate_soft]

RUN_DIR is the sweep's output folder, or a folder holding the ``tests.csv`` that
bench/levers.py wrote for it (the page is then made again from that table). Writes
``check.csv`` (per rule and form g: the extrapolated and the direct phi(5) - phi(1), the
outcome, the fit over every velocity), ``slope_change.csv`` (with --full-stiffness: the
rate slope's change from full stiffness), ``check.md`` and ``check.png`` (phi_cv against V).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from shearbox import paths
from shearbox.studies.pages import rate_check, write_page

SWEEP = paths.REPO_DIR / "sweeps" / "rate_soft.toml"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--sweep", type=Path, default=SWEEP)
    parser.add_argument("--full-stiffness", type=Path, default=None,
                        help="the levers' tests.csv (docs/results/speed_accuracy_cs/tests.csv): "
                             "the same velocities at full stiffness, for the slope's change")
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args()
    if args.full_stiffness is not None and not args.full_stiffness.is_file():
        parser.error(f"--full-stiffness {args.full_stiffness}: no such file (the levers' tests.csv)")
    command = " ".join(["python bench/rate_check.py", str(args.run_dir)]
                       + ([f"--sweep {args.sweep}"]
                          if args.sweep.resolve() != SWEEP.resolve() else [])
                       + ([f"--full-stiffness {args.full_stiffness}"] if args.full_stiffness else [])
                       + ([f"-o {args.output}"] if args.output else []))
    table, change, text, settings = rate_check.page(args.run_dir, args.sweep, command,
                                                    args.full_stiffness)
    print(text)
    write_page(args.output, "check.csv", table, "check.md", text)
    if args.output:
        change.to_csv(args.output / "slope_change.csv", index=False, float_format="%.6g")
        full = (rate_check.full_stiffness_settings(args.full_stiffness)
                if args.full_stiffness else None)
        rate_check.figure(settings, args.output / "check.png", full)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
