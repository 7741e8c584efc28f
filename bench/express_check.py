"""The check of the express protocol's combination (docs/speed_accuracy.md, "The check of
the combination"): shearbox.studies.pages.express_check does the work.

    python bench/express_check.py runs/express_check [--sweep sweeps/express_check.toml]
                                  [-o docs/results/express_check]

RUN_DIR is the check's sweep folder, or a folder holding the ``tests.csv`` this script
wrote, so that ``python bench/express_check.py docs/results/express_check -o
docs/results/express_check`` makes the page again without the runs. Writes
``check.md``, ``check.csv`` (the figures per reading), ``specimens.csv`` (φ_cv per
specimen under both settings), ``spread.csv`` (each setting's SD across specimens and the
two settings' correlation: what the pairing buys) and ``tests.csv``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from shearbox import paths
from shearbox.studies.pages import express_check, levers

SHIPPED = paths.REPO_DIR / "sweeps" / "express_check.toml"


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path, help="the check's sweep folder")
    parser.add_argument("--sweep", type=Path, default=SHIPPED)
    parser.add_argument("-o", "--output", type=Path, default=None)
    args = parser.parse_args()
    command = " ".join(["python bench/express_check.py", str(args.run_dir)]
                       + ([f"--sweep {args.sweep}"]
                          if args.sweep.resolve() != SHIPPED.resolve() else [])
                       + ([f"-o {args.output}"] if args.output else []))
    table, found, spreads, text, tests = express_check.page(args.run_dir, args.sweep, command)
    print(text)
    if args.output:
        args.output.mkdir(parents=True, exist_ok=True)
        found.to_csv(args.output / "check.csv", index=False, float_format="%.6g")
        table.to_csv(args.output / "specimens.csv", index=False, float_format="%.6g")
        spreads.to_csv(args.output / "spread.csv", index=False, float_format="%.6g")
        # every digit kept: the page is made again from this table
        tests.to_csv(args.output / levers.TESTS_TABLE, index=False)
        (args.output / "check.md").write_text(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
