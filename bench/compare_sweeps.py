"""Whether the runs of a sweep came out as an earlier table of the same variants says
(docs/speed_accuracy.md, "The spring screen again"): shearbox.studies.sweep does the work.

    python bench/compare_sweeps.py OLD_SWEEP.csv NEW_SWEEP.csv

Prints, for each variant in both tables, "identical" or the columns that differ with both
values, the run times aside; the exit status is 1 where any variant differs.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from shearbox.studies import sweep


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old", type=Path, help="the earlier sweep table (sweep.csv)")
    parser.add_argument("new", type=Path, help="the sweep table of the new runs")
    args = parser.parse_args()
    old, new = pd.read_csv(args.old), pd.read_csv(args.new)
    changed = sweep.changed_columns(old, new)
    compared = len(sweep.compared_columns(old, new))
    for name, columns in changed.items():
        if not columns:
            print(f"{name}: identical in {compared} columns")
            continue
        a, b = old.set_index("variant").loc[name], new.set_index("variant").loc[name]
        print(f"{name}: differs in " + "; ".join(f"{c} {a[c]!r} -> {b[c]!r}" for c in columns))
    differ = sum(1 for columns in changed.values() if columns)
    print(f"{len(changed) - differ} of {len(changed)} variants identical "
          f"(the run times {', '.join(sweep.TIMING_COLUMNS)} aside)")
    return 1 if differ else 0


if __name__ == "__main__":
    raise SystemExit(main())
